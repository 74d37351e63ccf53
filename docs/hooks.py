"""MkDocs hooks of the documentation: the reference pages that the code writes.

* ``<!-- generated: cli -->`` becomes every command's ``--help``, from the parsers;
* ``<!-- generated: parameters -->`` the parameter tables, from
  :mod:`gear_sim_ros.parameters` (with the shipped parameters file's defaults);
* ``<!-- generated: topics -->`` the topic table, from :mod:`gear_sim_ros.topics`;
* ``<!-- generated: changelog -->`` the CHANGELOG.

Before the build, every public function and class of the modules the API page
documents must have a docstring: each one that has none is a warning, which the
strict build turns into a failure. Sphinx roles in docstrings (``:class:`x```)
are shown as code.
"""

from __future__ import annotations

import logging
import os
import re
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
log = logging.getLogger("mkdocs.hooks.gear_sim_ros")
MARKER = re.compile(r"<!-- generated: (\w+) -->")


# --- the generated pages --------------------------------------------------------------------
def cli_reference() -> str:
    """``--help`` of every command, in the order ``gear-sim --help`` lists them."""
    os.environ["COLUMNS"] = "100"          # argparse wraps at the terminal's width
    from gear_sim_ros import cli
    from gear_sim_ros.ros.help import NODE_COMMANDS, PARSERS, node_help
    out = ["```text", cli_main_help(), "```", ""]
    for name in NODE_COMMANDS:
        text = PARSERS[name]().format_help() if name in PARSERS else node_help(name)
        out += [f"## gear-sim {name}", "", "```text", text.rstrip(), "```", ""]
    for name, (help_, build, _run) in cli.COMMANDS.items():
        p = cli.OneLineParser(prog=f"gear-sim {name}", description=help_)
        build(p)
        out += [f"## gear-sim {name}", "", "```text", p.format_help().rstrip(), "```", ""]
    return "\n".join(out)


def cli_main_help() -> str:
    import contextlib
    import io

    from gear_sim_ros import cli
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        cli.main([])
    return buf.getvalue().rstrip()


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _range(spec: Any) -> str:
    if spec.choices:
        return ", ".join(spec.choices)
    if spec.type is bool:
        return "true, false"
    lo = "" if spec.low is None else f"{'(' if spec.low_open else '['}{spec.low:g}"
    hi = "" if spec.high is None else f"{spec.high:g}]"
    return f"{lo or '(-inf'}, {hi or 'inf)'}" if lo or hi else "any"


def parameter_table(specs: Any, defaults: dict) -> str:
    """One Markdown table of parameter specs: name, type, range, default, description."""
    from gear_sim_ros.parameters import default_of
    rows = ["| parameter | type | range | default | | description |",
            "|---|---|---|---|---|---|"]
    for s in specs:
        d = default_of(s, defaults)
        shown = "absent: derived" if d is None and s.name.startswith("model.inertia") else \
            "absent: drawn" if d is None and s.name.startswith("gears.") else \
            ("" if d is None else repr(d))
        rows.append(f"| `{s.name}` | {s.type.__name__} | {_cell(_range(s))} | "
                    f"{_cell(shown)} | {'read-only' if s.read_only else 'live'} | "
                    f"{_cell(s.description)} |")
    return "\n".join(rows)


