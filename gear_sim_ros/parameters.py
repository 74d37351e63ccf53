"""The simulator's parameters: names, types, ranges, descriptions (no rclpy).

One table drives the ROS parameter declarations (descriptors with ranges),
the validation, and the README's parameter list. Defaults come from the
shipped ``config/gear_sim.yaml``. Condition parameters can change while the
simulator runs; the others are read-only (they would need a restart).
"""

from __future__ import annotations

from dataclasses import dataclass

from .analysis.spectrum import WINDOWS
from .config import GEOMETRY_KEYS, MODEL_KEYS, SAMPLING_KEYS
from .physics.friction import FRICTION_MODELS
from .physics.model import RPM, Condition

_R = Condition.RANGES


@dataclass(frozen=True)
class ParamSpec:
    name: str
    type: type            # bool, int, float, str, or list (of floats)
    description: str
    low: float | None = None
    high: float | None = None
    read_only: bool = False
    choices: tuple = ()
    default: object = None     # when the parameters file does not give one


def condition_specs(teeth_pinion: int) -> tuple[ParamSpec, ...]:
    """Parameters of the operating condition (they may change while running)."""
    broken = ParamSpec("broken_tooth", int, "index of the broken pinion tooth (tooth 0 enters "
                       "the mesh at pinion angle 0)", 0, teeth_pinion - 1)
    return tuple(broken if s.name == "broken_tooth" else s for s in _CONDITION)


_CONDITION = (
    ParamSpec("friction_model", str, "tooth friction model: " + " | ".join(FRICTION_MODELS),
              choices=FRICTION_MODELS),
    ParamSpec("broken_tooth", int, "index of the broken pinion tooth (tooth 0 enters the mesh "
              "at pinion angle 0)", 0, 57),
    ParamSpec("severity", float, "fraction of the broken tooth's face width lost, 0 (healthy) "
              "to 1 (missing tooth)", *_R["severity"]),
    ParamSpec("speed_rpm", float, "input (pinion) speed set point, rpm",
              _R["speed"][0] / RPM, _R["speed"][1] / RPM),
    ParamSpec("load_torque_nm", float, "brake torque on the output shaft, N m", *_R["load_torque"]),
    ParamSpec("viscosity_mpas", float, "lubricant inlet dynamic viscosity, mPa s",
              _R["viscosity"][0] * 1e3, _R["viscosity"][1] * 1e3),
    ParamSpec("roughness_um", float, "composite RMS surface roughness, um",
              _R["roughness"][0] * 1e6, _R["roughness"][1] * 1e6),
    ParamSpec("coulomb_mu", float, "friction coefficient of the coulomb model; < 0: the mean "
              "EHL mu over the path of contact (the paper's choice)", -1.0, _R["coulomb_mu"][1]),
    ParamSpec("sensor_noise", float, "white noise added to each accelerometer, m/s^2 RMS",
              *_R["sensor_noise"]),
)
STREAM = (
    ParamSpec("real_time_factor", float, "simulated seconds per wall second (1 = real time; "
              "0 = as fast as the slowest consumer allows)", 0.0, 100.0, default=1.0),
    ParamSpec("block_size", int, "samples per published block", 16, 65536, default=512),
    ParamSpec("publish_ground_truth", bool, "publish the ground-truth table topic",
              default=True),
    ParamSpec("seed", int, "seed of the sensor noise", 0, 2 ** 31 - 1, read_only=True,
              default=0),
    ParamSpec("scenario_file", str, "YAML file of condition changes in simulated time "
              "(empty: none)", read_only=True, default=""),
    ParamSpec("frame_id", str, "frame of the accelerometers (header.frame_id)", read_only=True,
              default="gearbox"),
    ParamSpec("duration_s", float, "simulated seconds to stream, then shut down (0: until "
              "Ctrl-C)", 0.0, 1e7, read_only=True, default=0.0),
    ParamSpec("settle_s", float, "simulated seconds run before the first block and not "
              "published, so the stream starts in steady state (stamps count from the start)",
              0.0, 60.0, read_only=True, default=0.5),
    ParamSpec("wait_for_subscribers", int, "hold the stream until this many subscribers of "
              "gearbox/vibration are matched (at most 10 s), so none misses the start",
              0, 100, read_only=True, default=0),
)


def default_of(spec: ParamSpec, values: dict):
    """A parameter's default: the parameters file's value if it gives one, else the
    spec's own; numbers typed as the spec says (a file's 1 for a float is 1.0)."""
    v = values.get(spec.name, spec.default)
    if spec.type is float and v is not None:
        return float(v)
    if spec.type is int and v is not None:
        return int(v)
    return v


