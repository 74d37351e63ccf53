"""Every parameter of gear_sim_ros in one table: name, type, unit, range, default, text.

This module sits at the bottom layer (it imports nothing of the package but
:mod:`.errors`, :mod:`.paramspec`, where :class:`ParamSpec` is, and :mod:`.faults`, the
fault catalogue's parameters), so every layer reads its facts from here:

* the physics validates its inputs against it (:meth:`ParamSpec.check_si`),
  with the same one-line message as the edge;
* the config and scenario readers know the keys and groups from it;
* the ROS nodes build their descriptors (ranges, read-only) and their
  ``--help`` from it, and validate ``ros2 param set`` with :func:`check_value`;
* the documentation's parameter reference is generated from it (``docs/hooks.py``).

Names carry their unit (``speed_rpm``, ``sensor_noise_ms2``); the model works in
SI inside, and ``si`` is the factor from the parameter's unit to SI. Defaults
of the simulator come from the shipped ``config/gear_sim.yaml``; ``default``
here is used when the file gives none (the other nodes' parameters).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import replace
from typing import Any

from .faults import FAULT_PARAMS, FAULTS, fault_code, fault_type  # noqa: F401 (the table's)
from .paramspec import ParamSpec, allowed_text, check_value  # noqa: F401 (the table's)
from .topics import RECORDED_TOPICS

#: wall seconds a producer (the simulator, the replay) waits at most for its
#: consumers before it starts anyway
START_WAIT_MAX_S = 10.0

RPM = 2.0 * math.pi / 60.0          # rad/s per rpm

#: tooth friction models (paper, section 3)
FRICTION_MODELS = ("none", "coulomb", "ehl")
#: geometry of the broken tooth's loss (gear_sim_ros.physics.mesh says what each removes)
BREAKAGE_SHAPES = ("entering", "leaving", "tip", "uniform")
#: FFT windows of the spectra and the diagnostics
WINDOWS = ("rect", "hann", "flattop")
#: where the coulomb model's constant mu comes from: the mean EHL mu over the path of
#: contact at the operating point (the paper's choice), or the coulomb_mu parameter
COULOMB_MU_MODES = ("mean_ehl", "fixed")
#: allowed constant mu of the coulomb model
COULOMB_MU_RANGE = (0.0, 0.5)


# --- the operating condition: may change while the simulator runs -------------------
_TOOTH_TEXT = "index of the broken pinion tooth (tooth 0 enters the mesh at pinion angle 0)"
CONDITION = (
    ParamSpec("friction_model", str, "tooth friction model: " + " | ".join(FRICTION_MODELS),
              choices=FRICTION_MODELS, field="friction_model"),
    ParamSpec("broken_tooth", int, _TOOTH_TEXT, 0, 999, field="broken_tooth"),
    ParamSpec("breakage_shape", str, "what the broken tooth loses: " + " | ".join(BREAKAGE_SHAPES)
              + " (face width from the end entering or leaving contact first, profile height "
              "from the tip, or stiffness along its whole line)", choices=BREAKAGE_SHAPES,
              field="breakage_shape"),
    ParamSpec("severity", float, "fraction the broken tooth loses, 0 (healthy) to 1 (missing "
              "tooth): of its face width (entering, leaving), of its active profile height "
              "(tip), of its stiffness (uniform)", 0.0, 1.0, field="severity"),
    ParamSpec("speed_rpm", float, "input (pinion) speed set point, rpm", 10.0, 6000.0,
              unit="rpm", si=RPM, field="speed"),
    ParamSpec("load_torque_nm", float, "brake torque on the output shaft, N m", 0.5, 500.0,
              unit="N m", field="load_torque"),
    ParamSpec("viscosity_mpas", float, "lubricant inlet dynamic viscosity, mPa s", 1.0, 2000.0,
              unit="mPa s", si=1e-3, field="viscosity"),
    ParamSpec("roughness_um", float, "composite RMS surface roughness, um", 0.0, 3.0,
              unit="um", si=1e-6, field="roughness"),
    ParamSpec("coulomb_mu_mode", str, "where the coulomb model's constant mu comes from: "
              "mean_ehl (the mean EHL mu over the path of contact at the operating point, the "
              "paper's choice) | fixed (coulomb_mu)", choices=COULOMB_MU_MODES,
              field="coulomb_mu_mode"),
    ParamSpec("coulomb_mu", float, "friction coefficient of the coulomb model when "
              "coulomb_mu_mode is fixed", *COULOMB_MU_RANGE, field="coulomb_mu",
              hint="for the mean EHL mu, the paper's choice: coulomb_mu_mode mean_ehl"),
    ParamSpec("sensor_noise_ms2", float, "white noise added to each accelerometer, m/s^2 RMS",
              0.0, 1e4, unit="m/s^2", field="sensor_noise"),
    # --- non-stationary operation (docs: non-stationary operation) ---
    ParamSpec("speed_ramp_s", float, "a change of speed_rpm ramps the drive's set point "
              "linearly from its current value to the new one over this time, s (0: a step)",
              0.0, 3600.0, unit="s", field="speed_ramp"),
    ParamSpec("speed_fluctuation_rpm", float, "amplitude of a slow sinusoidal fluctuation of "
              "the set point around speed_rpm, rpm (0: none)", 0.0, 1000.0, unit="rpm", si=RPM,
              field="speed_fluctuation"),
    ParamSpec("speed_fluctuation_period_s", float, "period of the set point's fluctuation, s",
              0.05, 3600.0, unit="s", field="speed_fluctuation_period"),
    ParamSpec("load_ripple_nm", float, "amplitude of a sinusoidal ripple of the brake torque, "
              "N m (0: none)", 0.0, 500.0, unit="N m", field="load_ripple"),
    ParamSpec("load_ripple_order", float, "order of the load ripple, per revolution of the "
              "output (load) shaft, phase from its nominal angle", 0.1, 100.0,
              field="load_ripple_order"),
    ParamSpec("load_noise_nm", float, "seeded random fluctuation of the brake torque, N m RMS "
              "(0: none)", 0.0, 500.0, unit="N m", field="load_noise"),
    ParamSpec("load_noise_bandwidth_hz", float, "bandwidth of the random load: 2nd-order "
              "Butterworth low-pass of white noise, -3 dB frequency, Hz", 0.1, 1000.0,
              unit="Hz", field="load_noise_bandwidth"),
    *FAULT_PARAMS,
)
CONDITION_KEYS = tuple(s.name for s in CONDITION)

FAULT_AMOUNTS = tuple(FAULTS.values())
CONDITION_BY_FIELD = {s.field: s for s in CONDITION}
#: the condition's pinion-tooth indices (bounded by the pinion's teeth)
TOOTH_INDICES = ("broken_tooth", "crack_tooth", "spall_tooth", "pitting_tooth")


def condition_specs(teeth_pinion: int) -> tuple[ParamSpec, ...]:
    """The condition parameters, with the tooth indices and pitting_teeth bounded by this
    gear's teeth."""
    bounded = {s.name: replace(s, high=teeth_pinion - 1)
               for s in CONDITION if s.name in TOOTH_INDICES}
    bounded["pitting_teeth"] = replace(spec_named(CONDITION, "pitting_teeth"), high=teeth_pinion)
    return tuple(bounded.get(s.name, s) for s in CONDITION)


