"""Gear condition indicators from vibration windows (no rclpy).

Spectral indicators per channel and window, for the first ``n_harmonics``
mesh harmonics k f_m (f_m = z1 f_pinion):

* ``mesh_k``        amplitude at k f_m (peak, unit of the signal);
* ``lsb_k_n`` / ``usb_k_n``  sidebands at k f_m -/+ n f_r, n = 1..n_sidebands
  (f_r: the pinion's rate, the shaft of the simulated fault);
* ``si_k``          sideband index: mean of the two first-order sidebands;
* ``ser_k``         sideband energy ratio: sum of six sidebands per side over
  the mesh line (GE Bently's definition);

time-domain indicators on the raw window: ``rms``, ``kurtosis`` (Gaussian 3,
sine 1.5), ``crest_factor`` (peak over RMS); and, when the shaft angle is
given, on the time-synchronous average (TSA) over the window's whole pinion
revolutions, the classic metrics (Lebold et al. 2000, "Review of vibration
analysis methods for gearbox diagnostics and prognostics"):

* ``fm0``  peak-to-peak of the TSA over the sum of its mesh-harmonic amplitudes;
* ``fm4``, ``m6a``, ``m8a``  normalised 4th, 6th, 8th moments of the
  difference signal (TSA minus shaft orders, mesh harmonics and their first
  sidebands): 3, 15, 105 for Gaussian noise;
* ``na4``  4th moment of the residual (TSA minus shaft orders and mesh
  harmonics) over the squared *mean variance of all residuals so far*
  (the running history NA4 keeps; :class:`NA4History`);
* ``energy_ratio``  RMS of the difference signal over RMS of the regular
  meshing components.

Window length: Hann needs 10 bins between a line and its sideband for the
interpolated amplitudes to be within 0.5 %, so a window must hold at least
:data:`MIN_SIDEBAND_BINS` periods of the slower shaft
(:func:`minimum_window`). When the shaft speed is known and the record can
hold whole turns of both shafts, :func:`synchronous_window` picks that length
so every order falls on a bin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from .errors import AnalysisError
from .spectrum import WINDOWS, amplitude_spectrum, interpolated_peak

MIN_SIDEBAND_BINS = 10


def minimum_window(shaft_hz_slow: float) -> float:
    """Shortest window [s] that resolves sidebands at the slower shaft's rate."""
    return MIN_SIDEBAND_BINS / shaft_hz_slow


def synchronous_window(fs: float, shaft_hz: float, z1: int, z2: int,
                       at_least: float) -> int | None:
    """Samples in the shortest window >= ``at_least`` s holding whole turns of both
    shafts, or None when no whole number of samples does (within 1e-6)."""
    revs = z2 // math.gcd(z1, z2)
    period = revs / shaft_hz
    k = max(1, math.ceil(at_least / period - 1e-9))
    n = fs * period * k
    if abs(n - round(n)) > 1e-6 * n:
        return None
    return int(round(n))


