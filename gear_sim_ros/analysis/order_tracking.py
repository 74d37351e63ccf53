"""Computed order tracking from a tachometer: the shaft angle estimated from the pulses.

A test rig gives no exact angle: it gives a tacho channel, N pulses per revolution,
sampled with the vibration. Computed order tracking estimates the angle from the
pulses' times and resamples the vibration at equal angle increments, so a TSA or an
order spectrum can start from what a rig gives:

1. :func:`edge_times`: the rising edges' times, where the channel crosses a threshold
   (half its range by default), interpolated linearly between samples;
2. :func:`angle_from_tacho`: the angle at each sample, a cubic spline through
   (edge time, 2 pi k / N), valid between the first and the last edge (the angle's
   zero is the first edge);
3. :func:`order_resample`: the signal at ``points_per_rev`` equal angle steps per
   revolution, low-pass filtered first (zero phase) when the angle steps come slower
   than the samples, then interpolated with a cubic spline.

The TSA of :func:`gear_sim_ros.analysis.indicators.tsa` takes the estimated angle as it
takes the exact one. Both the tacho and the vibration pass the same DAQ filter, so its
delay does not shift one against the other.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline
from scipy.signal import butter, sosfiltfilt

from ..errors import check_range
from .errors import AnalysisError
from .indicators import revolution_grid


def edge_times(x: npt.ArrayLike, fs: float, threshold: float | None = None) -> np.ndarray:
    """Times [s] of the rising crossings of ``threshold`` (default: halfway between the
    channel's minimum and maximum), linearly interpolated between samples."""
    sig = np.asarray(x, dtype=float)
    check_range("fs", fs, 0.0, None, low_open=True)
    if sig.ndim != 1 or sig.size < 2:
        raise AnalysisError(f"tacho = {sig.shape} samples is not allowed: one channel of 2 or "
                            "more samples")
    level = 0.5 * (float(sig.min()) + float(sig.max())) if threshold is None else float(threshold)
    i = np.flatnonzero((sig[:-1] < level) & (sig[1:] >= level))
    return (i + (level - sig[i]) / (sig[i + 1] - sig[i])) / fs


@dataclass(frozen=True)
class TachoAngle:
    """The estimated shaft angle [rad] at samples ``start`` .. ``stop - 1`` (the first to
    the last edge), zero at the first edge; ``edges`` their times [s]."""

    angle: np.ndarray
    start: int
    stop: int
    edges: np.ndarray


def angle_from_tacho(tacho: npt.ArrayLike, fs: float, pulses_per_rev: int,
                     threshold: float | None = None) -> TachoAngle:
    """The shaft angle at the samples between the first and the last rising edge of
    ``tacho``: a cubic spline through (edge time, 2 pi k / pulses_per_rev)."""
    n_pulses = int(check_range("pulses_per_rev", pulses_per_rev, 1, 10000, integer=True))
    edges = edge_times(tacho, fs, threshold)
    if edges.size < 4:
        raise AnalysisError(f"tacho = {edges.size} rising edges is not allowed: at least 4 "
                            "are needed to estimate an angle")
    theta = 2 * math.pi * np.arange(edges.size) / n_pulses
    spline = CubicSpline(edges, theta)
    start, stop = math.ceil(edges[0] * fs), math.floor(edges[-1] * fs) + 1
    return TachoAngle(spline(np.arange(start, stop) / fs), start, stop, edges)


def pinion_angle_from_tacho(tacho: npt.ArrayLike, fs: float, pulses_per_rev: int,
                            shaft: str, teeth: tuple[int, int]) -> TachoAngle:
    """:func:`angle_from_tacho` as the pinion's angle: a tacho on the gear (``shaft``
    ``"gear"``) turns z1 / z2 times per pinion turn, so its angle is scaled by z2 / z1
    (``teeth``: (z1, z2))."""
    est = angle_from_tacho(tacho, fs, pulses_per_rev)
    if shaft == "gear":
        est = TachoAngle(est.angle * (teeth[1] / teeth[0]), est.start, est.stop, est.edges)
    return est


def order_resample(x: npt.ArrayLike, fs: float, angle: npt.ArrayLike,
                   points_per_rev: int) -> tuple[np.ndarray, int]:
    """``x`` (n,) at ``points_per_rev`` equal steps per revolution of ``angle`` (n,) [rad,
    increasing], over the whole revolutions it holds from its first whole turn. Returns
    (samples (revolutions * points_per_rev,), revolutions). When the steps come slower
    than the samples (points_per_rev x the lowest shaft rate < fs), x is first
    low-pass filtered at 0.4 of that step rate, forwards and backwards (no phase)."""
    sig = np.asarray(x, dtype=float)
    theta = np.asarray(angle, dtype=float)
    p = int(check_range("points_per_rev", points_per_rev, 4, 1 << 20, integer=True))
    if sig.shape != theta.shape or sig.ndim != 1:
        raise AnalysisError(f"x = {sig.shape} against angle {theta.shape} is not allowed: one "
                            "signal and one angle of the same length")
    if np.any(np.diff(theta) <= 0):
        raise AnalysisError("angle = not increasing is not allowed: an increasing "
                            "(unwrapped) angle")
    rate = np.diff(theta) * fs / (2 * math.pi)                # shaft rate [Hz]
    step_rate = p * float(rate.min())
    if step_rate < fs:
        sos = butter(8, 0.4 * step_rate, fs=fs, output="sos")
        sig = sosfiltfilt(sos, sig)
    grid, revs = revolution_grid(theta, p)
    if revs < 1:
        return np.zeros(0), 0
    t_of_theta = CubicSpline(theta, np.arange(theta.size, dtype=float))
    return CubicSpline(np.arange(sig.size, dtype=float), sig)(t_of_theta(grid)), revs