# --- read-only model parameters: geometry.*, model.*, sampling.* -------------------------
_SOLID_DISC = "for a solid disc of the wheel's mass on its pitch radius, leave the key out"
GEOMETRY = (
    ParamSpec("geometry.teeth_pinion", int, "pinion teeth z1 (Table 1: 58)", 5, 1000,
              read_only=True, field="teeth_pinion"),
    ParamSpec("geometry.teeth_gear", int, "gear teeth z2 (Table 1: 47)", 5, 1000,
              read_only=True, field="teeth_gear"),
    ParamSpec("geometry.normal_module_mm", float, "normal module m_n, mm", 0.0, 100.0,
              read_only=True, unit="mm", si=1e-3, field="normal_module", low_open=True),
    ParamSpec("geometry.normal_pressure_angle_deg", float, "normal pressure angle, deg",
              10.0, 35.0, read_only=True, unit="deg", si=math.pi / 180,
              field="normal_pressure_angle"),
    ParamSpec("geometry.helix_angle_deg", float, "helix angle at the pitch circle, deg",
              0.0, 45.0, read_only=True, unit="deg", si=math.pi / 180, field="helix_angle",
              low_open=True),
    ParamSpec("geometry.face_width_mm", float, "face width b, mm", 0.0, 1000.0,
              read_only=True, unit="mm", si=1e-3, field="face_width", low_open=True),
    ParamSpec("geometry.eps_alpha", float, "transverse contact ratio (Table 1: 1.652)",
              1.0, 3.0, read_only=True, field="eps_alpha"),
    ParamSpec("geometry.mass_pinion_kg", float, "pinion mass, kg", 0.0, None, read_only=True,
              unit="kg", field="mass_pinion", low_open=True),
    ParamSpec("geometry.mass_gear_kg", float, "gear mass, kg", 0.0, None, read_only=True,
              unit="kg", field="mass_gear", low_open=True),
)
MODEL = (
    ParamSpec("model.k0", float, "mesh stiffness per unit contact-line length, N/m^2",
              1e7, 1e13, read_only=True, unit="N/m^2", field="k0"),
    ParamSpec("model.mesh_damping_ratio", float, "mesh damping ratio", 0.0, 1.0,
              read_only=True, field="mesh_damping_ratio"),
    ParamSpec("model.bearing_stiffness_pinion", list, "pinion bearing stiffness in x (OLOA), "
              "y (LOA), z (axial), N/m", 1e5, 1e12, read_only=True, unit="N/m",
              field="bearing_stiffness_pinion"),
    ParamSpec("model.bearing_stiffness_gear", list, "gear bearing stiffness in x, y, z, N/m",
              1e5, 1e12, read_only=True, unit="N/m", field="bearing_stiffness_gear"),
    ParamSpec("model.bearing_damping_ratio_pinion", list, "damping ratio of the pinion "
              "bearing in x (OLOA), y (LOA), z (axial)", 0.0, 1.0, read_only=True,
              field="bearing_damping_ratio_pinion"),
    ParamSpec("model.bearing_damping_ratio_gear", list, "damping ratio of the gear bearing in "
              "x, y, z", 0.0, 1.0, read_only=True, field="bearing_damping_ratio_gear"),
    ParamSpec("model.shaft_stiffness_motor", float, "motor-pinion shaft torsional stiffness "
              "k1, N m/rad", 10.0, 1e9, read_only=True, unit="N m/rad",
              field="shaft_stiffness_motor"),
    ParamSpec("model.shaft_stiffness_load", float, "gear-load shaft torsional stiffness k2, "
              "N m/rad", 10.0, 1e9, read_only=True, unit="N m/rad",
              field="shaft_stiffness_load"),
    ParamSpec("model.shaft_damping_ratio", float, "shaft damping ratio", 0.0, 1.0,
              read_only=True, field="shaft_damping_ratio"),
    ParamSpec("model.inertia_motor", float, "motor inertia, kg m^2", 1e-6, 100.0,
              read_only=True, unit="kg m^2", field="inertia_motor"),
    ParamSpec("model.inertia_load", float, "load inertia, kg m^2", 1e-6, 100.0,
              read_only=True, unit="kg m^2", field="inertia_load"),
    ParamSpec("model.inertia_pinion", float, "pinion polar inertia, kg m^2; absent from the "
              "parameters file: a solid disc of the pinion's mass on its pitch radius",
              1e-7, 100.0, read_only=True, unit="kg m^2", field="inertia_pinion",
              hint=_SOLID_DISC),
    ParamSpec("model.inertia_gear", float, "gear polar inertia, kg m^2; absent from the "
              "parameters file: a solid disc of the gear's mass on its pitch radius",
              1e-7, 100.0, read_only=True, unit="kg m^2", field="inertia_gear",
              hint=_SOLID_DISC),
    ParamSpec("model.speed_control_bandwidth_hz", float, "bandwidth of the motor drive's "
              "PI speed loop, Hz", 0.01, 50.0, read_only=True, unit="Hz",
              field="speed_control_bandwidth_hz"),
    # the physical bearings (docs: the model, bearing faults): one geometry for all four
    ParamSpec("model.bearing_elements", int, "rolling elements per bearing", 3, 60,
              read_only=True, field="bearing_elements"),
    ParamSpec("model.bearing_element_diameter_mm", float, "rolling element diameter, mm",
              0.5, 200.0, read_only=True, unit="mm", si=1e-3, field="bearing_element_diameter"),
    ParamSpec("model.bearing_pitch_diameter_mm", float, "pitch diameter of the elements' "
              "centres, mm", 5.0, 2000.0, read_only=True, unit="mm", si=1e-3,
              field="bearing_pitch_diameter"),
    ParamSpec("model.bearing_contact_angle_deg", float, "contact angle, deg (0: a "
              "deep-groove ball bearing without thrust)", 0.0, 45.0, read_only=True,
              unit="deg", si=math.pi / 180.0, field="bearing_contact_angle"),
    ParamSpec("model.bearing_bore_mm", float, "bore: the shaft diameter the bearings sit on, "
              "mm", 2.0, 1000.0, read_only=True, unit="mm", si=1e-3, field="bearing_bore"),
    ParamSpec("model.bearing_a_mm", float, "distance of bearing a of each shaft (the drive "
              "side) from the gear's mid-plane, mm", 1.0, 5000.0, read_only=True, unit="mm",
              si=1e-3, field="bearing_a"),
    ParamSpec("model.bearing_b_mm", float, "distance of bearing b of each shaft (the far "
              "side) from the gear's mid-plane, mm", 1.0, 5000.0, read_only=True, unit="mm",
              si=1e-3, field="bearing_b"),
)
SAMPLING = (
    ParamSpec("sampling.sample_rate_hz", float, "accelerometer sample rate, Hz", 1000.0, 1e6,
              read_only=True, unit="Hz", field="sample_rate"),
    ParamSpec("sampling.substeps", int, "RK4 steps per output sample", 1, 64, read_only=True,
              field="substeps"),
    ParamSpec("sampling.table_per_mesh", int, "mesh-table points per mesh period", 8, 4096,
              read_only=True, field="table_per_mesh"),
)
#: accuracy grades: ideal gears (identical teeth, no runout: the paper's model), or a
#: grade of ISO 1328-1:1995 (gear_sim_ros.physics.deviations)
ACCURACY_GRADES = ("ideal",) + tuple(str(q) for q in range(0, 13))
#: the wheels, and the deviations a parameters file may give per tooth (they replace the
#: draw's, quantity by quantity; material positive, docs: real gears)
WHEELS = ("pinion", "gear")
TOOTH_QUANTITIES = {
    "cumulative_pitch": "cumulative pitch deviation F_pk (the tooth's position on the "
                        "reference circle, + ahead; the set's mean is removed)",
    "profile_slope": "profile slope deviation f_H_alpha (material at the tip minus at the "
                     "root)",
    "profile_form": "profile form deviation f_f_alpha (a parabola over the profile, + "
                    "barrelled)",
    "helix_slope": "helix slope deviation f_H_beta (material at the far face end minus the "
                   "near)",
    "helix_form": "helix form deviation f_f_beta (a parabola over the face, + crowned)",
}
#: bounds of the given deviations, each value as given: about twice grade 12's cumulative
#: pitch tolerance for this pair (F_p 211 um for the pinion, 198 um for the gear), where
#: the linear mesh and the line-of-action mapping have long stopped meaning anything
DEVIATION_MAX_UM = 500.0
ECCENTRICITY_MAX_UM = 500.0
GEARS = (
    ParamSpec("gears.accuracy_grade", str, "the gear pair's accuracy: ideal (every tooth "
              "perfect, no runout: the paper's model) or an ISO 1328-1:1995 grade 0..12, "
              "within whose tolerances every tooth's pitch, profile and helix deviations and "
              "each wheel's eccentricity are drawn", read_only=True, choices=ACCURACY_GRADES,
              field="accuracy_grade", default="ideal"),
    ParamSpec("gears.gear_seed", int, "which individual gear pair of that grade: the seed of "
              "its deviations", 0, 2 ** 31 - 1, read_only=True, field="gear_seed", default=0),
    *(ParamSpec(f"gears.eccentricity_{w}_um", float, f"eccentricity of the {w}'s teeth on "
                "its shaft (runout), um; absent from the parameters file: drawn within the "
                "grade's runout tolerance (0 for ideal gears)", 0.0, ECCENTRICITY_MAX_UM,
                read_only=True, unit="um", field=f"eccentricity_{w}_um")
      for w in WHEELS),
    *(ParamSpec(f"gears.eccentricity_{w}_phase_deg", float, f"angle of the {w}'s "
                "eccentricity in its own frame from its angle 0, deg; absent: drawn "
                "(uniform; 0 for ideal gears)", 0.0, 360.0, read_only=True, unit="deg",
                field=f"eccentricity_{w}_phase_deg")
      for w in WHEELS),
    *(ParamSpec(f"gears.{w}_{q}_um", list, f"the {w}'s {TOOTH_QUANTITIES[q]}, um: one "
                "value per tooth, tooth 0 first; absent or empty: drawn by grade and seed "
                "(0 for ideal gears)", -DEVIATION_MAX_UM, DEVIATION_MAX_UM, read_only=True,
                unit="um", field=f"{w}_{q}_um")
      for w in WHEELS for q in TOOTH_QUANTITIES),
)
#: the gear pair's values a parameters file may give, replacing the draw's (the runout,
#: the per-tooth deviations): absent ones are drawn by accuracy_grade and gear_seed
GEARS_GIVEN = tuple(s for s in GEARS if s.short not in ("accuracy_grade", "gear_seed"))
#: the sensor chain (gear_sim_ros.physics.sensors; docs: the sensor chain). Nested in the
#: parameters file (sensors: {housing: {...}, accelerometer: {...}, ...}), dotted names
#: in ROS. The shipped file gives every value; ranges that depend on the substep rate
#: (modes and the mounted resonance below 0.45 of it) are the chain's own check.
TACHO_SHAFTS = ("pinion", "gear")
SENSORS = (
    ParamSpec("sensors.enabled", bool, "the sensor chain: housing channels (a modal housing "
              "driven by the bearing forces, IEPE accelerometers, the DAQ) and a tacho "
              "channel, on gearbox/vibration after the bodies' columns", read_only=True),
    ParamSpec("sensors.seed", int, "which set of sensors: the seed of their sensitivity "
              "errors, noise floor and tacho jitter", 0, 2 ** 31 - 1, read_only=True),
    ParamSpec("sensors.housing.channels", list, "names of the housing channels, "
              "housing_<position>_<axis> (letters, digits, _)", read_only=True),
    ParamSpec("sensors.housing.mode_frequencies_hz", list, "natural frequency of each housing "
              "mode, Hz (up to 0.45 of the substep rate)", 1.0, None, read_only=True,
              unit="Hz"),
    ParamSpec("sensors.housing.mode_damping", list, "damping ratio of each housing mode",
              1e-4, 0.5, read_only=True),
    ParamSpec("sensors.housing.mode_shapes_bearings", list, "mass-normalised shape of each "
              "mode at the six bearing directions (pinion x, y, z, gear x, y, z), mode after "
              "mode, 1/sqrt(kg)", -100.0, 100.0, read_only=True, unit="1/sqrt(kg)"),
    ParamSpec("sensors.housing.mode_shapes_sensors", list, "mass-normalised shape of each "
              "mode at each housing channel, mode after mode, 1/sqrt(kg)", -100.0, 100.0,
              read_only=True, unit="1/sqrt(kg)"),
    ParamSpec("sensors.accelerometer.sensitivity_mv_per_g", float, "nominal sensitivity, "
              "mV/g", 0.1, 10000.0, read_only=True, unit="mV/g"),
    ParamSpec("sensors.accelerometer.sensitivity_tolerance", float, "each sensor's actual "
              "sensitivity lies within +- this fraction of the nominal (seeded)", 0.0, 0.5,
              read_only=True),
    ParamSpec("sensors.accelerometer.resonance_hz", float, "mounted resonance, Hz (up to "
              "0.45 of the substep rate)", 100.0, None, read_only=True, unit="Hz"),
    ParamSpec("sensors.accelerometer.resonance_q", float, "quality factor of the mounted "
              "resonance", 0.5, 1000.0, read_only=True),
    ParamSpec("sensors.accelerometer.highpass_hz", float, "high-pass corner (-3 dB), Hz",
              0.01, 100.0, read_only=True, unit="Hz"),
    ParamSpec("sensors.accelerometer.noise_ug_per_rthz", float, "noise floor, ug/sqrt(Hz)",
              0.0, 1e5, read_only=True, unit="ug/sqrt(Hz)"),
    ParamSpec("sensors.daq.range_v", float, "ADC input range +-, V (beyond it: clipped and "
              "counted)", 0.01, 100.0, read_only=True, unit="V"),
    ParamSpec("sensors.daq.bits", int, "ADC resolution, bits", 4, 32, read_only=True),
    ParamSpec("sensors.tacho.shaft", str, "the tacho's shaft: pinion | gear",
              choices=TACHO_SHAFTS, read_only=True),
    ParamSpec("sensors.tacho.pulses_per_rev", int, "tacho pulses per revolution", 1, 1000,
              read_only=True),
    ParamSpec("sensors.tacho.duty", float, "fraction of each pulse period high", 0.05, 0.95,
              read_only=True),
    ParamSpec("sensors.tacho.jitter_us", float, "edge-timing jitter, standard deviation, us",
              0.0, 100.0, read_only=True, unit="us"),
    ParamSpec("sensors.tacho.level_v", float, "pulse level, V (within the DAQ's range / 1.2)",
              0.1, 100.0, read_only=True, unit="V"),
    ParamSpec("sensors.background.density_ug_per_rthz", float, "coloured broadband "
              "background at the housing channels: its density at 1 kHz, ug/sqrt(Hz) (0: "
              "none)", 0.0, 1e6, read_only=True, unit="ug/sqrt(Hz)"),
    ParamSpec("sensors.background.exponent", float, "the background's PSD slope, "
              "PSD ~ f^-exponent (0 white, 1 pink, 2 brown)", 0.0, 2.0, read_only=True),
    ParamSpec("sensors.background.corner_hz", float, "the background is flat below this, Hz",
              0.1, 500.0, read_only=True, unit="Hz"),
    ParamSpec("sensors.tones.pole_pairs", int, "the motor's pole pairs (electrical frequency "
              "= pole pairs x the pinion's rate)", 1, 32, read_only=True),
    ParamSpec("sensors.tones.amplitudes_ms2", list, "amplitude of each harmonic 1, 2, ... of "
              "the electrical frequency at the housing channels, m/s^2 (empty: none)",
              0.0, 1e4, read_only=True, unit="m/s^2"),
)
SENSORS_BY_NAME = {s.name: s for s in SENSORS}
#: group -> its specs (the sections of the parameters file)
GROUPS = {"geometry": GEOMETRY, "model": MODEL, "sampling": SAMPLING, "gears": GEARS,
          "sensors": SENSORS}


