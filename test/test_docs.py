"""The README and the documentation site, held to the code.

* the README is short and shows the two quick-start commands on its first screen;
* the guide's topic table names exactly the registry's topics;
* the generated reference pages (docs/hooks.py) list every parameter with its
  range and default, and every command;
* every shell command of the README and the docs that can run here is run, in
  order, page by page, with small durations (a spec of the page shrunk to a
  few short cases); the test names the ones it cannot run and why.

The site itself is built by the test command (``mkdocs build --strict``), so a
broken link, anchor or page fails CI there; a test plants a broken link in a copy
of the site and runs the README's own mkdocs invocation on it, so a flag that
disarms strict mode (``-q`` does: it drops the warnings strict mode counts) or a
loosened ``validation`` fails here.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from gear_sim_ros import topics as T
from gear_sim_ros.config import read_parameters
from gear_sim_ros.parameters import (
    DATASET,
    DETECTOR,
    DIAGNOSTICS,
    GEARS,
    GEOMETRY,
    MODEL,
    RECORDER,
    SAMPLING,
    STREAM,
    condition_specs,
    default_of,
)

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
MAX_README_LINES = 250


def hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", DOCS / "hooks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_readme_is_short_and_its_two_commands_come_first():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= MAX_README_LINES, len(lines)
    blocks = [i for i, line in enumerate(lines) if line.startswith("```bash")]
    assert len(blocks) >= 2 and blocks[1] < 50, blocks     # on its first screen


def readme_mkdocs_command() -> list[str]:
    """The mkdocs invocation of the README's test command, as its arguments."""
    text = (ROOT / "README.md").read_text().replace("\\\n", " ")
    found = re.search(r"(\S*mkdocs build[^&;\n]*)", text)
    assert found, "the README's test command does not build the docs"
    return shlex.split(found.group(1))


