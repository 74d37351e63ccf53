"""Envelope analysis: the squared envelope spectrum, a kurtogram, bearing indicators.

The usual bearing diagnostics (Randall and Antoni, "Rolling element bearing diagnostics
- a tutorial", MSSP 25, 2011): band-pass the signal where the impacts ring, take the
squared magnitude of its analytic signal (the squared envelope), and read its spectrum
(the SES) at the defect frequencies and their harmonics.

* :func:`squared_envelope_spectrum`: the band-pass and the analytic signal in one step,
  in the frequency domain (the window's spectrum kept on the band's positive
  frequencies only, doubled, transformed back): an ideal (brick-wall) band-pass;
* :func:`kurtogram`: the band, where the spectral kurtosis is largest (Antoni and
  Randall, "The spectral kurtosis: application to the vibratory surveillance and
  diagnostics of rotating machines", MSSP 20, 2006): the SK of a short-time Fourier
  transform, K(f) = <|X|^4> / <|X|^2>^2 - 2, for dyadic window lengths, and the band of
  the largest, f +- 2 f_s / N_w (the main lobe of the Hann window: the frequencies that
  bin's SK saw). This is the STFT kurtogram, not the
  1/3-binary filter tree of Antoni's fast kurtogram (MSSP 21, 2007): the same
  quantity, on fewer levels, at a cost per window of a few FFTs of its length;
* :func:`defect_indicators`: each defect frequency's lines in the SES (harmonics 1 to
  ``harmonics``, and for the inner race their sidebands at the shaft rate) against the
  SES's median, as ratios.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import AnalysisError

#: the kurtogram's window lengths (samples): 2^3 .. 2^8 by default
KURTOGRAM_LEVELS = (8, 16, 32, 64, 128, 256)
#: the kurtogram leaves the bins below this out (the shafts' orders and their harmonics)
KURTOGRAM_LOW_HZ = 1000.0
#: the squared envelope spectrum reaches at least this far (above the defect lines'
#: third harmonics and their sidebands at the shafts' rates here)
SES_TOP_HZ = 1000.0
#: the lines are sought within this fraction of their frequency (a cage slip of 1-2 %,
#: and the speed's error within a window)
LINE_TOLERANCE = 0.02


def squared_envelope_spectrum(x: np.ndarray, fs: float, band: tuple[float, float],
                              top_hz: float = SES_TOP_HZ, spectrum: np.ndarray | None = None
                              ) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies, |SES|) of ``x`` (..., n) in ``band`` [Hz]: one-sided amplitudes of
    the squared envelope's spectrum, its mean removed, so that a squared envelope
    1 + m cos(2 pi f t) gives m at f; on the window's own bins (fs / n apart) up to at
    least ``top_hz``. ``spectrum``: ``rfft(x)`` if the caller has it.

    The band's bins, moved to baseband, are transformed back on m points (m at least
    twice the band's bins, so that the squared envelope, of twice the band's width, is
    not aliased, and enough for ``top_hz``): the complex envelope at a lower rate, the
    same lines as the full-length analytic signal."""
    x = np.asarray(x, dtype=float)
    n = x.shape[-1]
    lo, hi = float(band[0]), float(band[1])
    if not 0.0 <= lo < hi <= fs / 2:
        raise AnalysisError(f"band = ({lo:g}, {hi:g}) Hz is not allowed: must satisfy "
                            f"0 <= low < high <= {fs / 2:g} (the Nyquist frequency)")
    df = fs / n
    k0, k1 = int(math.ceil(lo / df)), int(math.floor(hi / df))
    k1 = min(k1, n // 2)
    if k1 < k0:
        raise AnalysisError(f"band = ({lo:g}, {hi:g}) Hz holds no frequency bin of a "
                            f"{n / fs:.3g} s window")
    X = np.fft.rfft(x, axis=-1) if spectrum is None else spectrum
    nb = k1 - k0 + 1
    m = 1 << max(int(math.ceil(math.log2(2 * nb + 2))),
                 int(math.ceil(math.log2(2 * top_hz / df + 2))))
    Z = np.zeros(X.shape[:-1] + (m,), dtype=complex)
    Z[..., :nb] = 2.0 * X[..., k0:k1 + 1]
    z = np.fft.ifft(Z, axis=-1) * (m / n)
    e = z.real ** 2 + z.imag ** 2
    e = e - e.mean(axis=-1, keepdims=True)
    S = np.abs(np.fft.rfft(e, axis=-1)) / m
    S[..., 1:] *= 2.0
    return np.arange(S.shape[-1]) * df, S


@dataclass(frozen=True)
class Band:
    """A kurtogram's choice: the band [Hz] and the spectral kurtosis there."""
    low: float
    high: float
    kurtosis: float
    window: int            # the STFT window length that found it (samples)

    @property
    def center(self) -> float:
        """The band's centre [Hz]."""
        return 0.5 * (self.low + self.high)


def spectral_kurtosis(x: np.ndarray, window: int) -> tuple[np.ndarray, np.ndarray]:
    """(bin index, K) of a 1-D signal's STFT with a Hann window of ``window`` samples and
    a hop of half of it (Hann windows overlapping by half)."""
    x = np.asarray(x, dtype=float)
    hop = max(1, window // 2)
    frames = (x.size - window) // hop + 1
    if frames < 8:
        raise AnalysisError(f"a window of {x.size} samples is too short for a kurtogram at "
                            f"{window} samples (8 frames needed)")
    frames_view = np.lib.stride_tricks.sliding_window_view(x, window)[::hop][:frames]
    seg = (frames_view - x.mean()) * np.hanning(window)
    X = np.fft.rfft(seg, axis=-1)
    p = X.real * X.real + X.imag * X.imag
    m2 = p.mean(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = (p * p).mean(axis=0) / (m2 * m2) - 2.0
    k[~np.isfinite(k)] = 0.0
    return np.arange(k.size), k


def kurtogram(x: np.ndarray, fs: float, levels: Sequence[int] = KURTOGRAM_LEVELS,
              low_hz: float = 0.0) -> Band:
    """The band of the largest spectral kurtosis of ``x`` (1-D) over the STFT window
    lengths ``levels``; bins below ``low_hz`` (and the DC and Nyquist bins) are left out
    (the shaft and mesh lines of a gearbox are there)."""
    best: Band | None = None
    for w in levels:
        if (np.asarray(x).size - w) // max(1, w // 2) + 1 < 8:
            continue
        b, k = spectral_kurtosis(x, w)
        df = fs / w
        f = b * df
        ok = (f - 2 * df >= low_hz) & (b > 0) & (b < b.size - 1)
        if not ok.any():
            continue
        i = int(np.argmax(np.where(ok, k, -np.inf)))
        if best is None or k[i] > best.kurtosis:
            # the Hann window's main lobe: the frequencies this bin's SK saw
            best = Band(max(0.0, f[i] - 2 * df), min(fs / 2, f[i] + 2 * df), float(k[i]), w)
    if best is None:
        raise AnalysisError(f"no kurtogram level fits a window of {np.asarray(x).size} "
                            "samples")
    return best


def line_amplitude(f: np.ndarray, S: np.ndarray, at: float, tolerance: float) -> np.ndarray:
    """The largest SES line within ``at`` +- max(one bin, tolerance x at); NaN beyond the
    spectrum (``f``: uniform bins from 0)."""
    df = f[1] - f[0]
    half = max(df, tolerance * at)
    a, b = int(math.ceil((at - half) / df - 1e-9)), int(math.floor((at + half) / df + 1e-9))
    if b >= f.size or b < a or a < 0:
        return np.full(S.shape[:-1], math.nan)
    return S[..., a:b + 1].max(axis=-1)


def shaft_order_bins(f: np.ndarray, rates_hz: Sequence[float]) -> np.ndarray:
    """A mask of the bins within one bin of a whole order of any of ``rates_hz`` (the
    shafts' rates): the gears' lines in a squared envelope spectrum."""
    df = f[1] - f[0]
    mask = np.zeros(f.size, dtype=bool)
    for rate in rates_hz:
        if rate <= 0:
            continue
        k = np.rint(np.arange(1, int(f[-1] / rate) + 1) * rate / df).astype(np.int64)
        for d in (-1, 0, 1):
            j = k + d
            mask[j[(j >= 0) & (j < f.size)]] = True
    return mask


def defect_indicators(f: np.ndarray, S: np.ndarray, defects: dict[str, float],
                      shaft_hz: float, harmonics: int = 3,
                      sidebands: Sequence[str] = ("bpfi",),
                      tolerance: float = LINE_TOLERANCE,
                      orders_of: Sequence[float] = ()) -> dict[str, np.ndarray]:
    """For each defect frequency (name -> Hz): the mean of its lines (harmonics 1 to
    ``harmonics``; for the names in ``sidebands`` each harmonic's sidebands at +-
    ``shaft_hz`` too) over the SES's median between ``shaft_hz`` / 2 and the highest line
    sought: about 1 for a spectrum without lines there, far more with them. The bins of
    the whole orders of ``orders_of`` (the shafts' rates: the gears' lines) are left out
    of both (a line is not sought there); a defect frequency is never a whole order."""
    top = max(defects.values()) * (harmonics + 0.5) + shaft_hz
    floor_band = (f >= 0.5 * shaft_hz) & (f <= top)
    if orders_of:
        gears = shaft_order_bins(f, orders_of)
        S = np.where(gears, 0.0, S)             # no line is sought there
        floor_band &= ~gears
    floor = np.median(S[..., floor_band], axis=-1) if floor_band.any() else \
        np.full(S.shape[:-1], math.nan)
    out = {}
    for name, hz in defects.items():
        lines = []
        for k in range(1, harmonics + 1):
            lines.append(line_amplitude(f, S, k * hz, tolerance))
            if name in sidebands:
                for side in (-shaft_hz, shaft_hz):
                    lines.append(line_amplitude(f, S, k * hz + side, tolerance))
        with np.errstate(divide="ignore", invalid="ignore"):
            out[name] = np.mean(lines, axis=0) / floor
    return out
