"""From the bearings to the DAQ: a housing path, accelerometers, the DAQ and a tachometer.

The model's six vibration channels (:data:`~gear_sim_ros.physics.kernel.ACC_COLUMNS`)
are the accelerations of the pinion and gear bodies. A real accelerometer sits on
the housing, behind a structure with its own resonances, a sensor and an
acquisition chain. This module is that chain, linear and streaming, on the
bearing reaction forces the integrator writes at every substep
(``forces`` of :func:`~gear_sim_ros.physics.kernel.advance_ideal`):

1. **Housing** (:class:`Housing`): a linear modal model. Mode m (natural frequency
   f_m, damping ratio zeta_m, mass-normalised shape phi [1/sqrt(kg)]) is driven by
   the modal force p_m = sum_i phi_m(bearing i) F_i, the six bearing reaction forces
   k x + c v; the housing acceleration at sensor channel j is
   a_j = sum_m phi_m(j) q''_m, with q''_m = s^2 / (s^2 + 2 zeta_m w_m s + w_m^2) p_m.
   Its closed form is :meth:`Housing.accelerance`. Simplifications: the housing is
   driven by the bearing forces only (no motor or foundation path), it does not
   act back on the bearings (their supports stay rigid in the gear model), and the
   modes outside the model's set (residual flexibility and mass) are left out.
2. **Accelerometer** (:class:`Accelerometer`): an IEPE sensor: a seismic mounted
   resonance w_r^2 / (s^2 + (w_r/Q) s + w_r^2), a first-order high-pass at the
   coupling corner, its actual sensitivity off the nominal one by a seeded draw
   within its tolerance (the reading divides by the nominal value, as a user with
   the nominal figure does), and a white noise floor of the stated density
   (the datasheets' broadband figure; their 1/f rise below 10 Hz is left out), added
   after the DAQ's filter and white to the output Nyquist (a simplification: the
   filter would roll it off above 0.35 fs; it saves three quarters of the draws).
   Cross-axis sensitivity is not modelled.
3. **DAQ** (:class:`Daq`): the input range clips at the substep rate (a
   delta-sigma modulator saturates at its input), the anti-alias FIR (the
   integrator's own, linear phase, 80 dB) filters at the substep rate and the
   result is decimated to the output rate, so what lies above the band (a 25 kHz
   mounted resonance against a 25.6 kHz Nyquist) is attenuated as the filter says,
   not folded; then it is quantised to the ADC's resolution.
4. **Tachometer** (:class:`Tacho`): N pulses per revolution of the chosen shaft
   (rising edges where the shaft's exact angle passes k/N of a turn), each edge
   moved by a zero-mean Gaussian timing jitter (clipped at +-4 sigma, drawn by edge
   number, so it does not depend on how the stream is cut into blocks), through
   the same DAQ. A causal box over each substep and the jitter's 4 sigma allowance
   delay it (:attr:`SensorChain.tacho_delay`).

Every stage carries its state across blocks: the output of a stream cut into any
blocks is bit for bit that of one block (tested).

Filters run at the substep rate: the housing modes by the bilinear transform
prewarped at each mode (frequency exact, bandwidth within 0.2 % up to 3.6 kHz), the
sensor's resonance, close to the substep Nyquist, with its poles mapped exactly and its
numerator fitted at DC and at the resonance (frequency, Q and peak exact).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import sosfilt_zi

from ..errors import ParameterError
from .sensor_kernels import _biquads, _chain, _daq_block, _front, _modal, _tacho
from .sources import Background, ElectricalTones, SourceBank, check_sensor
from .sources import G as G  # re-exported: the chain's constants and sources

#: the bearing force columns, in the kernel's order (pinion x, y, z; gear x, y, z)
FORCE_COLUMNS = ("pinion_x", "pinion_y", "pinion_z", "gear_x", "gear_y", "gear_z")
SHAFTS = ("pinion", "gear")


def _bilinear_resonance(w: float, zeta: float, fs: float) -> np.ndarray:
    """One second-order section of s^2 / (s^2 + 2 zeta w s + w^2) (a mode's acceleration
    per modal force) by the bilinear transform prewarped at w (the bandwidth narrows
    by x / sin x, x = w T: 0.2 % at 3.6 kHz and 204.8 kHz)."""
    c = w / math.tan(w / (2.0 * fs))
    a0 = c * c + 2.0 * zeta * w * c + w * w
    a1 = 2.0 * (w * w - c * c)
    a2 = c * c - 2.0 * zeta * w * c + w * w
    b = (c * c, -2.0 * c * c, c * c)
    return np.array([b[0] / a0, b[1] / a0, b[2] / a0, 1.0, a1 / a0, a2 / a0])


def _seismic_section(w: float, zeta: float, fs: float) -> np.ndarray:
    """w^2 / (s^2 + 2 zeta w s + w^2) as one section with the analog poles mapped
    exactly (z = e^(s T): the ring-down's frequency and decay, hence the bandwidth and
    Q, are the analog ones) and the numerator fitted to the analog response at DC and
    at w (value and phase). The bilinear transform would narrow the bandwidth by
    x / sin x, x = w T: 10 % for a 25 kHz resonance at 204.8 kHz."""
    T = 1.0 / fs
    wd = w * math.sqrt(1.0 - zeta * zeta)
    r = math.exp(-zeta * w * T)
    a1, a2 = -2.0 * r * math.cos(wd * T), r * r
    th = w * T
    zinv = complex(math.cos(th), -math.sin(th))
    target = (1.0 + a1 * zinv + a2 * zinv * zinv) / (2j * zeta)      # B(e^{i th})
    m = np.array([[1.0, 1.0, 1.0],
                  [1.0, math.cos(th), math.cos(2 * th)],
                  [0.0, -math.sin(th), -math.sin(2 * th)]])
    b = np.linalg.solve(m, np.array([1.0 + a1 + a2, target.real, target.imag]))
    return np.array([b[0], b[1], b[2], 1.0, a1, a2])


def _bilinear_highpass(w: float, fs: float) -> np.ndarray:
    """s / (s + w) as a second-order section (bilinear, prewarped at w)."""
    c = w / math.tan(w / (2.0 * fs))
    return np.array([c / (c + w), -c / (c + w), 0.0, 1.0, (w - c) / (c + w), 0.0])


@dataclass(frozen=True)
class HousingMode:
    """One housing mode: natural frequency [Hz], damping ratio, and its mass-normalised
    shape [1/sqrt(kg)] at the six bearings (:data:`FORCE_COLUMNS`) and at each sensor
    channel (:attr:`Housing.channels` order)."""

    frequency_hz: float
    damping: float
    at_bearings: tuple[float, ...]
    at_sensors: tuple[float, ...]


@dataclass(frozen=True)
class Housing:
    """The housing's modal model: named sensor channels and the modes."""

    channels: tuple[str, ...]
    modes: tuple[HousingMode, ...]

    def validate(self, sample_rate_sub: float) -> None:
        """Raise :class:`ParameterError` naming the first bad value (modes up to 0.45 of
        the substep rate ``sample_rate_sub`` [Hz])."""
        if not self.channels:
            raise ParameterError("sensors.housing.channels", list(self.channels),
                                 "at least one sensor channel")
        for name in self.channels:
            if not name.startswith("housing_") or not name.replace("_", "").isalnum():
                raise ParameterError("sensors.housing.channels", name,
                                     "a name housing_<letters, digits, _>")
        if len(set(self.channels)) != len(self.channels):
            raise ParameterError("sensors.housing.channels", list(self.channels),
                                 "names must differ")
        n_ch = len(self.channels)
        key = "sensors.housing."
        for m, mode in enumerate(self.modes):
            check_sensor(f"{key}mode_frequencies_hz", mode.frequency_hz, m,
                         0.45 * sample_rate_sub)
            check_sensor(f"{key}mode_damping", mode.damping, m)
            if len(mode.at_bearings) != 6:
                raise ParameterError(f"{key}mode_shapes_bearings (mode {m})",
                                     list(mode.at_bearings),
                                     "6 values per mode (pinion x, y, z, gear x, y, z)")
            if len(mode.at_sensors) != n_ch:
                raise ParameterError(f"{key}mode_shapes_sensors (mode {m})",
                                     list(mode.at_sensors),
                                     f"{n_ch} values per mode, one per channel")
            for i, v in enumerate(mode.at_bearings):
                check_sensor(f"{key}mode_shapes_bearings", v, 6 * m + i)
            for i, v in enumerate(mode.at_sensors):
                check_sensor(f"{key}mode_shapes_sensors", v, n_ch * m + i)

    def accelerance(self, f_hz: np.ndarray) -> np.ndarray:
        """The closed form: housing acceleration per bearing force [(m/s^2)/N],
        shape (len(f), channels, 6), sum over the modes of
        phi(j) phi(i) (-w^2) / (w_m^2 - w^2 + 2 i zeta_m w_m w)."""
        w = 2 * np.pi * np.asarray(f_hz, dtype=float)[:, None, None]
        out = np.zeros((w.shape[0], len(self.channels), 6), dtype=complex)
        for mode in self.modes:
            wm = 2 * np.pi * mode.frequency_hz
            shape = np.outer(mode.at_sensors, mode.at_bearings)[None]
            out += shape * (-w * w) / (wm * wm - w * w + 2j * mode.damping * wm * w)
        return out