def group_keys(group: str) -> tuple[str, ...]:
    return tuple(s.short for s in GROUPS[group])


def spec_by_field(specs: Iterable[ParamSpec], field: str) -> ParamSpec:
    for s in specs:
        if s.field == field:
            return s
    raise KeyError(field)


def fixed_specs() -> list[ParamSpec]:
    """Read-only model parameters (``geometry.*``, ``model.*``, ``sampling.*``,
    ``gears.*``, ``sensors.*``)."""
    return [s for group in GROUPS.values() for s in group]


# --- the simulator node's stream parameters -----------------------------------------------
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
              "Ctrl-C)", 0.0, 1e7, read_only=True, default=0.0, unit="s"),
    ParamSpec("settle_s", float, "simulated seconds run before the first block and not "
              "published, so the stream starts in steady state (stamps count from the start)",
              0.0, 60.0, read_only=True, default=0.5, unit="s"),
    ParamSpec("fast_path", bool, "replay the periodic steady state once the RK4 solution "
              "repeats over a period (false: RK4 throughout; see the docs, benchmarks)",
              read_only=True, default=True),
    ParamSpec("wait_for_subscribers", int, "hold the stream until this many subscribers of "
              f"gearbox/vibration are matched (at most {START_WAIT_MAX_S:g} s), so none "
              "misses the start",
              0, 100, read_only=True, default=0),
)