@pytest.mark.parametrize("plant", ["link", "anchor"])
def test_the_readme_docs_build_fails_on_a_broken_link(plant, tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    for name in ("gear_sim_ros", "config"):        # read, never written: linked
        (site / name).symlink_to(ROOT / name)
    # a real copy of the pages (the planted error must not touch the tree)
    subprocess.run(["cp", "-r", str(DOCS), str(site / "docs")], check=True)
    for name in ("mkdocs.yml", "CHANGELOG.md", "README.md"):
        (site / name).write_bytes((ROOT / name).read_bytes())
    page = site / "docs" / "index.md"
    target = "guide/no-such-page.md" if plant == "link" else "guide/datasets.md#no-such-anchor"
    page.write_text(page.read_text() + f"\nSee [nowhere]({target}).\n")
    argv = readme_mkdocs_command()
    argv[0] = str(Path(sys.executable).with_name("mkdocs"))
    argv += ["--site-dir", str(tmp_path / "out")]
    done = subprocess.run(argv, cwd=site, capture_output=True, text=True, timeout=300)
    assert done.returncode != 0, (argv, done.stderr[-2000:])
    assert "no-such" in done.stderr, done.stderr[-2000:]


def test_the_guides_topic_table_names_the_registrys_topics():
    text = (DOCS / "guide" / "nodes-and-topics.md").read_text()
    table = text.split("| topic | type | from | what |", 1)[1].split("\n\n", 1)[0]
    named = {re.match(r"\| `([^`]+)`", row).group(1) for row in table.splitlines()[2:]}
    registry = {t.name for t in T.TOPICS} | {T.VIBRATION.ack}
    # the detector's alarm and ROS's parameter events have their own pages
    assert named == registry - {T.ALARM.name, T.PARAMETER_EVENTS.name}, named ^ registry


def _rows(markdown: str) -> dict[str, list[str]]:
    out = {}
    for line in markdown.splitlines():
        m = re.match(r"\| `([^`]+)` \|(.*)\|$", line)
        if m:
            out[m.group(1)] = [c.strip() for c in m.group(2).split(" | ")]
    return out


#: the generated page's sections (title starts) of each table
SECTIONS = {"simulator": "Simulator", "diagnostics": "Diagnostics", "recorder": "Recorder",
            "detector": "Example detector", "dataset": "Dataset spec"}


@pytest.mark.parametrize("specs,name", [
    (tuple(condition_specs(58)) + STREAM + GEOMETRY + MODEL + SAMPLING + GEARS, "simulator"),
    (DIAGNOSTICS, "diagnostics"), (RECORDER, "recorder"), (DETECTOR, "detector"),
    (DATASET, "dataset")])
def test_the_parameter_reference_lists_every_parameter_with_its_range(specs, name):
    page = hooks().parameters_reference()
    sections = [s for s in page.split("\n## ") if s.lstrip("# ").startswith(SECTIONS[name])]
    rows = _rows("\n".join(sections))
    defaults, _ = read_parameters(None)
    for s in specs:
        assert s.name in rows, s.name
        typ, rng, default, live, _text = rows[s.name]
        assert typ == s.type.__name__
        if s.choices:
            assert rng == ", ".join(s.choices)
        elif s.low is not None:
            assert f"{s.low:g}" in rng and f"{s.high:g}" in rng if s.high is not None \
                else f"{s.low:g}" in rng, (s.name, rng)
        assert live == ("read-only" if s.read_only else "live")
        want = default_of(s, defaults) if name == "simulator" else s.default
        if want is not None:
            assert default == repr(want).replace("|", "\\|"), (s.name, default)


def test_the_cli_reference_has_every_command():
    from gear_sim_ros import cli
    from gear_sim_ros.ros.help import NODE_COMMANDS
    page = hooks().cli_reference()
    for name in list(NODE_COMMANDS) + list(cli.COMMANDS):
        assert f"## gear-sim {name}\n" in page, name
        assert "usage:" in page.split(f"## gear-sim {name}\n", 1)[1].split("## ", 1)[0]


# --- the shell commands of the pages ---------------------------------------------------------
#: commands that cannot run here, by a fragment, with the reason
NOT_HERE = {"--scheduler tcp://HOST": "needs a Dask cluster on another host",
            "pip install": "installs packages (the test command did)",
            "python3 -m venv": "makes a venv (the test command did)"}


def commands(page: Path) -> list[str]:
    """The gear-sim commands of a page's bash blocks, in order (continuations joined,
    ``&&`` chains split, comments dropped)."""
    out = []
    for block in re.findall(r"```bash\n(.*?)```", page.read_text(), re.S):
        for line in block.replace("\\\n", " ").splitlines():
            for part in line.split(" && "):
                part = part.split("  #")[0].strip().lstrip("&").strip()
                if re.match(r"(\.venv/bin/)?gear-sim ", part):
                    out.append(part)
    return out


PAGES = [p for p in [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))] if commands(p)]


def shrunk_spec(page: Path) -> str:
    """The page's first YAML spec with short cases: 0.3 s each, one draw per grid point."""
    doc = yaml.safe_load(re.findall(r"```yaml\n(.*?)```", page.read_text(), re.S)[0])
    doc["duration_s"] = 0.3
    doc["settle_s"] = 0.1
    doc.pop("scenario", None)
    doc.pop("profile", None)
    if "random" in doc:
        doc["random"]["cases"] = 1
    return yaml.safe_dump(doc)


@pytest.mark.system
@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_shell_commands_of_a_page_run(page, tmp_path):
    (tmp_path / "config").symlink_to(ROOT / "config")
    if "spec.yaml" in " ".join(commands(page)):
        (tmp_path / "spec.yaml").write_text(shrunk_spec(page))
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    ran = 0
    for cmd in commands(page):
        if any(k in cmd for k in NOT_HERE):
            continue
        argv = shlex.split(re.sub(r"duration_s:=[\d.]+", "duration_s:=1.0", cmd))
        argv = [sys.executable, "-m", "gear_sim_ros.cli"] + argv[1:]
        r = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True,
                           timeout=300, stdin=subprocess.DEVNULL)
        assert r.returncode == 0, (cmd, r.stderr[-3000:])
        assert "Traceback" not in r.stderr, (cmd, r.stderr[-3000:])
        ran += 1
    assert ran, page