# The shipped casing: four modes within the band where published casing analyses put
# their first modes (1.2 to 3.6 kHz: a finite-element study of a transmission casing,
# docs/model/sensor-chain.md), at 2 to 3 % damping (a typical bolted steel or cast
# structure: assumed, not measured), shapes of a few 0.1 / sqrt(kg) (modal masses of a
# few kg: assumed); sensors on top of the input and output bearing housings (radial,
# y) and on the output end cover (axial, z). Give your own from a measured FRF or a
# finite-element modal analysis.
DEFAULT_HOUSING = Housing(
    channels=("housing_input_y", "housing_output_y", "housing_output_z"),
    modes=(
        HousingMode(1700.0, 0.02, (0.10, 0.45, 0.05, 0.08, 0.30, 0.04), (0.50, 0.30, 0.05)),
        HousingMode(2400.0, 0.03, (0.30, 0.15, 0.10, 0.35, 0.20, 0.10), (0.20, 0.45, 0.10)),
        HousingMode(3100.0, 0.03, (0.05, 0.10, 0.40, 0.05, 0.10, 0.45), (0.10, 0.15, 0.55)),
        HousingMode(3600.0, 0.02, (0.25, 0.30, 0.20, 0.25, 0.35, 0.20), (0.35, 0.40, 0.25)),
    ),
)


