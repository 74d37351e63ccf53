"""The report of the sweeps (``gear-sim study --sweeps``): the cases run, the claim map
and its tables written, the figures drawn (matplotlib, headless), and the summary
the command prints, from the records of :mod:`gear_sim_ros.apps.sweeps`."""

from __future__ import annotations

import csv
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...config import SimConfig, load_config
from ...jsonfile import write_json
from ...parameters import FRICTION_MODELS
from ...physics.simulator import ACC_COLUMNS
from ..claims import CLAIMS, SHORT
from ..study import HARMONICS
from ..sweeps import (
    CONVERGENCE_LIMIT,
    DISPLAY,
    PARAMETERS,
    SweepPlan,
    check_arguments,
    plan_sweeps,
    run_cases,
    tables,
    value_label,
)


def run_sweeps(out_dir: str | Path, cfg: SimConfig | None = None, *, quick: bool = False,
               workers: int | None = None, channel: str = "pinion_y",
               settle_s: float | None = None,
               progress: Callable[[str], object] | None = None) -> dict:
    """Run every case of :func:`~gear_sim_ros.apps.sweeps.plan_sweeps` through the engine
    (``workers``: 0 in this process; None: the core count), write the tables and figures
    into ``out_dir`` and return the summary. Arguments are checked before ``out_dir``
    is created."""
    check_arguments(channel, workers)
    cfg = cfg or load_config()
    plan = plan_sweeps(cfg, quick, settle_s)
    say = progress or (lambda msg: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    metrics, failed, run = run_cases(plan, workers, say)
    ch = ACC_COLUMNS.index(channel)
    summary, rows = tables(plan, metrics, failed, ch, channel)
    for name, r in rows.items():
        write_csv(out / f"{name}.csv", r)
    summary["claim_map_markdown"] = claim_table_markdown(
        summary["claim_map"], summary["hertz_pressure_gpa_by_load_nm"])
    (out / "claim_map.md").write_text(summary["claim_map_markdown"])
    summary["run"] = run
    say("writing figures")
    figures(out, plan, metrics, summary, ch, channel)
    summary["run"]["wall_s_with_figures"] = round(time.perf_counter() - t0, 2)
    write_json(out / "sweeps.json", summary)
    summary["files"] = sorted(p.name for p in out.iterdir())
    return summary


def write_csv(path: Path, rows: list[dict]) -> None:
    """A table as CSV (an empty file for no rows)."""
    with open(path, "w", newline="") as f:
        if not rows:
            return
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def claim_table_markdown(rows: list[dict], load_hertz: Mapping[str, Sequence[float]]
                         | None = None) -> str:
    """The claim map as a Markdown table: a row per swept value, a column per claim
    (yes / no and the measure), and the validity flags."""
    cells: dict[tuple, dict] = {}
    for r in rows:
        cells.setdefault((r["parameter"], r["label"]), {})[r["claim"]] = r
    head = "| parameter | value | " + " | ".join(c.text for c in CLAIMS) + " | validity |"
    lines = [head, "|" + "---|" * (len(CLAIMS) + 3)]
    for (p, label), by in cells.items():
        first = next(iter(by.values()))
        value = label + (" (default)" if first["default_point"] else "")
        if p == "load_torque_nm" and load_hertz and label in load_hertz:
            lo, hi = load_hertz[label]
            value += f", P_h {lo:.2f}-{hi:.2f} GPa"
        out = []
        for c in CLAIMS:
            r = by[c.name]
            out.append("failed" if r["holds"] is None else
                       f"**yes** {r['measure_text']}" if r["holds"] else
                       f"no {r['measure_text']} ({r['where']})")
        flags = []
        lost = max(r["contact_loss_samples"] for r in by.values())
        if lost:
            flags.append(f"contact loss ({lost} samples)")
        change = [r["convergence_change"] for r in by.values()
                  if r["convergence_change"] is not None]
        if change:
            worst = max(change)
            flags.append(f"step halved: {worst:.2%}" + (" > 1 %" if worst > CONVERGENCE_LIMIT
                                                        else ""))
        lines.append(f"| {DISPLAY.get(p, p)} | {value} | " + " | ".join(out)
                     + f" | {'; '.join(flags) or 'ok'} |")
    return "\n".join(lines) + "\n"


COLORS = {"none": "tab:blue", "coulomb": "tab:orange", "ehl": "tab:green"}


def figures(out: Path, plan: SweepPlan, metrics: dict, summary: dict, ch: int,
            channel: str) -> None:
    """Every figure of the sweeps into ``out``."""
    import matplotlib
    matplotlib.use("Agg")
    hertz = summary["hertz_pressure_gpa_by_load_nm"]
    rows = [{**r, "label": r["label"] + (f" (P_h {hertz[r['label']][0]:.2f}-"
                                         f"{hertz[r['label']][1]:.2f} GPa)")}
            if r["parameter"] == "load_torque_nm" and r["label"] in hertz else r
            for r in summary["claim_map"]]
    claim_map_figure(out / "claim_map.png", rows,
                     f"Where each claim of the paper holds ({channel}; green: holds, red: "
                     "does not; the number decides it, see the docs)")
    claim_map_by_shape_figure(out / "claim_map_by_shape.png", summary["claim_map_by_shape"],
                              channel)
    severity_figure(out / "sweep_severity.png", plan, metrics, ch, channel)
    for what in ("sidebands", "mesh"):
        parameters_figure(out / f"sweep_parameters_{what}.png", plan, metrics, ch, channel,
                          what)


def claim_map_by_shape_figure(path: Path, shapes: Mapping[str, list], channel: str) -> None:
    """The claims against severity, a grid per breakage shape."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(shapes), 1, figsize=(10, 2.3 * len(shapes) + 0.6))
    for ax, (shape, rows) in zip(np.atleast_1d(axes), shapes.items(), strict=True):
        _claim_grid(ax, rows, title=f"breakage shape {shape}: each claim at each severity")
    fig.suptitle(f"Claims against severity, per breakage shape ({channel})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def severity_figure(path: Path, plan: SweepPlan, metrics: dict, ch: int, channel: str) -> None:
    """First sidebands and the residual against severity, per breakage shape."""
    import matplotlib.pyplot as plt
    shapes_series = dict(plan.sweeps["breakage_shape"])
    fig, axes = plt.subplots(4, len(shapes_series), figsize=(14, 11), sharex=True)
    for j, (shape, series) in enumerate(shapes_series.items()):
        for m in FRICTION_MODELS:
            sev = sorted(s for mm, s in series if mm == m and series[(m, s)] in metrics)
            if not sev:
                continue
            lines = np.array([np.asarray(metrics[series[(m, s)]]["lines"])[ch] for s in sev])
            res = [metrics[series[(m, s)]]["residual_rms"][ch] for s in sev]
            x = 100 * np.asarray(sev)
            for h in range(3):
                axes[h, j].plot(x, lines[:, h, 0], "-o", ms=3, color=COLORS[m],
                                label=f"{m} lower")
                axes[h, j].plot(x, lines[:, h, 2], "--^", ms=3, color=COLORS[m],
                                label=f"{m} upper")
            axes[3, j].plot(x, res, "-o", ms=3, color=COLORS[m], label=m)
        for h, k in enumerate(HARMONICS):
            axes[h, j].set(title=f"{shape}: {k} f_m -/+ f_r", ylabel="peak [m/s^2]")
        axes[3, j].set(title=f"{shape}: residual RMS < 6 kHz", xlabel="severity [%]",
                       ylabel="RMS [m/s^2]")
        for a in axes[:, j]:
            a.grid(alpha=0.3)
            a.set_ylim(bottom=0)
    fig.suptitle(f"First sidebands (lower: solid, upper: dashed) and residual against "
                 f"severity ({channel})")
    fig.tight_layout()
    _legend_below(fig, axes[0, 0])
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def parameters_figure(path: Path, plan: SweepPlan, metrics: dict, ch: int, channel: str,
                      what: str) -> None:
    """The first sidebands at 50 / 100 % (``what`` sidebands) or the mesh lines healthy and
    at 100 % (mesh) against each swept parameter."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullLocator
    fig, axes = plt.subplots(3, len(PARAMETERS), figsize=(15, 9))
    for j, p in enumerate(PARAMETERS):
        pts = plan.sweeps[p]
        xs = np.array([float(v) for v, _ in pts])
        for m in FRICTION_MODELS:
            for s, style in ((1.0, "-"), (0.5, ":")) if what == "sidebands" else \
                    ((0.0, "-"), (1.0, ":")):
                keys = [series[(m, s)] for _, series in pts]
                if any(k not in metrics for k in keys):
                    continue
                a = np.array([np.asarray(metrics[k]["lines"])[ch] for k in keys])
                for h in range(3):
                    if what == "sidebands":
                        axes[h, j].plot(xs, a[:, h, 0], style + "v", ms=4, color=COLORS[m],
                                        label=f"{m} {s:.0%} lower")
                        axes[h, j].plot(xs, a[:, h, 2], style + "^", ms=4, color=COLORS[m],
                                        label=f"{m} {s:.0%} upper")
                    else:
                        axes[h, j].plot(xs, a[:, h, 1], style + "o", ms=4, color=COLORS[m],
                                        label=f"{m} {s:.0%}")
        for h, k in enumerate(HARMONICS):
            ax = axes[h, j]
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xticks(xs, [value_label(p, v) for v in xs])
            ax.xaxis.set_minor_locator(NullLocator())
            ax.set(title=f"{k} f_m -/+ f_r" if what == "sidebands" else f"{k} f_m",
                   ylabel="peak [m/s^2]")
            if h == 2:
                ax.set_xlabel(DISPLAY[p])
            ax.grid(alpha=0.3, which="both")
    fig.suptitle(("First sidebands (v lower, ^ upper; solid 100 %, dotted 50 %)"
                  if what == "sidebands" else "Mesh lines (solid healthy, dotted 100 %)")
                 + f" against the swept parameters ({channel})")
    fig.tight_layout()
    _legend_below(fig, axes[0, 0])
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def claim_map_figure(path: Path, rows: list[dict], title: str) -> None:
    """The grid swept values (rows, grouped by parameter) x claims (columns), coloured
    holds / does not hold, the measure written in, validity flags marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len({(r["parameter"], r["label"]) for r in rows})
    fig, ax = plt.subplots(figsize=(10.5, 0.34 * n + 2.4))
    _claim_grid(ax, rows, groups=True, transpose=True)
    ax.set_title(_wrap(title, 90), fontsize=10)
    fig.text(0.01, 0.005, _wrap("hatched: contact loss (F_n < 0) in a case of the cell; '!': a "
                                f"line changed by > {CONVERGENCE_LIMIT:.0%} with the step "
                                "halved; bold: the config's operating point", 120), fontsize=8)
    fig.tight_layout(rect=(0, 0.025, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _claim_grid(ax: Any, rows: list[dict], title: str = "", groups: bool = False,
                transpose: bool = False) -> None:
    """Claims x swept values (``transpose``: values x claims)."""
    cols: list[tuple] = []
    for r in rows:
        if (r["parameter"], r["label"]) not in cols:
            cols.append((r["parameter"], r["label"]))
    by = {(r["claim"], r["parameter"], r["label"]): r for r in rows}
    green, red, grey = (0.55, 0.85, 0.55), (0.95, 0.55, 0.5), (0.8, 0.8, 0.8)
    for i, claim in enumerate(CLAIMS):
        for j, col in enumerate(cols):
            r = by[(claim.name, col[0], col[1])]
            color = grey if r["holds"] is None else green if r["holds"] else red
            hatch = "///" if r["contact_loss_samples"] else None
            x, y = (i, j) if transpose else (j, i)
            ax.add_patch(plt_rectangle(x, y, color, hatch))
            text = "failed" if r["holds"] is None else r["measure_text"]
            change = r.get("convergence_change")
            if change is not None and change > CONVERGENCE_LIMIT:
                text += "!"
            ax.text(x + 0.5, y + 0.5, text, ha="center", va="center",
                    fontsize=8 if transpose else 7)
    n_claims, n_cols = len(CLAIMS), len(cols)
    claim_labels = [_wrap(c.text, 30 if transpose else 28) for c in CLAIMS]
    labels = [col[1] for col in cols]
    defaults = [by[(CLAIMS[0].name, col[0], col[1])]["default_point"] for col in cols]
    if transpose:
        ax.set_xlim(0, n_claims)
        ax.set_ylim(n_cols, 0)
        ax.xaxis.tick_top()
        ax.set_xticks(np.arange(n_claims) + 0.5, claim_labels, fontsize=8)
        ax.set_yticks(np.arange(n_cols) + 0.5, labels, fontsize=8)
        value_ticks = ax.get_yticklabels()
    else:
        ax.set_xlim(0, n_cols)
        ax.set_ylim(n_claims, 0)
        ax.set_yticks(np.arange(n_claims) + 0.5, claim_labels, fontsize=8)
        ax.set_xticks(np.arange(n_cols) + 0.5, labels, fontsize=7, rotation=90)
        value_ticks = ax.get_xticklabels()
    for t, d in zip(value_ticks, defaults, strict=True):
        if d:
            t.set_fontweight("bold")
    ax.tick_params(length=0)
    if groups:
        start = 0
        for j in range(1, n_cols + 1):
            if j == n_cols or cols[j][0] != cols[start][0]:
                name = DISPLAY.get(cols[start][0], cols[start][0])
                if transpose:
                    name = _wrap(name, max(10, int(2.2 * (j - start))))
                    ax.text(-0.2, (start + j) / 2, name, ha="center", va="center",
                            rotation=90, fontsize=9, fontweight="bold",
                            transform=ax.get_yaxis_transform())
                    if j < n_cols:
                        ax.axhline(j, color="k", lw=1.5)
                else:
                    ax.text((start + j) / 2, -0.15, name, ha="center", va="bottom",
                            fontsize=8, fontweight="bold")
                    if j < n_cols:
                        ax.axvline(j, color="k", lw=1.5)
                start = j
    if title:
        ax.set_title(title, fontsize=9)


def plt_rectangle(x: float, y: float, color: tuple, hatch: str | None) -> Any:
    from matplotlib.patches import Rectangle
    return Rectangle((x, y), 1, 1, facecolor=color, edgecolor="white", lw=1, hatch=hatch)


def _wrap(text: str, width: int) -> str:
    import textwrap
    return "\n".join(textwrap.wrap(text, width))


def _legend_below(fig: Any, ax: Any) -> None:
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0),
               ncol=min(len(labels), 6), frameon=False)


def print_summary(summary: dict, say: Callable[[str], object]) -> None:
    """The claim map and the validity report, as the command prints them."""
    say("where each claim of the paper holds (claim_map.csv, claim_map.png):")
    say(summary["claim_map_markdown"])
    say("tests: " + "; ".join(f"{c['claim']}: {c['test']}" for c in summary["claims"].values()))
    say("Hertz pressure over the path of contact, by load: " + ", ".join(
        f"{k} N m {v[0]:.2f}-{v[1]:.2f} GPa"
        for k, v in summary["hertz_pressure_gpa_by_load_nm"].items()))
    lost = summary["contact_loss_cases"]
    say(f"contact loss (F_n < 0, outside the model): {len(lost)} case(s)"
        + (": " + ", ".join(f"{k} ({n})" for k, n in lost.items()) if lost else ""))
    conv = summary["convergence"]
    worst = max(conv, key=lambda r: r["max_change"]) if conv else None
    say(f"step halved at the extremes ({len(conv)} cases): largest change "
        + (f"{worst['max_change']:.2%} ({worst['case']}: mesh lines "
           f"{worst['max_change_mesh']:.2%} at {worst['worst_mesh']}, first sidebands "
           f"{worst['max_change_sidebands']:.2%} at {worst['worst_sidebands']})"
           if worst else "-")
        + f"; {len(summary['convergence_flagged'])} case(s) above "
        f"{summary['convergence_limit']:.0%}"
        + (": " + ", ".join(summary["convergence_flagged"])
           if summary["convergence_flagged"] else ""))
    changed = [v for v in summary["convergence_verdicts"] if not v["same_verdict"]]
    say("claim verdicts there with the step halved: " + (
        "; ".join(f"{v['claim']} at {v['parameter']} {v['value']:g}: {v['holds']} -> "
                  f"{v['holds_step_halved']}" for v in changed) if changed else
        f"all {len(summary['convergence_verdicts'])} unchanged (measures: " + ", ".join(
            f"{v['parameter'].split('_')[0]} {SHORT[v['claim']]} "
            f"{_num(v['measure'])} -> {_num(v['measure_step_halved'])}"
            for v in summary["convergence_verdicts"]) + ")"))


def _num(x: Any) -> str:
    return "-" if x is None else f"{float(x):.4g}"
