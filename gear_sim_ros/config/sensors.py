"""The parameters file's ``sensors`` section: the sensor chain's values, nested.

``sensors: {enabled, seed, housing: {...}, accelerometer: {...}, daq: {...},
tacho: {...}, background: {...}, tones: {...}}`` in the file, the dotted names
of :data:`gear_sim_ros.parameters.SENSORS` in ROS (``sensors.tacho.jitter_us``).
The housing's modes are flat lists (ROS parameters hold no lists of records):
one frequency and one damping ratio per mode, and the shapes mode after mode,
six values per mode at the bearings and one per channel at the sensors.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..errors import ParameterError
from ..parameters import SENSORS, nested_get
from ..physics.sensors import (
    Accelerometer,
    Daq,
    Housing,
    HousingMode,
    SensorChainParams,
    Tacho,
)
from ..physics.sources import Background, ElectricalTones, check_sensor
from .errors import ConfigError

PREFIX = "sensors."
#: the section's keys, dotted within it (``tacho.jitter_us``)
KEYS = tuple(s.name[len(PREFIX):] for s in SENSORS)


def check_keys(section: object, path: object) -> dict:
    """The section as a mapping; ConfigError (one line) for a key it does not know,
    at any level, naming the known ones of that level."""
    if not isinstance(section, dict):
        raise ConfigError(f"{path}: 'sensors' must be a mapping")

    def walk(d: dict, prefix: str) -> None:
        level = {k[len(prefix):].split(".")[0] for k in KEYS if k.startswith(prefix)}
        for key, v in d.items():
            if key not in level:
                raise ConfigError(f"{path}: unknown parameter {PREFIX}{prefix}{key}; known: "
                                  + ", ".join(sorted(level)))
            dotted = prefix + key
            if dotted not in KEYS:              # a subgroup
                if not isinstance(v, dict):
                    raise ConfigError(f"{path}: '{PREFIX}{dotted}' must be a mapping")
                walk(v, dotted + ".")
    walk(section, "")
    return section


def _floats(name: str, value: Any) -> tuple[float, ...]:
    """A list parameter's numbers, each checked against the table's range."""
    if not isinstance(value, (list, tuple)):
        raise ParameterError(PREFIX + name, value, "a list of numbers is needed")
    return tuple(check_sensor(PREFIX + name, v, k) for k, v in enumerate(value))


def _without_trailing_zeros(values: tuple[float, ...]) -> tuple[float, ...]:
    """Harmonics of amplitude zero at the end are none: ``[0.0]`` is no tones (ROS
    parameter files cannot type an empty list)."""
    n = len(values)
    while n and values[n - 1] == 0.0:
        n -= 1
    return values[:n]


def _per_mode(name: str, flat: Sequence[float], modes: int, per: int,
              what: str) -> list[tuple[float, ...]]:
    if len(flat) != modes * per:
        raise ParameterError(PREFIX + name, list(flat),
                             f"{modes * per} values: {per} {what} for each of {modes} modes")
    return [tuple(flat[m * per:(m + 1) * per]) for m in range(modes)]


def _housing(get: Any) -> Housing:
    channels = get("housing.channels")
    if not isinstance(channels, (list, tuple)) or \
            not all(isinstance(c, str) for c in channels):
        raise ParameterError(PREFIX + "housing.channels", channels,
                             "a list of names housing_<position>_<axis>")
    Housing(tuple(channels), ()).validate(1.0)      # the names first, then the shapes
    freq = _floats("housing.mode_frequencies_hz", get("housing.mode_frequencies_hz"))
    damping = _floats("housing.mode_damping", get("housing.mode_damping"))
    if len(damping) != len(freq):
        raise ParameterError(PREFIX + "housing.mode_damping", list(damping),
                             f"{len(freq)} values, one per mode of mode_frequencies_hz")
    at_b = _per_mode("housing.mode_shapes_bearings",
                     _floats("housing.mode_shapes_bearings", get("housing.mode_shapes_bearings")),
                     len(freq), 6, "(pinion x, y, z, gear x, y, z)")
    at_s = _per_mode("housing.mode_shapes_sensors",
                     _floats("housing.mode_shapes_sensors", get("housing.mode_shapes_sensors")),
                     len(freq), len(channels), "(one per channel)")
    return Housing(tuple(channels), tuple(HousingMode(f, z, b, s)
                                          for f, z, b, s in zip(freq, damping, at_b, at_s,
                                                                strict=True)))


def sensor_chain(section: dict, sample_rate_sub: float) -> tuple[bool, SensorChainParams]:
    """(enabled, the chain's values) from a checked section (:func:`check_keys`) that
    gives every key (the shipped file's, merged with a user's); validated at the substep
    rate ``sample_rate_sub`` [Hz]. Raises ParameterError (one line) naming the value."""
    def get(key: str) -> Any:
        v = nested_get(section, key)
        if v is None:
            raise ParameterError(PREFIX + key, None, "the parameters file gives no value")
        return v

    enabled = get("enabled")
    if not isinstance(enabled, bool):
        raise ParameterError(PREFIX + "enabled", enabled, "true or false")
    a, d, t, b, tones = "accelerometer.", "daq.", "tacho.", "background.", "tones."
    params = SensorChainParams(
        housing=_housing(get),
        accelerometer=Accelerometer(**{k: get(a + k) for k in (
            "sensitivity_mv_per_g", "sensitivity_tolerance", "resonance_hz", "resonance_q",
            "highpass_hz", "noise_ug_per_rthz")}),
        daq=Daq(range_v=get(d + "range_v"), bits=get(d + "bits")),
        tacho=Tacho(**{k: get(t + k) for k in ("shaft", "pulses_per_rev", "duty",
                                                "jitter_us", "level_v")}),
        background=Background(**{k: get(b + k) for k in ("density_ug_per_rthz", "exponent",
                                                          "corner_hz")}),
        tones=ElectricalTones(pole_pairs=get(tones + "pole_pairs"),
                              amplitudes_ms2=_without_trailing_zeros(_floats(
                                  tones + "amplitudes_ms2", get(tones + "amplitudes_ms2")))),
        seed=get("seed"))
    params.validate(sample_rate_sub)
    return enabled, params


def section_of(params: SensorChainParams, enabled: bool) -> dict:
    """The nested section that gives ``params`` (what :func:`sensor_chain` reads back)."""
    h = params.housing
    acc, daq, tacho = params.accelerometer, params.daq, params.tacho
    return {
        "enabled": enabled, "seed": params.seed,
        "housing": {"channels": list(h.channels),
                    "mode_frequencies_hz": [m.frequency_hz for m in h.modes],
                    "mode_damping": [m.damping for m in h.modes],
                    "mode_shapes_bearings": [v for m in h.modes for v in m.at_bearings],
                    "mode_shapes_sensors": [v for m in h.modes for v in m.at_sensors]},
        "accelerometer": dict(vars(acc)), "daq": dict(vars(daq)), "tacho": dict(vars(tacho)),
        "background": dict(vars(params.background)),
        "tones": {"pole_pairs": params.tones.pole_pairs,
                  "amplitudes_ms2": list(params.tones.amplitudes_ms2) or [0.0]}}