@dataclass(frozen=True)
class Accelerometer:
    """An IEPE accelerometer (typical general-purpose industrial datasheet values,
    sources in docs/model/sensor-chain.md)."""

    sensitivity_mv_per_g: float = 100.0      # PCB 603C01, Wilcoxon 786A
    sensitivity_tolerance: float = 0.05      # +-5 % (786A; 603C01 +-10 %)
    resonance_hz: float = 25000.0            # mounted resonance (603C01)
    resonance_q: float = 30.0                # assumed: datasheets give no Q
    highpass_hz: float = 0.5                 # the -3 dB corner (603C01, 786A)
    noise_ug_per_rthz: float = 10.0          # the low end of 10-50 (typical datasheets)

    def validate(self, sample_rate_sub: float) -> None:
        """Raise :class:`ParameterError` naming the first bad value."""
        a = "sensors.accelerometer."
        check_sensor(a + "sensitivity_mv_per_g", self.sensitivity_mv_per_g)
        check_sensor(a + "sensitivity_tolerance", self.sensitivity_tolerance)
        check_sensor(a + "resonance_hz", self.resonance_hz, high=0.45 * sample_rate_sub)
        check_sensor(a + "resonance_q", self.resonance_q)
        check_sensor(a + "highpass_hz", self.highpass_hz)
        check_sensor(a + "noise_ug_per_rthz", self.noise_ug_per_rthz)


@dataclass(frozen=True)
class Daq:
    """The acquisition: input range [V] (clipping), resolution [bits]; the anti-alias
    filter is the simulator's (:func:`~gear_sim_ros.physics.kernel.antialias_taps`)."""

    range_v: float = 5.0
    bits: int = 24

    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first bad value."""
        check_sensor("sensors.daq.range_v", self.range_v)
        check_sensor("sensors.daq.bits", self.bits)

    @property
    def lsb_v(self) -> float:
        """The ADC's step [V]: 2 range / 2^bits."""
        return 2.0 * self.range_v / 2.0 ** self.bits


