"""Amplitude-correct spectra and line amplitudes (no rclpy).

Conventions: ``x`` has time on its last axis, so any number of channels is
processed at once; amplitudes are peak amplitudes of the sinusoid (a unit
sine reads 1.0), in the unit of ``x``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import get_window

WINDOWS = ("rect", "hann", "flattop")


def window(name: str, n: int) -> np.ndarray:
    if name not in WINDOWS:
        raise ValueError(f"window = {name!r} is not allowed: one of {', '.join(WINDOWS)}")
    if name == "rect":
        return np.ones(n)
    return get_window("hann" if name == "hann" else "flattop", n, fftbins=True)


def amplitude_spectrum(x, fs: float, win: str = "hann"):
    """Single-sided amplitude spectrum: (freqs [Hz], amplitudes (..., n//2+1)).

    Scaled by the window's coherent gain, so a sinusoid that falls on a bin
    reads its peak amplitude.
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[-1]
    w = window(win, n)
    spec = np.fft.rfft((x - x.mean(axis=-1, keepdims=True)) * w, axis=-1)
    amp = np.abs(spec) * (2.0 / w.sum())
    amp[..., 0] *= 0.5
    if n % 2 == 0:
        amp[..., -1] *= 0.5
    return np.fft.rfftfreq(n, 1.0 / fs), amp


def line_amplitudes(x, fs: float, freqs, win: str = "rect"):
    """Peak amplitudes of the components at the given frequencies (..., len(freqs)).

    Evaluates the windowed DFT exactly at each frequency, so with ``rect`` and
    a record that holds a whole number of periods of every component (a
    synchronous record) the result is exact; with ``hann`` or ``flattop`` it
    is the usual leakage-limited reading at that frequency.
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[-1]
    w = window(win, n)
    t = np.arange(n) / fs
    freqs = np.atleast_1d(np.asarray(freqs, dtype=float))
    basis = np.exp(-2j * math.pi * freqs[:, None] * t[None, :]) * w[None, :]
    xd = x - x.mean(axis=-1, keepdims=True)
    return np.abs(xd @ basis.T) * (2.0 / w.sum())


def synchronous_length(fs: float, shaft_hz: float, teeth_pinion: int, teeth_gear: int,
                       max_samples: int = 1 << 22) -> int:
    """Samples in the shortest record holding whole revolutions of both shafts.

    Both shafts complete whole turns after z2/gcd(z1, z2) pinion revolutions.
    Raises ValueError when that is not a whole number of samples (then only
    an approximately synchronous record exists) or exceeds ``max_samples``.
    """
    revs = teeth_gear // math.gcd(teeth_pinion, teeth_gear)
    n = fs * revs / shaft_hz
    if abs(n - round(n)) > 1e-6 * n:
        raise ValueError(f"{revs} pinion revolutions at {shaft_hz:g} Hz are {n:.4f} samples "
                         f"at {fs:g} Hz, not a whole number")
    if n > max_samples:
        raise ValueError(f"a synchronous record needs {n:.0f} samples, over {max_samples}")
    return int(round(n))
