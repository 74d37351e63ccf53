"""Compiled and spectral shortcuts of the indicator engine (no rclpy).

One diagnostics window of six channels took 13 ms, 11 times one bare rfft of
the same data, and ran twice a second in the pipeline. The reference
formulations stay in :mod:`.indicators` and :mod:`.spectrum` (and the tests
check these against them); what is faster here:

* one pass per channel for mean, RMS, 4th moment and peak, instead of numpy's
  six passes with temporaries (:func:`moments`);
* the time-synchronous resampling merged with the angle unwrapping, one pass
  for all channels (:func:`tsa_resample`), instead of ``np.unwrap`` plus one
  ``np.interp`` per channel;
* the windowed spectrum read only where lines are: a cosine-sum window
  (Hann, flat-top) multiplies the signal by a few complex exponentials, so
  its DFT is a few-tap combination of the rect DFT's neighbouring bins
  (:func:`windowed_bins`). One rfft of the raw window then serves every
  line, with no window multiply and no spectrum of the other 25 000 bins.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

#: periodic cosine-sum coefficients a_j: w[n] = sum_j (-1)^j a_j cos(2 pi j n / N)
#: (scipy.signal.get_window(name, N, fftbins=True) uses the same)
COSINE_SUM = {
    "rect": (1.0,),
    "hann": (0.5, 0.5),
    "flattop": (0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368),
}


@njit(cache=True, fastmath=True)
def moments(x: np.ndarray) -> np.ndarray:
    """Per row of ``x`` (channels, n): mean, RMS of x - mean, E[(x-m)^4] / E[(x-m)^2]^2
    (kurtosis), max |x - mean|. Returns a (channels, 4) array.

    One pass: power sums of x - x[0] (the shift keeps them of the signal's own
    scale, so the central moments lose nothing to cancellation for any offset
    comparable with the signal), then the central moments from them. fastmath
    lets the sums vectorise; they differ from numpy's in the last digits."""
    c, n = x.shape
    out = np.empty((c, 4))
    for i in range(c):
        x0 = x[i, 0]
        s1 = 0.0
        s2 = 0.0
        s3 = 0.0
        s4 = 0.0
        hi = -np.inf
        lo = np.inf
        for j in range(n):
            v = x[i, j]
            hi = max(hi, v)
            lo = min(lo, v)
            d = v - x0
            d2 = d * d
            s1 += d
            s2 += d2
            s3 += d2 * d
            s4 += d2 * d2
        m = s1 / n
        e2, e3, e4 = s2 / n, s3 / n, s4 / n
        var = e2 - m * m
        m4 = e4 - 4 * m * e3 + 6 * m * m * e2 - 3 * m ** 4
        mean = x0 + m
        out[i, 0] = mean
        out[i, 1] = math.sqrt(var) if var > 0 else 0.0
        out[i, 2] = m4 / (var * var) if var > 0 else math.nan
        out[i, 3] = max(hi - mean, mean - lo)
    return out


@njit(cache=True)
def _unwrap(angle: np.ndarray) -> np.ndarray:
    """As np.unwrap: a step of |d| >= pi is brought into [-pi, pi) (exactly +pi kept
    for a positive step), and the unwrapped sample is the original plus the running
    sum of those corrections, so steps below pi are taken exactly as they are."""
    out = np.empty(angle.shape[0])
    corr = 0.0
    out[0] = angle[0]
    for j in range(1, angle.shape[0]):
        d = angle[j] - angle[j - 1]
        if abs(d) >= math.pi:
            dd = (d + math.pi) % (2 * math.pi) - math.pi
            if dd == -math.pi and d > 0:
                dd = math.pi
            corr += dd - d
        out[j] = angle[j] + corr
    return out


def unwrapped_span(angle: npt.ArrayLike) -> float:
    """Total change of a wrapped angle [rad] over the record (np.unwrap's end - start)."""
    a = np.ascontiguousarray(angle, dtype=float)
    if a.shape[0] < 2:
        return 0.0
    u = _unwrap(a)
    return float(u[-1] - u[0])


def shaft_rate_hz(angle: npt.ArrayLike, fs: float) -> float:
    """Mean rotation rate [Hz] over a record of a wrapped shaft angle (the tacho)."""
    n = np.shape(angle)[0]
    return abs(unwrapped_span(angle)) / (2 * math.pi) * fs / (n - 1)


@njit(cache=True)
def tsa_resample(x: np.ndarray, angle: np.ndarray,
                 points_per_rev: int) -> tuple[np.ndarray, int]:
    """Time-synchronous average of ``x`` (channels, n) over the whole revolutions
    of ``angle`` (wrapped or not): linear interpolation of each channel on a
    uniform grid of the unwrapped angle, averaged over revolutions. Returns
    (average (channels, points_per_rev), revolutions); 0 revolutions when the
    record holds no whole turn. Same result as :func:`.indicators.tsa`."""
    c, n = x.shape
    theta = _unwrap(angle)
    if theta[n - 1] < theta[0]:         # turning backwards: average over -theta
        for j in range(n):
            theta[j] = -theta[j]
    two_pi = 2 * math.pi
    start = math.ceil(theta[0] / two_pi) * two_pi
    revs = int((theta[n - 1] - start) // two_pi)
    avg = np.zeros((c, points_per_rev))
    if revs < 1:
        return avg, 0
    step = two_pi / points_per_rev
    total = revs * points_per_rev
    idx = np.empty(total, np.int64)
    wgt = np.empty(total)
    j = 0
    for g in range(total):
        t = start + g * step
        while j < n - 2 and theta[j + 1] < t:
            j += 1
        # np.interp: exact at a sample, linear between; theta increases
        t0, t1 = theta[j], theta[j + 1]
        if t >= t1:
            w = 1.0
        elif t <= t0:
            w = 0.0
        else:
            w = (t - t0) / (t1 - t0)
        idx[g] = j
        wgt[g] = w
    for i in range(c):          # channel by channel: each row is read in order
        g = 0
        for _r in range(revs):
            for k in range(points_per_rev):
                j = idx[g]
                avg[i, k] += x[i, j] + wgt[g] * (x[i, j + 1] - x[i, j])
                g += 1
    for i in range(c):
        for k in range(points_per_rev):
            avg[i, k] /= revs
    return avg, revs


def windowed_bins(spec: np.ndarray, bins: npt.ArrayLike, win: str) -> np.ndarray:
    """The ``win``-windowed DFT at integer ``bins`` from the rect rfft ``spec``
    (channels, n//2+1) of a record of n samples: sum_j c_j (X[k-j] + X[k+j])
    with c_0 = a_0, c_j = (-1)^j a_j / 2. Bins must keep len(a) - 1 from both
    ends. Returns (channels, len(bins)) complex."""
    a = COSINE_SUM[win]
    bins = np.asarray(bins)
    out = a[0] * spec[..., bins]
    for j in range(1, len(a)):
        c = (-1) ** j * a[j] / 2.0
        out = out + c * (spec[..., bins - j] + spec[..., bins + j])
    return out


def window_sum(win: str, n: int) -> float:
    """sum(w) of the periodic window of length n: n a_0."""
    return n * COSINE_SUM[win][0]


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernels for the array layouts the
    monitor passes (a contiguous window, and a slice of its ring buffer), so the
    first window of a stream does not pay for the compilation."""
    buf = np.zeros((3, 64))
    buf[2] = np.linspace(0.0, 4 * math.pi, 64)
    for x, angle in ((buf[:2], buf[2]), (buf[:2, 8:40], buf[2, 8:40])):
        moments(x)
        tsa_resample(x, angle, 8)
        unwrapped_span(angle)