@dataclass(frozen=True)
class Tacho:
    """A tachometer: ``pulses_per_rev`` pulses of ``level_v`` per revolution of
    ``shaft``, high for ``duty`` of each pulse period, edges jittered by ``jitter_us``
    (standard deviation; PHM 2009's gearbox rig used 10 pulses per revolution)."""

    shaft: str = "pinion"
    pulses_per_rev: int = 10
    duty: float = 0.5
    jitter_us: float = 1.0
    level_v: float = 3.3

    def validate(self, daq: Daq) -> None:
        """Raise :class:`ParameterError` naming the first bad value (the level within
        the DAQ's range with a 20 % margin for the filter's overshoot)."""
        if self.shaft not in SHAFTS:
            raise ParameterError("sensors.tacho.shaft", self.shaft, "pinion or gear")
        check_sensor("sensors.tacho.pulses_per_rev", self.pulses_per_rev)
        check_sensor("sensors.tacho.duty", self.duty)
        check_sensor("sensors.tacho.jitter_us", self.jitter_us)
        check_sensor("sensors.tacho.level_v", self.level_v, high=daq.range_v / 1.2)


@dataclass(frozen=True)
class SensorChainParams:
    """The whole chain; ``seed`` draws the sensitivities, the noise and the jitter."""

    housing: Housing = DEFAULT_HOUSING
    accelerometer: Accelerometer = field(default_factory=Accelerometer)
    daq: Daq = field(default_factory=Daq)
    tacho: Tacho = field(default_factory=Tacho)
    background: Background = field(default_factory=Background)
    tones: ElectricalTones = field(default_factory=ElectricalTones)
    seed: int = 0

    @property
    def columns(self) -> tuple[str, ...]:
        """The chain's output columns: the housing channels, then ``tacho``."""
        return self.housing.channels + ("tacho",)

    def validate(self, sample_rate_sub: float) -> None:
        """Every stage's :meth:`validate`, and the seed."""
        self.housing.validate(sample_rate_sub)
        self.accelerometer.validate(sample_rate_sub)
        self.daq.validate()
        self.tacho.validate(self.daq)
        self.background.validate()
        self.tones.validate()
        check_sensor("sensors.seed", self.seed)


_NO_NOISE = np.zeros((0, 0))
_NO_SOURCES = np.zeros((0, 0))

#: jitter values per edge number: a table long enough that no pattern shows within a
#: run of 2**20 edges (29 h at 10 pulses per revolution and 1500 rpm, then it repeats)
_JITTER_TABLE = 1 << 20
_JITTER_CLIP = 4.0