def nested_get(values: dict, dotted: str, default: Any = None) -> Any:
    """``values["a"]["b"]["c"]`` for ``"a.b.c"`` (a parameters file's nesting), or
    ``default`` where a level is missing."""
    v: Any = values
    for part in dotted.split("."):
        if not isinstance(v, dict) or part not in v:
            return default
        v = v[part]
    return v


def nested_set(values: dict, dotted: str, value: Any) -> None:
    """Set ``values["a"]["b"]["c"]`` for ``"a.b.c"``, making the levels."""
    *groups, key = dotted.split(".")
    for g in groups:
        values = values.setdefault(g, {})
    values[key] = value


def default_of(spec: ParamSpec, values: dict) -> Any:
    """A parameter's default: the parameters file's value if it gives one, else the
    spec's own; numbers typed as the spec says (a file's 1 for a float is 1.0)."""
    v = nested_get(values, spec.name, spec.default)
    if spec.type is float and v is not None:
        return float(v)
    if spec.type is int and v is not None:
        return int(v)
    return v


#: where the diagnostics' and the baselines' shaft angle comes from: the stream's exact
#: angle, or its tacho channel (computed order tracking)
ANGLE_SOURCES = ("exact", "tacho")
#: the diagnostics node's parameters (defaults here: the parameters file is the simulator's)
DIAGNOSTICS = (
    ParamSpec("window_s", float, "window length, s; must hold 10 periods of the slower shaft "
              "to resolve its sidebands; 0: automatic, whole turns of both shafts", 0.0, 60.0,
              default=1.0, unit="s"),
    ParamSpec("hop_s", float, "time between windows, s", 0.01, 600.0, default=0.5, unit="s"),
    ParamSpec("window", str, "FFT window function", choices=WINDOWS, default="hann"),
    ParamSpec("n_harmonics", int, "mesh harmonics analysed", 1, 10, default=3),
    ParamSpec("n_sidebands", int, "sidebands per side reported", 1, 6, default=3),
    ParamSpec("channels", list, "vibration columns analysed: the bodies' pinion_x .. gear_z, "
              "or the sensor chain's housing_* channels", read_only=True,
              default=["pinion_x", "pinion_y", "pinion_z", "gear_x", "gear_y", "gear_z"]),
    ParamSpec("threshold_names", list, "indicators with alarm levels",
              default=["fm4", "ser_1", "bpfo_pinion", "bpfi_pinion", "bsf_pinion"]),
    ParamSpec("threshold_warn", list, "WARN level of each threshold_names entry",
              default=[4.0, 0.3, 6.0, 6.0, 6.0]),
    ParamSpec("threshold_error", list, "ERROR level of each threshold_names entry",
              default=[8.0, 0.6, 12.0, 12.0, 12.0]),
    ParamSpec("envelope", bool, "compute the envelope (bearing) indicators when the stream "
              "gives its bearings' orders: a kurtogram, the squared envelope spectrum and "
              "each shaft's BPFO, BPFI and BSF lines per channel (about 5 ms per channel and "
              "window)", read_only=True, default=True),
    ParamSpec("stale_timeout_s", float, "wall seconds without data before the stream is STALE",
              0.1, 600.0, default=2.0, unit="s"),
    ParamSpec("hardware_id", str, "REP 107 hardware_id", default="gearbox"),
    ParamSpec("teeth_pinion", int, "pinion teeth until the condition topic gives them",
              5, 1000, read_only=True),
    ParamSpec("teeth_gear", int, "gear teeth until the condition topic gives them", 5, 1000,
              read_only=True),
    ParamSpec("speed_rpm", float, "pinion speed used until the stream or the condition topic "
              "gives one, rpm", 10.0, 6000.0, unit="rpm"),
    ParamSpec("angle_source", str, "the shaft angle of the TSA and the shaft rate: exact (the "
              "stream's pinion_angle column) | tacho (estimated in each window from the "
              "stream's tacho column, as a test rig has it)", choices=ANGLE_SOURCES,
              read_only=True, default="exact"),
    ParamSpec("tacho_pulses_per_rev", int, "the tacho's pulses per revolution (default: the "
              "shipped parameters file's sensors.tacho.pulses_per_rev; set it when the "
              "simulator's tacho differs)", 1, 1000, read_only=True),
    ParamSpec("tacho_shaft", str, "the tacho's shaft: pinion | gear (default: the shipped "
              "parameters file's sensors.tacho.shaft)", choices=TACHO_SHAFTS, read_only=True),
)
#: the diagnostics' limits, for the plain analysis engine's own checks
DIAGNOSTICS_BY_NAME = {s.name: s for s in DIAGNOSTICS}

