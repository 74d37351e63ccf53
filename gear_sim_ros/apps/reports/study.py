"""The report of the paper's study: the nine cases run, their tables written, and
Figures 1, 2, 4, 5, 6 drawn (matplotlib, headless) from the records of
:mod:`gear_sim_ros.apps.study`."""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...config import SimConfig, load_config
from ...errors import ParameterError, check_range
from ...jsonfile import write_json
from ...physics.friction import FRICTION_MODELS, mu_along_path, path_kinematics
from ...physics.mesh import build_mesh_table
from ...physics.model import Condition, nominal_normal_load
from ...physics.simulator import ACC_COLUMNS
from ..study import (
    HARMONICS,
    SEVERITIES,
    CaseResult,
    operating_point_text,
    run_cases,
    summarize,
)

COLORS = {"none": "tab:blue", "coulomb": "tab:orange", "ehl": "tab:green"}


def run_study(out_dir: str | os.PathLike[str], cfg: SimConfig | None = None,
              channel: str = "pinion_y", settle_s: float = 0.5,
              progress: Callable[[str], object] | None = None) -> dict:
    """Run the nine cases, write figures and tables into ``out_dir``; return the summary.

    The arguments are checked (ParameterError) before ``out_dir`` is created."""
    if channel not in ACC_COLUMNS:
        raise ParameterError("channel", channel, "one of " + ", ".join(ACC_COLUMNS))
    settle_s = check_range("settle_s", settle_s, 0)
    cfg = cfg or load_config()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda msg: None)
    say(operating_point_text(cfg))
    results = run_cases(cfg, settle_s, say)
    summary = summarize(cfg, results, channel)
    write_tables(out, summary)
    say("writing figures")
    figures(out, cfg, results, ACC_COLUMNS.index(channel), channel,
            summary["operating_point"]["coulomb_mu_used"])
    summary["files"] = sorted(p.name for p in out.iterdir())
    return summary


