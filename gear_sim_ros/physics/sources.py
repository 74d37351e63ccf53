"""Other vibration a real machine has: a coloured broadband background and the drive's
electrical tones (issue 23, item 5). Both are optional (off by default) and are added to
the housing acceleration at the substep rate, so they pass the accelerometer and the DAQ
like any vibration (:mod:`.sensors`).

* **Background**: Gaussian noise whose one-sided PSD is
  ``density^2 (f / 1 kHz)^-exponent`` from ``corner_hz`` up (flat below, so its power
  stays finite), independent at each channel (a simplification: a real background is
  partly coherent between positions). The slope comes from a cascade of first-order
  pole-zero pairs, three per decade, log-spaced. The slope holds within 0.3 dB up to
  0.1 of the substep rate (20 kHz here) and flattens towards the substep Nyquist. Exponent
  1 is pink noise (-10 dB per decade), 0 white and 2 brown. The level is the user's:
  there is no default source for a gearbox's background.
* **Electrical tones**: sinusoids at harmonics h of the motor's electrical frequency,
  f_e = pole pairs x the motor's rotation rate (the motor drives the pinion: the tones
  follow the pinion's actual angle, phase-continuous through speed changes), of given
  amplitudes [m/s^2] at every channel. An induction motor's magnetic forces act at
  2 f_e; a drive's slip, slot passing and PWM carrier are not modelled.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.signal import sosfilt

from ..errors import ParameterError, check_range
from ..parameters import SENSORS_BY_NAME


def check_sensor(name: str, value: Any, index: int | None = None,
                 high: float | None = None) -> float:
    """``value`` of the parameter ``name`` (``sensors.*``) checked against the one table,
    :data:`~gear_sim_ros.parameters.SENSORS` (``index``: one element of a list), and
    against ``high`` where the bound depends on the sampling or another stage. Raises
    :class:`ParameterError` naming it."""
    spec = SENSORS_BY_NAME[name]
    shown = name if index is None else f"{name}[{index}]"
    v = spec.check_si(value, shown)
    if high is not None:
        check_range(shown, v, spec.low, high)
    return v

G = 9.80665                         # m/s^2 per g
_PER_DECADE = 3


@dataclass(frozen=True)
class Background:
    """Coloured broadband background: ``density_ug_per_rthz`` at 1 kHz (0: none), PSD
    slope ``exponent`` (1: pink), flat below ``corner_hz``."""

    density_ug_per_rthz: float = 0.0
    exponent: float = 1.0
    corner_hz: float = 10.0

    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first bad value."""
        check_sensor("sensors.background.density_ug_per_rthz", self.density_ug_per_rthz)
        check_sensor("sensors.background.exponent", self.exponent)
        check_sensor("sensors.background.corner_hz", self.corner_hz)


@dataclass(frozen=True)
class ElectricalTones:
    """Harmonics 1, 2, ... of the electrical frequency pole_pairs x the motor's rate, with
    amplitudes ``amplitudes_ms2`` [m/s^2] (empty: none)."""

    pole_pairs: int = 2
    amplitudes_ms2: tuple[float, ...] = ()

    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first bad value."""
        check_sensor("sensors.tones.pole_pairs", self.pole_pairs)
        if len(self.amplitudes_ms2) > 20:
            raise ParameterError("sensors.tones.amplitudes_ms2", list(self.amplitudes_ms2),
                                 "at most 20 harmonics")
        for h, a in enumerate(self.amplitudes_ms2):
            check_sensor("sensors.tones.amplitudes_ms2", a, h)


def background_sos(bg: Background, fs: float) -> np.ndarray:
    """The shaping filter's sections (unit gain at DC): first-order pole-zero pairs from
    the corner up to 0.2 fs, the zero of each at the pole x 10^(exponent / (2 x 3))."""
    if bg.exponent == 0.0:
        return np.array([[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]])
    top = 0.2 * fs
    n = max(1, int(math.ceil(math.log10(top / bg.corner_hz) * _PER_DECADE)))
    ratio = 10.0 ** (bg.exponent / (2.0 * _PER_DECADE))
    rows = []
    for k in range(n):
        fp = bg.corner_hz * 10.0 ** (k / _PER_DECADE)
        fz = fp * ratio
        wp, wz = 2 * math.pi * fp, 2 * math.pi * fz
        # (s + wz) / (s + wp) * wp / wz, bilinear (c = 2 fs)
        c = 2.0 * fs
        g = wp / wz
        b0, b1 = g * (c + wz), g * (wz - c)
        a0, a1 = c + wp, wp - c
        rows.append([b0 / a0, b1 / a0, 0.0, 1.0, a1 / a0, 0.0])
    return np.array(rows)


def _gain(sos: np.ndarray, f: float, fs: float) -> float:
    z = np.exp(-2j * math.pi * f / fs)
    h = 1.0 + 0j
    for b0, b1, b2, _, a1, a2 in sos:
        h *= (b0 + b1 * z + b2 * z * z) / (1.0 + a1 * z + a2 * z * z)
    return float(abs(h))


class SourceBank:
    """The background and the tones of ``n_channels`` housing channels at the substep
    rate ``fs_sub``, state carried across blocks (seeded: ``seed``)."""

    def __init__(self, background: Background, tones: ElectricalTones, fs_sub: float,
                 n_channels: int, seed: int) -> None:
        background.validate()
        tones.validate()
        self.background, self.tones = background, tones
        self.fs_sub, self.n_channels = fs_sub, n_channels
        self._rng = np.random.default_rng([seed, 0xBAC6])
        self._sos = background_sos(background, fs_sub)
        d = background.density_ug_per_rthz * 1e-6 * G             # m/s^2 / sqrt(Hz)
        self._sigma = d / _gain(self._sos, 1000.0, fs_sub) * math.sqrt(fs_sub / 2.0)
        self._zi = np.zeros((self._sos.shape[0], 2, n_channels))

    @property
    def active(self) -> bool:
        """True when there is something to add."""
        return self._sigma > 0.0 or any(a > 0 for a in self.tones.amplitudes_ms2)

    def add_into(self, acc: np.ndarray, pinion_turns: np.ndarray) -> None:
        """Add to ``acc`` (channels, substeps) [m/s^2]; ``pinion_turns`` the pinion's angle
        in turns at those substeps (wrapped or not)."""
        if self._sigma > 0.0:
            w = self._rng.standard_normal((acc.shape[1], self.n_channels)) * self._sigma
            y, self._zi = sosfilt(self._sos, w, axis=0, zi=self._zi)
            acc += y.T
        if any(a > 0 for a in self.tones.amplitudes_ms2):
            # whole harmonics of a whole number of pole pairs: periodic in the turns, so
            # the wrapped angle serves (nothing to carry across blocks)
            phase = 2 * math.pi * self.tones.pole_pairs * np.asarray(pinion_turns)
            for h, a in enumerate(self.tones.amplitudes_ms2, start=1):
                if a > 0:
                    acc += a * np.sin(h * phase)[None, :]