class SensorChain:
    """The streaming chain. ``process`` takes one block's substep inputs (the kernel's
    ``forces`` and the shafts' turn fractions, n * substeps rows) and returns the
    block's (n, channels + 1) output: housing accelerations [m/s^2] as read with the
    nominal sensitivity, then the tacho [V], both as the DAQ gives them (behind the
    truth by the anti-alias filter's delay, the tacho by :attr:`tacho_delay`)."""

    def __init__(self, params: SensorChainParams, sample_rate: float, substeps: int,
                 taps: np.ndarray) -> None:
        fs_sub = sample_rate * substeps
        params.validate(fs_sub)
        self.params, self.sample_rate, self.substeps = params, sample_rate, substeps
        self._taps = np.asarray(taps, dtype=float)
        h, acc = params.housing, params.accelerometer
        rng = np.random.default_rng([params.seed, 0x5E45])
        n_ch = len(h.channels)
        self.sensitivity_error = rng.uniform(-acc.sensitivity_tolerance,
                                             acc.sensitivity_tolerance, n_ch)
        self._noise_rng = np.random.default_rng([params.seed, 0xA015E])
        self._jitter = np.clip(np.random.default_rng([params.seed, 0x7AC0]).standard_normal(
            _JITTER_TABLE), -_JITTER_CLIP, _JITTER_CLIP)
        self._phi_in = np.array([m.at_bearings for m in h.modes]).reshape(len(h.modes), 6)
        self._phi_out = np.array([m.at_sensors for m in h.modes]).reshape(len(h.modes), n_ch)
        self._mode_sos = np.array([_bilinear_resonance(2 * np.pi * m.frequency_hz,
                                                       m.damping, fs_sub)
                                   for m in h.modes]).reshape(len(h.modes), 6)
        self._sensor_sos = np.vstack([
            _seismic_section(2 * np.pi * acc.resonance_hz, 0.5 / acc.resonance_q, fs_sub),
            _bilinear_highpass(2 * np.pi * acc.highpass_hz, fs_sub)])
        self._v_per_ms2 = acc.sensitivity_mv_per_g * 1e-3 / G          # nominal
        # the noise floor, white to the output Nyquist (added after the filter)
        self._noise_v = acc.noise_ug_per_rthz * 1e-6 * G * self._v_per_ms2 \
            * math.sqrt(sample_rate / 2.0)
        self._mode_zi: np.ndarray | None = None
        self._sensor_zi: np.ndarray | None = None
        #: the DAQ filter's last L - 1 substeps (:func:`_daq_block`)
        self._hist: np.ndarray | None = None
        #: each sensor's actual gain, V per m/s^2
        self._gain = self._v_per_ms2 * (1.0 + self.sensitivity_error)
        #: the DAQ's output per channel divided by these: read with the nominal
        #: sensitivity (m/s^2), the tacho in volts
        self._divisor = np.append(np.full(n_ch, self._v_per_ms2), 1.0)
        # tacho: (the last turn count, the level, substeps so far, pending edges)
        self._tacho_state: np.ndarray | None = None
        self._pending = np.zeros((64, 2))        # (time in substeps, +-1)
        t = params.tacho
        sigma = t.jitter_us * 1e-6 * sample_rate * substeps                 # in substeps
        #: the tacho kernel's arguments: pulses, duty, sigma and shift in substeps, level
        self._tacho_args = np.array([float(t.pulses_per_rev), t.duty, sigma,
                                     _JITTER_CLIP * sigma, t.level_v])
        self.clipped_samples = 0
        #: per output sample of the last block: 1 where the DAQ clipped a substep of it
        self.last_clipped = np.zeros(0)
        self.n_channels = n_ch
        #: the background and the electrical tones (:mod:`.sources`; off by default)
        self.sources = SourceBank(params.background, params.tones, fs_sub, n_ch, params.seed)

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) the chain's kernels on a few substeps of
        scratch arrays of the stream's types; the chain's state does not change."""
        n_ch, ss = self.n_channels, self.substeps
        n_sub = 4 * ss
        daq = self.params.daq
        _chain(np.zeros((n_sub, 8)), 6, self._phi_in, self._phi_out, self._mode_sos,
               np.zeros((self._phi_in.shape[0], 2)), _NO_SOURCES, self._sensor_sos,
               np.zeros((self._sensor_sos.shape[0], 2, n_ch)), self._gain, np.zeros(4),
               np.zeros_like(self._pending), self._jitter, np.array([1.0, 0.5, 0.0, 0.0, 1.0]),
               np.zeros((n_ch + 1, self._taps.size - 1)), self._taps, ss, daq.range_v,
               np.zeros((n_sub // ss, n_ch)), daq.lsb_v, 2.0 ** (daq.bits - 1),
               self._divisor, np.empty((n_sub // ss, n_ch + 2)))

    @property
    def columns(self) -> tuple[str, ...]:
        """The output columns (:attr:`SensorChainParams.columns`)."""
        return self.params.columns

    @property
    def tacho_delay(self) -> float:
        """Delay [s] of the tacho's edges behind the shaft's exact angle: the anti-alias
        filter's, half a substep (the box over each substep) and the jitter's 4 sigma
        allowance (an edge is never moved before its crossing)."""
        fs_sub = self.sample_rate * self.substeps
        return ((self._taps.size - 1) / 2 + 0.5) / fs_sub \
            + _JITTER_CLIP * self.params.tacho.jitter_us * 1e-6

    # --- stages -----------------------------------------------------------------------
    def housing_acceleration(self, forces: np.ndarray) -> np.ndarray:
        """The housing's acceleration at its channels [m/s^2] at the substep rate (state
        carried; the modes start at rest under the first force, as in a steady state)."""
        out = np.zeros((self.n_channels, forces.shape[0]))
        self._housing_into(forces, out)
        return out.T

    def _start_housing(self, forces: np.ndarray) -> None:
        """The modes at rest under the first force: each mode section's steady state."""
        if self._mode_zi is None:
            p0 = self._phi_in @ forces[0]
            self._mode_zi = np.array([sosfilt_zi(self._mode_sos[m:m + 1])[0] * p0[m]
                                      for m in range(p0.size)]).reshape(p0.size, 2)

    def _start_sensors(self, v0: np.ndarray) -> None:
        """The sensors in their steady state under their first input ``v0`` (channels,)."""
        if self._sensor_zi is None:
            self._sensor_zi = np.ascontiguousarray(
                sosfilt_zi(self._sensor_sos)[:, :, None] * v0[None, :])

    def _housing_into(self, forces: np.ndarray, out: np.ndarray) -> None:
        """The housing's accelerations added into ``out`` (channels, substeps)."""
        self._start_housing(forces)
        assert self._mode_zi is not None
        _modal(np.ascontiguousarray(forces), self._phi_in, self._phi_out, self._mode_sos,
               self._mode_zi, out)

    def sensor_voltage(self, acc: np.ndarray) -> np.ndarray:
        """The accelerometers' output [V] at the substep rate (the noise floor is added
        after the DAQ's filter: :meth:`process`)."""
        v = np.ascontiguousarray(acc.T)
        self._sensor_into(v)
        return v.T

    def _sensor_into(self, v: np.ndarray) -> None:
        """The accelerometers on ``v`` (channels, substeps) in place: acceleration in,
        volts out."""
        self._start_sensors(v[:, 0])
        assert self._sensor_zi is not None
        _biquads(v, self._sensor_sos, self._sensor_zi)
        v *= self._gain[:, None]

    def _start_tacho(self, turns0: float) -> np.ndarray:
        """The tacho's state at its first substep (the level the angle gives); returns its
        kernel's arguments (:attr:`_tacho_args`)."""
        t = self.params.tacho
        if self._tacho_state is None:
            c0 = float(turns0) * t.pulses_per_rev
            high = (c0 - math.floor(c0)) < t.duty
            self._tacho_state = np.array([c0, t.level_v if high else 0.0, -1.0, 0.0])
        return self._tacho_args

    def tacho_signal(self, turns: np.ndarray) -> np.ndarray:
        """The tacho's level [V] at the substep rate: the mean over each substep's
        interval (k - 1, k] of the jittered pulse train; ``turns`` the shaft's exact
        angle in turns at the substeps (wrapped or not)."""
        args = self._start_tacho(turns[0])
        assert self._tacho_state is not None
        out = np.empty(turns.shape[0])
        _tacho(np.ascontiguousarray(turns, dtype=float), self._tacho_state, self._pending,
               self._jitter, args[0], args[1], args[2], args[3], args[4], out)
        return out

    def daq(self, v: np.ndarray, noise_channels: int = 0) -> tuple[np.ndarray, int]:
        """Clip at the range (substep rate), anti-alias filter, decimate, add the sensors'
        noise floor to the first ``noise_channels`` columns, quantise. Returns the output
        [V] and the output samples with a clipped substep (each marked in
        :attr:`last_clipped`)."""
        vt = np.ascontiguousarray(v.T, dtype=float)
        n_ch = vt.shape[0]
        out = np.empty((vt.shape[1] // self.substeps, n_ch + 1))
        self._start_daq(vt[:, 0])
        assert self._hist is not None
        clipped = _daq_block(vt, self._hist, self._taps, self.substeps, self.params.daq.range_v,
                             self._noise(out.shape[0], noise_channels), self.params.daq.lsb_v,
                             2.0 ** (self.params.daq.bits - 1), np.ones(n_ch), out)
        self.last_clipped = out[:, n_ch].copy()
        return out[:, :n_ch].copy(), clipped

    def _start_daq(self, v0: np.ndarray) -> None:
        """The DAQ's filter as if its first input ``v0`` (channels,) had always been there."""
        if self._hist is None:
            r = self.params.daq.range_v
            self._hist = np.repeat(np.clip(np.asarray(v0, dtype=float)[:, None], -r, r),
                                   self._taps.size - 1, axis=1)

    def _noise(self, n: int, channels: int) -> np.ndarray:
        """The sensors' noise floor [V] for ``n`` outputs of the first ``channels``."""
        if channels and self._noise_v > 0:
            return self._noise_rng.standard_normal((n, channels)) * self._noise_v
        return _NO_NOISE

    def process(self, forces: np.ndarray, pinion_turns: np.ndarray,
                gear_turns: np.ndarray) -> np.ndarray:
        """One block: ``forces`` (n * substeps, 6) [N], the shafts' turn fractions
        (n * substeps,). Returns (n, channels + 1) (:meth:`process_rows`)."""
        rows = np.empty((forces.shape[0], 8))
        rows[:, :6] = forces
        rows[:, 6] = pinion_turns
        rows[:, 7] = gear_turns
        out = self.process_rows(rows)
        self.last_clipped = out[:, -1].copy()
        return out[:, :-1].copy()

    def process_rows(self, rows: np.ndarray) -> np.ndarray:
        """One block from the integrator's substep rows ``rows`` (n * substeps, 8: the
        six bearing forces [N], the pinion's and the gear's turns). Returns (n,
        channels + 2): the housing channels [m/s^2] as read with the nominal
        sensitivity, the tacho [V], and the clipping flag (1 where the DAQ clipped a
        substep of the sample; also :attr:`last_clipped`)."""
        n_ch = self.n_channels
        n_sub = rows.shape[0]
        out = np.empty((n_sub // self.substeps, n_ch + 2))
        if n_sub == 0:                          # no samples: nothing changes
            self.last_clipped = np.zeros(0)
            return out
        rows = np.ascontiguousarray(rows, dtype=float)
        self._start_housing(rows[:, :6])
        assert self._mode_zi is not None
        src = _NO_SOURCES
        if self.sources.active:
            src = np.zeros((n_ch, n_sub))
            self.sources.add_into(src, rows[:, 6])
        if self._sensor_zi is None:
            # the sensors' first input: the housing's first value (on a copy of its
            # state) and the sources'
            first = np.zeros((n_ch, 1))
            _modal(rows[:1, :6], self._phi_in, self._phi_out, self._mode_sos,
                   self._mode_zi.copy(), first)
            self._start_sensors(first[:, 0] + (src[:, 0] if src.size else 0.0))
        assert self._sensor_zi is not None
        col = 6 if self.params.tacho.shaft == "pinion" else 7
        args = self._start_tacho(rows[0, col])
        if self._hist is None:
            # the DAQ's first input: the sensors' and the tacho's first values (on copies)
            sig = np.empty((n_ch + 1, self.substeps))
            _front(rows[:self.substeps], self._phi_in, self._phi_out, self._mode_sos,
                   self._mode_zi.copy(), src[:, :self.substeps], self._sensor_sos,
                   self._sensor_zi.copy(), self._gain, sig)
            assert self._tacho_state is not None
            _tacho(rows[:1, col].copy(), self._tacho_state.copy(), self._pending.copy(),
                   self._jitter, args[0], args[1], args[2], args[3], args[4], sig[n_ch, :1])
            self._start_daq(sig[:, 0])
        assert self._hist is not None and self._tacho_state is not None
        daq = self.params.daq
        clipped = _chain(rows, col, self._phi_in, self._phi_out, self._mode_sos, self._mode_zi,
                         src, self._sensor_sos, self._sensor_zi, self._gain, self._tacho_state,
                         self._pending, self._jitter, args, self._hist, self._taps,
                         self.substeps, daq.range_v, self._noise(out.shape[0], n_ch),
                         daq.lsb_v, 2.0 ** (daq.bits - 1), self._divisor, out)
        self.clipped_samples += clipped
        self.last_clipped = out[:, n_ch + 1]
        return out