def write_tables(out: Path, summary: dict) -> None:
    """``study_table.csv`` (the rows), ``study_table.json`` (all), ``conclusions.json``."""
    rows = summary["rows"]
    with open(out / "study_table.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    write_json(out / "study_table.json", summary)
    write_json(out / "conclusions.json", summary["conclusions"])




def figures(out: Path, cfg: SimConfig, results: Sequence[CaseResult], ch: int, channel: str,
            coul: float) -> None:
    """The five figures into ``out``."""
    import matplotlib
    matplotlib.use("Agg")
    fig1_mesh_stiffness(out / "fig1_mesh_stiffness.png", cfg)
    fig2_friction(out / "fig2_friction_coefficient.png", cfg, coul)
    by = {(r.friction_model, r.severity): r for r in results}
    fig4_time_and_spectrum(out / "fig4_time_and_spectrum.png", cfg, by, results[0].freqs, ch,
                           channel)
    fig5_mesh_harmonics(out / "fig5_mesh_harmonics.png", cfg, by, ch, channel)
    fig6_sidebands(out / "fig6_sidebands.png", by, ch, channel)


def fig1_mesh_stiffness(path: Path, cfg: SimConfig) -> None:
    """Figure 1: the mesh stiffness over one pinion revolution, healthy and broken."""
    import matplotlib.pyplot as plt
    p, cond, g = cfg.params, cfg.condition, cfg.params.geometry
    fn0 = nominal_normal_load(p, cond)
    fig, ax = plt.subplots(figsize=(9, 3.8))
    for s, c in zip(SEVERITIES, ("k", "tab:orange", "tab:red"), strict=True):
        t = build_mesh_table(g, k0=p.k0, friction_model="none", lubricant=cond.lubricant,
                             pinion_speed=cond.speed, normal_load=fn0, severity=s,
                             broken_tooth=int(cond.broken_tooth), per_mesh=p.table_per_mesh)
        ax.plot(np.degrees(t.angle), t.mesh_stiffness / 1e8, color=c, lw=0.8,
                label="healthy" if s == 0 else f"{s:.0%} tooth breakage")
    ax.set(xlabel="pinion angle [deg]", ylabel="mesh stiffness K_m [1e8 N/m]",
           title="Figure 1: time-varying mesh stiffness, K_m = k0 L", xlim=(0, 360))
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig2_friction(path: Path, cfg: SimConfig, coul: float) -> None:
    """Figure 2: the friction coefficient along the path of contact, per model."""
    import matplotlib.pyplot as plt
    p, cond, g = cfg.params, cfg.condition, cfg.params.geometry
    fn0 = nominal_normal_load(p, cond)
    x = np.linspace(0, g.path_length, 801)[1:-1]
    kin = path_kinematics(g, x, cond.speed)
    mu = mu_along_path(g, cond.lubricant, kin, fn0 / g.mean_contact_length)
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.plot(x * 1e3, np.zeros_like(x), color=COLORS["none"], label="friction-free")
    ax.plot(x * 1e3, np.full_like(x, coul), color=COLORS["coulomb"],
            label=f"Coulomb (mean EHL) mu = {coul:.4f}")
    ax.plot(x * 1e3, mu, color=COLORS["ehl"], label="EHL (Xu et al. 2007)")
    ax.axvline(g.pitch_point_x * 1e3, color="grey", ls="--", lw=0.8)
    ax.text(g.pitch_point_x * 1e3, ax.get_ylim()[1] * 0.95, " pitch point", color="grey",
            va="top")
    ax.set(xlabel="position along the path of contact [mm]", ylabel="friction coefficient mu",
           title=f"Figure 2: friction models ({cond.viscosity * 1e3:g} mPa s, "
                 f"{cond.speed * 60 / 2 / math.pi:g} rpm)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    _legend_below(fig, ax)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def fig4_time_and_spectrum(path: Path, cfg: SimConfig, by: Mapping[tuple, CaseResult],
                           freqs: np.ndarray, ch: int, channel: str) -> None:
    """Figure 4: one pinion revolution and the spectrum, healthy and 100 % broken."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(12, 7))
    for row, s in enumerate((0.0, 1.0)):
        for m in FRICTION_MODELS:
            r = by[(m, s)]
            axes[row, 0].plot(r.time * 1e3, r.signal[ch], lw=0.6, color=COLORS[m], label=m)
            axes[row, 1].semilogy(freqs, np.maximum(r.spectrum[ch], 1e-7), lw=0.6,
                                  color=COLORS[m], label=m)
        if s > 0:
            _mark_broken_tooth(axes[row, 0], by[(FRICTION_MODELS[0], s)], cfg.condition)
        state = "healthy" if s == 0 else "100 % tooth breakage"
        axes[row, 0].set(title=f"({'ac'[row]}) {state}: time signal", xlabel="time [ms]",
                         ylabel=f"{channel} acceleration [m/s^2]")
        axes[row, 1].set(title=f"({'bd'[row]}) {state}: spectrum", xlabel="frequency [Hz]",
                         ylabel="amplitude [m/s^2]", xlim=(0, 6000), ylim=(1e-5, None))
        for a in axes[row]:
            a.grid(alpha=0.3)
    fig.suptitle("Figure 4: vibration of the pinion bearing (y, line of action), one pinion "
                 "revolution and spectrum of a synchronous record")
    fig.tight_layout()
    _legend_below(fig, axes[0, 0], line_width=2.0)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def _bars(ax: Any, values: Mapping[str, Sequence[float]], title: str, ylabel: str) -> None:
    """Grouped bars: one group per severity, one bar per friction model."""
    width = 0.26
    xs = np.arange(len(SEVERITIES))
    for j, m in enumerate(FRICTION_MODELS):
        ax.bar(xs + (j - 1) * width, values[m], width, color=COLORS[m], label=m)
    ax.set_xticks(xs, [f"{s:.0%}" for s in SEVERITIES])
    ax.set(title=title, xlabel="tooth breakage", ylabel=ylabel)
    ax.grid(alpha=0.3, axis="y")


def fig5_mesh_harmonics(path: Path, cfg: SimConfig, by: Mapping[tuple, CaseResult], ch: int,
                        channel: str) -> None:
    """Figure 5: the peaks at the first three mesh harmonics."""
    import matplotlib.pyplot as plt
    cond, g = cfg.condition, cfg.params.geometry
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    mesh_hz = g.teeth_pinion * cond.speed / (2 * math.pi)
    for h, k in enumerate(HARMONICS):
        vals = {m: [by[(m, s)].lines[ch, h, 1] for s in SEVERITIES] for m in FRICTION_MODELS}
        _bars(axes[h], vals, f"{k} x mesh frequency ({k * mesh_hz:.0f} Hz)", "peak [m/s^2]")
    fig.suptitle(f"Figure 5: spectral peaks at the mesh harmonics ({channel})")
    fig.tight_layout()
    _legend_below(fig, axes[0])
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def fig6_sidebands(path: Path, by: Mapping[tuple, CaseResult], ch: int, channel: str) -> None:
    """Figure 6: the first sidebands k f_m -/+ f_r of the first three harmonics."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5))
    for h, k in enumerate(HARMONICS):
        for side, (idx, name) in enumerate(((0, "lower f_sb = k f_m - f_r"),
                                            (2, "upper f_sb = k f_m + f_r"))):
            vals = {m: [by[(m, s)].lines[ch, h, idx] for s in SEVERITIES]
                    for m in FRICTION_MODELS}
            _bars(axes[side, h], vals, f"{name.split()[0]} sideband, harmonic {k}",
                  "peak [m/s^2]")
    fig.suptitle(f"Figure 6: sidebands k f_m -/+ f_r around the mesh harmonics ({channel})")
    fig.tight_layout()
    _legend_below(fig, axes[0, 0])
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def _mark_broken_tooth(ax: Any, r: CaseResult, cond: Condition) -> None:
    """Shade where the broken tooth is in mesh (from the pinion angle, on the
    accelerometers' time): the record starts wherever the settle ended."""
    t = r.time * 1e3
    m = r.broken_in_mesh.astype(int)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], m, [0]])))
    dt = t[1] - t[0]
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(t[a], t[b - 1] + dt, color="tab:red", alpha=0.12, lw=0)
        ax.text(t[a], 0.98, f" tooth {int(cond.broken_tooth)} in mesh", fontsize=8,
                va="top", color="tab:red", transform=ax.get_xaxis_transform())


def _legend_below(fig: Any, ax: Any, line_width: float | None = None) -> None:
    """One legend for the whole figure, under it: inside an axes a legend hides
    whatever data fall behind it, and where that is depends on the channel and
    the model. Save with ``bbox_inches="tight"`` to keep it in the image."""
    handles, labels = ax.get_legend_handles_labels()
    leg = fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                     ncol=len(labels), frameon=False)
    if line_width:
        # the plots' hairlines are too thin to tell the colours apart in a legend
        for h in leg.legend_handles:
            h.set_linewidth(line_width)