#: the example detector node's parameters (gear-sim detector; docs: scoring a detector)
DETECTOR = (
    ParamSpec("window_s", float, "window length, s", 0.05, 60.0, default=1.0, unit="s"),
    ParamSpec("hop_s", float, "time between windows, s", 0.01, 600.0, default=0.5, unit="s"),
    ParamSpec("channel", str, "vibration column analysed", read_only=True,
              choices=("pinion_x", "pinion_y", "pinion_z", "gear_x", "gear_y", "gear_z"),
              default="pinion_y"),
    ParamSpec("threshold", float, "alarm when the window's RMS reaches this, m/s^2", 0.0, 1e6,
              default=1.0, unit="m/s^2"),
)

#: the chunk compressions of MCAP files (the recorder's and a dataset's)
COMPRESSIONS = ("zstd", "lz4", "none")
#: the recorder's parameters
RECORDER = (
    ParamSpec("output", str, "MCAP file to write (empty: gear_sim_<date>_<time>.mcap here)",
              read_only=True, default=""),
    ParamSpec("topics", list, "topics to record", read_only=True,
              default=[t.name for t in RECORDED_TOPICS]),
    ParamSpec("overwrite", bool, "replace an existing file", read_only=True, default=False),
    ParamSpec("split_size_mb", float, "start a new file after this many MB (0: never)",
              0.0, 1e6, read_only=True, default=0.0, unit="MB"),
    ParamSpec("split_duration_s", float, "start a new file after this many seconds (0: never)",
              0.0, 1e7, read_only=True, default=0.0, unit="s"),
    ParamSpec("compression", str, "chunk compression", choices=COMPRESSIONS,
              read_only=True, default="zstd"),
)