def fixed_specs(values: dict) -> list[ParamSpec]:
    """Read-only model parameters (``geometry.*``, ``model.*``, ``sampling.*``)."""
    out = []
    for group, keys in (("geometry", GEOMETRY_KEYS), ("model", MODEL_KEYS),
                        ("sampling", SAMPLING_KEYS)):
        for k in keys:
            v = values.get(group, {}).get(k)
            t = list if isinstance(v, list) else int if isinstance(v, int) and \
                not isinstance(v, bool) else float
            out.append(ParamSpec(f"{group}.{k}", t, f"{group} parameter {k} (see "
                                 "config/gear_sim.yaml for its source); needs a restart",
                                 read_only=True))
    return out


def check_value(spec: ParamSpec, value) -> str | None:
    """None if ``value`` is allowed for ``spec``, else the reason (names value and range)."""
    if spec.choices and value not in spec.choices:
        return f"{spec.name} = {value!r} is not allowed: one of {', '.join(spec.choices)}"
    if spec.low is not None and spec.type in (int, float):
        if not (spec.low <= value <= spec.high):
            return (f"{spec.name} = {value!r} is not allowed: must lie in "
                    f"[{spec.low:g}, {spec.high:g}]")
    return None


#: the diagnostics node's parameters (defaults here: the parameters file is the simulator's)
DIAGNOSTICS = (
    ParamSpec("window_s", float, "window length, s; must hold 10 periods of the slower shaft "
              "to resolve its sidebands; 0: automatic, whole turns of both shafts", 0.0, 60.0,
              default=1.0),
    ParamSpec("hop_s", float, "time between windows, s", 0.01, 600.0, default=0.5),
    ParamSpec("window", str, "FFT window", choices=WINDOWS,
              default="hann"),
    ParamSpec("n_harmonics", int, "mesh harmonics analysed", 1, 10, default=3),
    ParamSpec("n_sidebands", int, "sidebands per side reported", 1, 6, default=3),
    ParamSpec("channels", list, "vibration columns analysed", read_only=True,
              default=["pinion_x", "pinion_y", "pinion_z", "gear_x", "gear_y", "gear_z"]),
    ParamSpec("threshold_names", list, "indicators with alarm levels",
              default=["fm4", "ser_1"]),
    ParamSpec("threshold_warn", list, "WARN level of each threshold_names entry",
              default=[4.0, 0.3]),
    ParamSpec("threshold_error", list, "ERROR level of each threshold_names entry",
              default=[8.0, 0.6]),
    ParamSpec("stale_timeout_s", float, "wall seconds without data before the stream is STALE",
              0.1, 600.0, default=2.0),
    ParamSpec("hardware_id", str, "REP 107 hardware_id", default="gearbox"),
    ParamSpec("teeth_pinion", int, "pinion teeth (default: the parameters file)", 5, 1000,
              read_only=True),
    ParamSpec("teeth_gear", int, "gear teeth (default: the parameters file)", 5, 1000,
              read_only=True),
    ParamSpec("speed_rpm", float, "pinion speed used until the stream or the condition topic "
              "gives one, rpm", 10.0, 6000.0),
)

#: the recorder's parameters
RECORDER = (
    ParamSpec("output", str, "MCAP file to write (empty: gear_sim_<date>_<time>.mcap here)",
              read_only=True, default=""),
    ParamSpec("topics", list, "topics to record", read_only=True,
              default=["gearbox/vibration", "gearbox/ground_truth", "gearbox/condition",
                       "gearbox/stream_end", "gearbox/indicators", "/diagnostics", "/clock",
                       "/parameter_events"]),
    ParamSpec("overwrite", bool, "replace an existing file", read_only=True, default=False),
    ParamSpec("split_size_mb", float, "start a new file after this many MB (0: never)",
              0.0, 1e6, read_only=True, default=0.0),
    ParamSpec("split_duration_s", float, "start a new file after this many seconds (0: never)",
              0.0, 1e7, read_only=True, default=0.0),
    ParamSpec("compression", str, "chunk compression", choices=("zstd", "lz4", "none"),
              read_only=True, default="zstd"),
)


def help_lines(specs, defaults: dict) -> list[str]:
    """Two lines per parameter: name, type, range, default; then its description."""
    lines = []
    for s in specs:
        rng = f" [{s.low:g}, {s.high:g}]" if s.low is not None else ""
        if s.choices:
            rng = " {" + ", ".join(s.choices) + "}"
        d = default_of(s, defaults)
        ro = " (read-only)" if s.read_only else ""
        lines.append(f"  {s.name:<22} {s.type.__name__:<5}{rng:<18} default {d!r}{ro}")
        lines.append(f"      {s.description}")
    return lines