def parameters_reference() -> str:
    from gear_sim_ros import parameters as P
    from gear_sim_ros.config import read_parameters
    defaults, _ = read_parameters(None)
    teeth = int(defaults["geometry"]["teeth_pinion"])
    tacho = defaults["sensors"]["tacho"]
    diag = {"teeth_pinion": teeth, "teeth_gear": int(defaults["geometry"]["teeth_gear"]),
            "speed_rpm": defaults["speed_rpm"],
            "tacho_pulses_per_rev": tacho["pulses_per_rev"], "tacho_shaft": tacho["shaft"]}
    parts = [
        ("Simulator: the operating condition", "Live: `ros2 param set /gear_simulator "
         "NAME VALUE`, a scenario step, or a dataset spec's grid or draw.",
         P.condition_specs(teeth), defaults),
        ("Simulator: the stream", "", P.STREAM, defaults),
        ("Simulator: the model (read-only)", "The `geometry`, `model`, `sampling` and `gears` "
         "sections of `config/gear_sim.yaml`; every value there gives its source.",
         P.GEOMETRY + P.MODEL + P.SAMPLING + P.GEARS, defaults),
        ("Simulator: the sensor chain (read-only)", "The `sensors` section of "
         "`config/gear_sim.yaml`, nested there (`sensors: {housing: {...}, ...}`), dotted "
         "in ROS; see [the sensor chain](../model/sensor-chain.md). The modes' frequencies "
         "and the mounted resonance must also lie below 0.45 of the substep rate.",
         P.SENSORS, defaults),
        ("Diagnostics (`gear_diagnostics`)", "", P.DIAGNOSTICS, diag),
        ("Recorder (`gear_recorder`)", "", P.RECORDER, {}),
        ("Example detector (`gear_detector`)", "", P.DETECTOR, {}),
        ("Dataset spec: the top-level settings", "The condition values of a spec "
         "(`base`, `grid`, `random.params`) are the simulator's condition parameters "
         "above, in the same units and ranges.", P.DATASET, {}),
    ]
    out = []
    for title, text, specs, d in parts:
        out += [f"## {title}", ""] + ([text, ""] if text else []) + \
            [parameter_table(specs, d), ""]
    return "\n".join(out)


def topics_reference() -> str:
    from gear_sim_ros import topics as T
    rows = ["| topic | type | QoS | from | what |", "|---|---|---|---|---|"]
    for t in T.TOPICS:
        q = t.qos
        qos = f"{q.reliability}, {q.durability}, {q.history} {q.depth}"
        rows.append(f"| `{t.name}` | `{t.type_name}` | {qos} | {t.publisher} | "
                    f"{_cell(t.text)} |")
    out = ["\n".join(rows), ""]
    for t in T.TOPICS:
        if t.units:
            out += [f"### `{t.name}` columns", "", "| column | unit |", "|---|---|"]
            out += [f"| `{c}` | {_cell(u)} |" for c, u in t.units.items()] + [""]
    return "\n".join(out)


def changelog() -> str:
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    return re.sub(r"^# .*\n", "", text, count=1)


GENERATED = {"cli": cli_reference, "parameters": parameters_reference,
             "topics": topics_reference, "changelog": changelog}


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    return MARKER.sub(lambda m: GENERATED[m.group(1)](), markdown)


ROLE = re.compile(r":(?:class|func|meth|mod|data|attr|exc):<code>~?([\w.]+)</code>")


def on_page_content(html: str, page: Any, config: Any, files: Any) -> str:
    return ROLE.sub(lambda m: f"<code>{m.group(1)}</code>", html)


# --- every public function documented ------------------------------------------------------
def api_modules() -> list[str]:
    text = (ROOT / "docs" / "reference" / "api.md").read_text(encoding="utf-8")
    return re.findall(r"^::: ([\w.]+)", text, re.M)


def undocumented(module: str) -> list[str]:
    """Public functions, classes and methods of ``module`` without a docstring."""
    import griffe
    mod = griffe.load(module, search_paths=[str(ROOT)])
    missing = []

    def visit(obj: Any, prefix: str) -> None:
        for name, m in obj.members.items():
            if name.startswith("_") or m.is_alias:
                continue
            if m.is_function or m.is_class:
                if not (m.docstring and m.docstring.value.strip()):
                    missing.append(f"{prefix}{name}")
                if m.is_class:
                    visit(m, f"{prefix}{name}.")
    visit(mod, f"{module}.")
    return missing


def on_pre_build(config: Any) -> None:
    for module in api_modules():
        for name in undocumented(module):
            log.warning(f"{name} has no docstring (a public function of the API page)")