def kurtosis(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Non-excess kurtosis E[(x-m)^4]/E[(x-m)^2]^2 (Gaussian 3, sine 1.5)."""
    return normalised_moment(x, 4, axis)


def normalised_moment(x: np.ndarray, order: int, axis: int = -1) -> np.ndarray:
    """N^(k/2-1) sum (x-m)^k / (sum (x-m)^2)^(k/2): FM4 (k=4), M6A (6), M8A (8).

    Even orders only; powers by repeated multiplication (numpy's float pow is
    ten times slower).
    """
    if order % 2 or order < 2:
        raise AnalysisError(f"order = {order} is not allowed: an even number >= 2")
    d = x - np.mean(x, axis=axis, keepdims=True)
    d2 = d * d
    p = d2
    for _ in range(order // 2 - 1):
        p = p * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.mean(p, axis=axis) / np.mean(d2, axis=axis) ** (order // 2)


# --- time-synchronous averaging -------------------------------------------------------

def revolution_grid(theta: np.ndarray, points_per_rev: int) -> tuple[np.ndarray, int]:
    """``points_per_rev`` equal steps per revolution over the whole revolutions of the
    increasing angle ``theta`` [rad] from its first whole turn: (grid [rad],
    revolutions); an empty grid and 0 when it holds no whole turn."""
    start = math.ceil(theta[0] / (2 * math.pi)) * 2 * math.pi
    revs = int((theta[-1] - start) // (2 * math.pi))
    if revs < 1:
        return np.zeros(0), 0
    return start + np.arange(revs * points_per_rev) * (2 * math.pi / points_per_rev), revs


def tsa(x: npt.ArrayLike, angle: npt.ArrayLike,
        points_per_rev: int = 1024) -> tuple[np.ndarray, int]:
    """Time-synchronous average over whole pinion revolutions.

    x: (..., n) signal; angle: (n,) shaft angle [rad] (wrapped or not).
    Returns (tsa (..., points_per_rev), revolutions averaged); revolutions 0
    when the window holds no whole turn. Resamples each channel on a uniform
    angle grid by linear interpolation of the unwrapped angle.
    """
    x = np.asarray(x, dtype=float)
    theta = np.unwrap(np.asarray(angle, dtype=float))
    if theta[-1] < theta[0]:
        theta = -theta
    grid, revs = revolution_grid(theta, points_per_rev)
    if revs < 1:
        return np.zeros(x.shape[:-1] + (points_per_rev,)), 0
    flat = x.reshape(-1, x.shape[-1])
    res = np.stack([np.interp(grid, theta, ch) for ch in flat])
    avg = res.reshape(flat.shape[0], revs, points_per_rev).mean(axis=1)
    return avg.reshape(x.shape[:-1] + (points_per_rev,)), revs


def _orders_removed(avg: np.ndarray, keep_mask: np.ndarray,
                    spec: np.ndarray | None = None) -> np.ndarray:
    """``avg`` with only the orders of ``keep_mask``; ``spec``: its rfft, if known."""
    spec = np.fft.rfft(avg, axis=-1) if spec is None else spec.copy()
    spec[..., ~keep_mask] = 0.0
    return np.fft.irfft(spec, avg.shape[-1], axis=-1)


def tsa_residual(avg: np.ndarray, z1: int, spec: np.ndarray | None = None) -> np.ndarray:
    """The residual of a TSA (..., points_per_rev): without its mean, the shaft orders 1
    and 2 and the mesh harmonics (NA4's, :func:`tsa_metrics`); ``spec``: its rfft, if
    known."""
    orders = np.arange(avg.shape[-1] // 2 + 1)
    mesh = (orders % z1 == 0) & (orders > 0)
    shaft = (orders >= 1) & (orders <= 2)
    return _orders_removed(avg, ~(mesh | shaft) & (orders > 0), spec)


def tsa_metrics(avg: np.ndarray, z1: int, n_harmonics: int = 3,
                history: NA4History | None = None) -> dict:
    """FM0, FM4, M6A, M8A, NA4, energy ratio of a TSA (..., points_per_rev)."""
    n = avg.shape[-1]
    orders = np.arange(n // 2 + 1)
    mesh = (orders % z1 == 0) & (orders > 0)
    first_sb = ((orders % z1 == 1) | (orders % z1 == z1 - 1)) & (orders > 1)
    shaft = (orders >= 1) & (orders <= 2)        # shaft orders 1, 2
    regular = mesh | shaft | (first_sb & (orders < z1 * (n_harmonics + 1)))
    # keep everything but the regular components -> difference signal
    spec = np.fft.rfft(avg, axis=-1)
    difference = _orders_removed(avg, ~regular & (orders > 0), spec)
    residual = tsa_residual(avg, z1, spec)
    regular_sig = _orders_removed(avg, mesh | first_sb, spec)
    spec_amp = np.abs(spec) * 2 / n
    mesh_sum = spec_amp[..., mesh][..., :n_harmonics].sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = {
            "fm0": np.ptp(avg, axis=-1) / mesh_sum,
            **_fm4_m6a_m8a(difference),
            "energy_ratio": np.sqrt(np.mean(difference ** 2, axis=-1)
                                    / np.mean(regular_sig ** 2, axis=-1)),
        }
        if history is not None:
            out["na4"] = history.update(residual)
    return out


def _fm4_m6a_m8a(difference: np.ndarray) -> dict:
    """normalised_moment of orders 4, 6, 8 sharing one set of powers."""
    d = difference - np.mean(difference, axis=-1, keepdims=True)
    d2 = d * d
    p4 = d2 * d2
    v = np.mean(d2, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return {"fm4": np.mean(p4, axis=-1) / v ** 2,
                "m6a": np.mean(p4 * d2, axis=-1) / v ** 3,
                "m8a": np.mean(p4 * p4, axis=-1) / v ** 4}


@dataclass
class NA4History:
    """Running history of residual variances for NA4 (Zakrajsek 1993).

    NA4 normalises the current residual's 4th moment by the square of the
    mean variance of all residual records seen so far, so it grows as damage
    grows instead of adapting to it. ``reset()`` starts a new baseline.
    """

    variances: list = field(default_factory=list)

    def update(self, residual: np.ndarray) -> np.ndarray:
        """NA4 of the residual ``(channels, n)`` against the mean residual variance so far
        (this one included)."""
        d = residual - residual.mean(axis=-1, keepdims=True)
        d2 = d * d
        var = np.mean(d2, axis=-1)
        self.variances.append(var)
        mean_var = np.mean(self.variances, axis=0)
        return np.mean(d2 * d2, axis=-1) / (mean_var * mean_var)

    def reset(self) -> None:
        """Forget the history: the next residual starts a new baseline."""
        self.variances.clear()


# --- the engine --------------------------------------------------------------------------
#: the envelope indicators (with bearing orders): each shaft's bearing defect lines in the
#: squared envelope spectrum over its median (BSF: the element's impacts, at 2 BSF), the
#: kurtogram's largest spectral kurtosis and the band's centre
ENVELOPE_INDICATORS = ("bpfo_pinion", "bpfi_pinion", "bsf_pinion", "bpfo_gear", "bpfi_gear",
                       "bsf_gear", "sk", "envelope_hz")
#: the kurtogram reads the first this many samples of a window (its cost; 0.32 s at
#: 51.2 kHz holds 28 outer-race impacts at 25 Hz)
KURTOGRAM_SAMPLES = 16384

@dataclass
class GearSpec:
    """The tooth counts that place the mesh lines: the pinion's (the shaft of the fault) and
    the gear's; ``bearing_orders`` the bearings' FTF, BPFO, BPFI and BSF per shaft
    revolution (the condition topic's ``bearing_*_order``), None: no envelope indicators."""
    teeth_pinion: int
    teeth_gear: int
    bearing_orders: tuple[float, float, float, float] | None = None

    def slower_shaft_hz(self, shaft_hz: float) -> float:
        """Rate of the slower of the two shafts, whose sidebands a window must resolve."""
        return min(shaft_hz, shaft_hz * self.teeth_pinion / self.teeth_gear)


class IndicatorEngine:
    """Computes every indicator of a window of multi-channel vibration.

    ``compute(x, fs, shaft_hz, angle=None)`` with x (channels, n) returns a
    dict of name -> array (channels,). The window must resolve the sidebands
    (:func:`minimum_window`); a shorter one raises AnalysisError naming the
    minimum.
    """

    def __init__(self, gear: GearSpec, n_harmonics: int = 3, n_sidebands: int = 3,
                 window: str = "hann", tsa_points: int = 2048) -> None:
        if window not in WINDOWS:
            raise AnalysisError(f"window = {window!r} is not allowed: one of {', '.join(WINDOWS)}")
        if not 1 <= n_harmonics <= 10:
            raise AnalysisError(f"n_harmonics = {n_harmonics} is not allowed: must lie in [1, 10]")
        if not 1 <= n_sidebands <= 6:
            raise AnalysisError(f"n_sidebands = {n_sidebands} is not allowed: must lie in [1, 6]")
        self.gear = gear
        self.n_harmonics = n_harmonics
        self.n_sidebands = n_sidebands
        self.window = window
        self.tsa_points = tsa_points
        self.na4 = NA4History()
        #: the envelope's band [Hz] (None: each window's kurtogram chooses it)
        self.envelope_band: tuple[float, float] | None = None

    def names(self, with_tsa: bool = True) -> list[str]:
        """The indicator names of :meth:`compute`, in order (the TSA metrics only
        ``with_tsa``)."""
        out = ["rms", "kurtosis", "crest_factor"]
        for k in range(1, self.n_harmonics + 1):
            out.append(f"mesh_{k}")
            out += [f"lsb_{k}_{n}" for n in range(1, self.n_sidebands + 1)]
            out += [f"usb_{k}_{n}" for n in range(1, self.n_sidebands + 1)]
            out += [f"si_{k}", f"ser_{k}"]
        if with_tsa:
            out += ["fm0", "fm4", "m6a", "m8a", "na4", "energy_ratio"]
        if self.gear.bearing_orders is not None:
            out += list(ENVELOPE_INDICATORS)
        return out

    def check_window(self, n: int, fs: float, shaft_hz: float) -> None:
        """AnalysisError if ``n`` samples at ``fs`` cannot resolve the sidebands at
        ``shaft_hz``."""
        slow = self.gear.slower_shaft_hz(shaft_hz)
        need = minimum_window(slow)
        if n / fs < need * (1 - 1e-9):
            raise AnalysisError(f"window of {n / fs:.3f} s is too short to resolve sidebands at "
                             f"{slow:.2f} Hz: it needs at least "
                             f"{need:.3f} s ({math.ceil(need * fs - 1e-6)} samples)")

    def line_frequencies(self, shaft_hz: float) -> np.ndarray:
        """(n_harmonics, 13): k f_m + n f_r for n = -6..6 (column 6 is the mesh line)."""
        fm = self.gear.teeth_pinion * shaft_hz
        k = np.arange(1, self.n_harmonics + 1)[:, None]
        return k * fm + np.arange(-6, 7)[None, :] * shaft_hz

    def compute(self, x: npt.ArrayLike, fs: float, shaft_hz: float,
                angle: npt.ArrayLike | None = None, synchronous: bool = False) -> dict:
        """Indicators of one window. ``synchronous``: the window holds whole turns
        of both shafts, so every line sits on a bin and is read there directly
        (exact for rect and Hann); otherwise lines are found near their expected
        frequency and refined by interpolation.

        The same values as :meth:`compute_reference` (to rounding; a test checks
        it), by the shortcuts of :mod:`.kernels`: about 3 rffts' time instead of 11.
        A line too close to the Nyquist frequency to be read is NaN.
        """
        from . import kernels
        x = np.atleast_2d(np.asarray(x, dtype=float))
        n = x.shape[-1]
        self.check_window(n, fs, shaft_hz)
        out = {}
        m = kernels.moments(x)
        out["rms"] = m[:, 1]
        out["kurtosis"] = m[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            out["crest_factor"] = m[:, 3] / m[:, 1]
        spec = np.fft.rfft(x, axis=-1)
        spec[..., 0] = 0.0             # = the spectrum of x minus its mean
        lines = self._lines(spec, n, fs, self.line_frequencies(shaft_hz), synchronous)
        for k in range(1, self.n_harmonics + 1):
            row = lines[:, k - 1, :]
            mesh = row[:, 6]
            out[f"mesh_{k}"] = mesh
            for j in range(1, self.n_sidebands + 1):
                out[f"lsb_{k}_{j}"] = row[:, 6 - j]
                out[f"usb_{k}_{j}"] = row[:, 6 + j]
            out[f"si_{k}"] = 0.5 * (row[:, 5] + row[:, 7])
            with np.errstate(divide="ignore", invalid="ignore"):
                out[f"ser_{k}"] = (row[:, :6].sum(axis=-1) + row[:, 7:].sum(axis=-1)) / mesh
        avg, revs = None, 0
        if angle is not None:
            avg, revs = kernels.tsa_resample(x, np.asarray(angle, dtype=float),
                                          self.tsa_points)
        if self.gear.bearing_orders is not None:
            sync = None if angle is None or avg is None or revs < 1 else \
                synchronous_part(avg, np.asarray(angle, dtype=float))
            out.update(self._envelope(x, fs, shaft_hz, spec, sync))
        if angle is not None:
            assert avg is not None
            if revs >= 1:
                out.update(tsa_metrics(avg, self.gear.teeth_pinion, self.n_harmonics, self.na4))
            out["tsa_revolutions"] = np.full(x.shape[0], revs, dtype=float)
        return out

    def _envelope(self, x: np.ndarray, fs: float, shaft_hz: float,
                  spec: np.ndarray | None = None, sync: np.ndarray | None = None) -> dict:
        """The envelope indicators (:mod:`.envelope`) of each channel: the band of the
        kurtogram of its first :data:`KURTOGRAM_SAMPLES` samples (or ``envelope_band``),
        the squared envelope spectrum there, and the lines of each shaft's bearing defect
        frequencies over its median. ``sync``: the pinion-synchronous part of ``x`` (its
        TSA at each sample's angle), taken off first when given: the mesh and every
        order of the pinion are the gears', and left in, their comb of lines in the
        envelope would stand beside the defect's (Randall and Antoni 2011 separate the
        gears' deterministic part before envelope analysis)."""
        from . import envelope as E
        assert self.gear.bearing_orders is not None
        if sync is not None:
            x = x - sync
            spec = None
        _ftf, bpfo, bpfi, bsf = self.gear.bearing_orders
        ratio = self.gear.teeth_pinion / self.gear.teeth_gear
        out: dict = {k: np.empty(x.shape[0]) for k in ENVELOPE_INDICATORS}
        for c in range(x.shape[0]):
            if self.envelope_band is None:
                b = E.kurtogram(x[c, :KURTOGRAM_SAMPLES], fs, low_hz=E.KURTOGRAM_LOW_HZ)
                band, sk = (b.low, b.high), b.kurtosis
            else:
                band, sk = self.envelope_band, math.nan
            f, S = E.squared_envelope_spectrum(x[c], fs, band,
                                               spectrum=None if spec is None else spec[c])
            out["sk"][c], out["envelope_hz"][c] = sk, 0.5 * (band[0] + band[1])
            for shaft, fr in (("pinion", shaft_hz), ("gear", shaft_hz * ratio)):
                ind = E.defect_indicators(f, S, {"bpfo": bpfo * fr, "bpfi": bpfi * fr,
                                                 "bsf": 2 * bsf * fr}, fr,
                                          orders_of=(shaft_hz, shaft_hz * ratio))
                for k, v in ind.items():
                    out[f"{k}_{shaft}"][c] = v
        return out

    def _lines(self, spec: np.ndarray, n: int, fs: float, freqs: np.ndarray,
               synchronous: bool) -> np.ndarray:
        """Amplitudes (channels, *freqs.shape) of the lines nearest ``freqs``, read from
        the rect rfft ``spec`` through the window (see :func:`.kernels.windowed_bins`),
        with :func:`.spectrum.interpolated_peak`'s search and refinement."""
        from . import kernels
        taps = len(kernels.COSINE_SUM[self.window]) - 1
        nb = spec.shape[-1]
        df = fs / n
        scale = 2.0 / kernels.window_sum(self.window, n)
        k0 = np.rint(np.asarray(freqs, dtype=float) / df).astype(np.int64).ravel()
        reach = 0 if synchronous else 3
        ok = (k0 - reach - taps >= 1) & (k0 + reach + taps <= nb - 1)
        k0 = np.where(ok, k0, taps + reach + 1)
        if synchronous:
            amp = np.abs(kernels.windowed_bins(spec, k0, self.window)) * scale
        else:
            near = k0[:, None] + np.arange(-3, 4)[None, :]              # (L, 7)
            a = np.abs(kernels.windowed_bins(spec, near.ravel(), self.window)) * scale
            a = a.reshape(spec.shape[:-1] + near.shape)                 # (C, L, 7)
            k = 1 + np.argmax(a[..., 1:6], axis=-1)                     # k0 +/- 2
            a_k = np.take_along_axis(a, k[..., None], -1)[..., 0]
            a_r = np.take_along_axis(a, (k + 1)[..., None], -1)[..., 0]
            a_l = np.take_along_axis(a, (k - 1)[..., None], -1)[..., 0]
            amp = a_k / _interpolation_gain(a_k, np.maximum(a_r, a_l), self.window)
        amp = np.where(ok, amp, np.nan)
        return amp.reshape(spec.shape[:-1] + np.shape(freqs))

    def compute_reference(self, x: npt.ArrayLike, fs: float, shaft_hz: float,
                          angle: npt.ArrayLike | None = None, synchronous: bool = False) -> dict:
        """:meth:`compute` the plain way (full windowed spectrum, one interpolated
        peak at a time, np.unwrap and np.interp for the TSA): the reference that
        the tests hold the fast path to. Uses its own NA4 history."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        self.check_window(x.shape[-1], fs, shaft_hz)
        out = {}
        d = x - x.mean(axis=-1, keepdims=True)
        rms = np.sqrt(np.mean(d ** 2, axis=-1))
        out["rms"] = rms
        out["kurtosis"] = kurtosis(x)
        with np.errstate(divide="ignore", invalid="ignore"):
            out["crest_factor"] = np.max(np.abs(d), axis=-1) / rms
        freqs, amp = amplitude_spectrum(x, fs, self.window)
        df = freqs[1] - freqs[0]
        if synchronous:
            line = lambda f: amp[..., int(round(f / df))]  # noqa: E731
        else:
            line = lambda f: interpolated_peak(freqs, amp, f, self.window)[1]  # noqa: E731
        fm = self.gear.teeth_pinion * shaft_hz
        for k in range(1, self.n_harmonics + 1):
            mesh = line(k * fm)
            out[f"mesh_{k}"] = mesh
            side = {}
            for n in range(1, 7):
                side[-n] = line(k * fm - n * shaft_hz)
                side[n] = line(k * fm + n * shaft_hz)
            for n in range(1, self.n_sidebands + 1):
                out[f"lsb_{k}_{n}"] = side[-n]
                out[f"usb_{k}_{n}"] = side[n]
            out[f"si_{k}"] = 0.5 * (side[-1] + side[1])
            with np.errstate(divide="ignore", invalid="ignore"):
                out[f"ser_{k}"] = sum(side[-n] + side[n] for n in range(1, 7)) / mesh
        if angle is not None:
            avg, revs = tsa(x, angle, self.tsa_points)
            if revs >= 1:
                if not hasattr(self, "_na4_reference"):
                    self._na4_reference = NA4History()
                out.update(tsa_metrics(avg, self.gear.teeth_pinion, self.n_harmonics,
                                       self._na4_reference))
            out["tsa_revolutions"] = np.full(x.shape[0], revs, dtype=float)
        return out


def synchronous_part(avg: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """The TSA ``avg`` (channels, points per revolution; point k at angle 2 pi k / points,
    as :func:`.kernels.tsa_resample` gives it) at each sample's ``angle`` [rad]: linear
    and periodic (a shaft turning backwards reads its average at -angle)."""
    pts = avg.shape[-1]
    a = np.unwrap(np.asarray(angle, dtype=float))
    if a[-1] < a[0]:
        a = -a
    u = np.mod(a, 2 * math.pi) * (pts / (2 * math.pi))
    grid = np.arange(pts + 1)
    return np.stack([np.interp(u, grid, np.append(row, row[0])) for row in avg])


def _interpolation_gain(a_k: np.ndarray, a_n: np.ndarray, win: str) -> np.ndarray:
    """Scalloping gain of a line read at its peak bin, from the larger neighbour
    (the refinement of :func:`.spectrum.interpolated_peak`)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = np.where(a_k > 0, a_n / a_k, 0.0)
        if win == "hann":
            d = np.clip((2 * alpha - 1) / (alpha + 1), 0.0, 0.5)
            return np.where(d > 1e-9, np.sinc(d) / (1 - d ** 2), 1.0)
        if win == "rect":
            return np.sinc(np.clip(alpha / (1 + alpha), 0.0, 0.5))
        return np.ones_like(alpha)
