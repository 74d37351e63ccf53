"""The paper's claims as functions of a series of cases (no rclpy).

A series maps (friction model, severity) to the (3 harmonics, lower sideband /
mesh line / upper sideband) peak amplitudes on one channel; each claim returns
whether it holds and the one number that decides it (:class:`ClaimResult`). The
sweeps (:mod:`.sweeps`) map them over the parameters that decide them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from ..parameters import FRICTION_MODELS
from .study import HARMONICS

#: a first sideband "is there" above this fraction of its mesh line (the plain
#: study's test of healthy sidebands uses the same)
PRESENCE = 1e-5
#: "more than 50 %"
EHL_RAISE = 1.5

#: (friction model, severity) -> (3 harmonics, 3: lower sideband, mesh line, upper sideband)
Lines = Mapping[tuple[str, float], np.ndarray]


@dataclass
class ClaimResult:
    """One claim on one series: the verdict, the number that decides it, and where
    that number was found (friction model, severity, line)."""

    holds: bool
    measure: float
    where: str
    detail: dict = field(default_factory=dict)


def line_name(h: int, side: int) -> str:
    """``1f_m-f_r``: a first sideband of harmonic ``h`` (0-based), ``side`` 0 lower, 2 upper."""
    return f"{HARMONICS[h]}f_m{'-' if side == 0 else '+'}f_r"


def _severities(lines: Lines, model: str) -> list[float]:
    return sorted(s for m, s in lines if m == model)


def _models(lines: Lines) -> list[str]:
    return [m for m in FRICTION_MODELS if any(k[0] == m for k in lines)]


def sidebands_only_with_fault(lines: Lines) -> ClaimResult:
    """Every first sideband below PRESENCE x its mesh line at severity 0, above it
    with a fault (all models, harmonics and sides in ``lines``)."""
    healthy = [k for k in lines if k[1] == 0.0]
    faulty = [k for k in lines if k[1] > 0.0]
    if not healthy or not faulty:
        raise ValueError("sidebands_only_with_fault needs severity 0 and a faulty severity")

    def rel(k: tuple[str, float]) -> np.ndarray:
        a = np.asarray(lines[k], dtype=float)
        return a[:, [0, 2]] / a[:, [1]]           # (3 harmonics, 2 sides)
    h_max, h_where = max((float(rel(k)[h, j]), f"{k[0]} 0% {line_name(h, 2 * j)}")
                         for k in healthy for h in range(3) for j in range(2))
    f_min, f_where = min((float(rel(k)[h, j]), f"{k[0]} {k[1]:.0%} {line_name(h, 2 * j)}")
                         for k in faulty for h in range(3) for j in range(2))
    return ClaimResult(bool(h_max < PRESENCE < f_min), f_min, f_where,
                       {"healthy_max_over_mesh": h_max, "healthy_max_at": h_where,
                        "faulty_min_over_mesh": f_min, "presence": PRESENCE})


def sidebands_rise_with_severity(lines: Lines) -> ClaimResult:
    """Every first sideband strictly increasing from each severity to the next
    (per model, harmonic and side): the smallest step ratio must exceed 1."""
    worst, where = math.inf, ""
    steps = 0
    for m in _models(lines):
        sev = _severities(lines, m)
        for lo, hi in zip(sev, sev[1:], strict=False):
            a, b = np.asarray(lines[(m, lo)], float), np.asarray(lines[(m, hi)], float)
            for h in range(3):
                for side in (0, 2):
                    x, y = a[h, side], b[h, side]
                    r = y / x if x > 0 else (math.inf if y > 0 else 1.0)
                    steps += 1
                    if r < worst:
                        worst, where = float(r), f"{m} {lo:.0%}->{hi:.0%} {line_name(h, side)}"
    if not steps:
        raise ValueError("sidebands_rise_with_severity needs two severities of a model")
    return ClaimResult(bool(worst > 1.0), worst, where, {"steps": steps})


def ehl_raises_3rd_harmonic_sidebands(lines: Lines) -> ClaimResult:
    """EHL / none > 1.5 at 3 f_m -/+ f_r, at every faulty severity, both sides."""
    worst, where = math.inf, ""
    sev = [s for s in _severities(lines, "ehl") if s > 0 and ("none", s) in lines]
    if not sev:
        raise ValueError("ehl_raises_3rd_harmonic_sidebands needs ehl and none at a fault")
    ratios = {}
    for s in sev:
        e, n = np.asarray(lines[("ehl", s)], float), np.asarray(lines[("none", s)], float)
        ratios[f"{s:.0%}"] = [float(e[2, side] / n[2, side]) for side in (0, 2)]
        for side in (0, 2):
            r = float(e[2, side] / n[2, side])
            if r < worst:
                worst, where = r, f"{s:.0%} {line_name(2, side)}"
    return ClaimResult(bool(worst > EHL_RAISE), worst, where,
                       {"threshold": EHL_RAISE, "ehl_over_none_lower_upper": ratios})


def friction_raises_mesh_harmonics(lines: Lines) -> ClaimResult:
    """Mesh line with coulomb and with ehl friction > friction-free, every harmonic
    and severity of the series: the smallest ratio must exceed 1."""
    worst, where = math.inf, ""
    per_harmonic = [math.inf] * 3
    for m in ("coulomb", "ehl"):
        for s in _severities(lines, m):
            if ("none", s) not in lines:
                continue
            f, n = np.asarray(lines[(m, s)], float), np.asarray(lines[("none", s)], float)
            for h in range(3):
                r = float(f[h, 1] / n[h, 1])
                per_harmonic[h] = min(per_harmonic[h], r)
                if r < worst:
                    worst, where = r, f"{m} {s:.0%} {HARMONICS[h]}f_m"
    if not math.isfinite(worst):
        raise ValueError("friction_raises_mesh_harmonics needs none and a friction model")
    return ClaimResult(bool(worst > 1.0), worst, where,
                       {"min_ratio_per_harmonic": per_harmonic})


@dataclass(frozen=True)
class Claim:
    name: str
    text: str               # the paper's claim
    test: str               # what is computed, and when it holds
    measure: str            # what the number in the map is
    fmt: str                # how the map writes it
    threshold: float        # the measure's bound (above it: holds)
    fn: Callable[[Lines], ClaimResult]


CLAIMS = (
    Claim("sidebands_only_with_fault", "sidebands appear only with a fault",
          f"every first sideband k f_m -/+ f_r (k = 1..3, all friction models) < {PRESENCE:g} "
          "x its mesh line at 0 %, > it with a fault",
          "smallest faulty first sideband / its mesh line", ".1e", PRESENCE,
          sidebands_only_with_fault),
    Claim("sidebands_rise_with_severity", "first sidebands rise with severity",
          "every first sideband (k = 1..3, both sides, all friction models) strictly "
          "increasing from each severity of the series to the next",
          "smallest ratio of a first sideband to itself one severity step lower", ".3g", 1.0,
          sidebands_rise_with_severity),
    Claim("ehl_raises_3rd_harmonic_sidebands",
          "EHL raises the 3rd-harmonic first sidebands by > 50 % over no friction",
          f"EHL / none at 3 f_m -/+ f_r > {EHL_RAISE:g} at every faulty severity, both sides",
          "smallest EHL / none at 3 f_m -/+ f_r", ".2f", EHL_RAISE,
          ehl_raises_3rd_harmonic_sidebands),
    Claim("friction_raises_mesh_harmonics", "friction raises the mesh harmonics",
          "mesh line at k f_m (k = 1..3) with Coulomb and with EHL > friction-free at every "
          "severity of the series", "smallest Coulomb or EHL / none at k f_m", ".4f", 1.0,
          friction_raises_mesh_harmonics),
)
CLAIM_NAMES = tuple(c.name for c in CLAIMS)
#: one word per claim, for one-line reports
SHORT = dict(zip(CLAIM_NAMES, ("fault-only", "rise", "ehl-3rd", "friction-mesh"), strict=True))


def fmt_measure(claim: Claim, x: float) -> str:
    """A claim's measure as the map writes it (never rounded onto its threshold)."""
    if not math.isfinite(x):
        return str(x)
    text = format(x, claim.fmt)
    if x != claim.threshold and text == format(claim.threshold, claim.fmt):
        return format(x, ".3e" if "e" in claim.fmt else ".6f")   # rounded onto the bound
    return text