def model_fields(section: dict) -> dict[str, Any]:
    """A parameters file's ``model`` section as ModelParams' fields: a value given in
    another unit than SI (``bearing_*_mm``, ``_deg``) checked and converted; keys that
    are no model parameter are left out (the file's reader refuses them)."""
    by_short = {s.short: s for s in MODEL}
    out: dict[str, Any] = {}
    for k, v in section.items():
        spec = by_short.get(k)
        if spec is not None:
            out[spec.field] = v if spec.si == 1.0 else spec.check(v) * spec.si
    return out


def spec_named(specs: Iterable[ParamSpec], name: str) -> ParamSpec:
    """The spec of ``name`` in a table (KeyError if it has none)."""
    for s in specs:
        if s.name == name:
            return s
    raise KeyError(name)


#: the top-level settings of a dataset spec (gear-sim dataset): the stream's own where a
#: case has the same setting as the simulator node, the recorder's compression
DATASET = (
    ParamSpec("seed", int, "master seed of the design (each case's own seed is drawn from "
              "it unless given)", 0, 2 ** 31 - 1, default=0),
    ParamSpec("duration_s", float, "simulated seconds recorded per case", 0.0, 1e5,
              default=20.0, unit="s", low_open=True),
    spec_named(STREAM, "settle_s"),
    spec_named(STREAM, "block_size"),
    spec_named(STREAM, "frame_id"),
    # lz4, not the recorder's zstd: measured by gear-sim bench dataset (2026-12-17, 2-core
    # VM), a case's writing beyond its integration costs 17.8 ms per simulated second
    # with lz4 against 40.4 with zstd (the mcap library's level 3) and 22.3 uncompressed,
    # for files 20 % larger than zstd's and 7 % smaller than uncompressed
    ParamSpec("compression", str, "chunk compression of the case files",
              choices=COMPRESSIONS, default="lz4"),
)
