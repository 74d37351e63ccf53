"""Declaring a node's parameters from the spec tables of :mod:`gear_sim_ros.parameters`.

rclpy types a parameter by its default and then refuses every other type:
``-p speed_rpm:=1000``, ``speed_rpm: 1000`` in a params file and ``ros2 param
set /gear_simulator speed_rpm 1000`` all send an INTEGER to a DOUBLE parameter
and were refused ("expected 'Type.DOUBLE' got 'Type.INTEGER'"). An integer is
a perfectly good floating-point value, so:

* overrides (command line, params files) are converted before the parameter
  is declared (rclpy checks them against the declared type at declaration);
* later changes (the parameter services that ``ros2 param set`` calls) pass a
  pre-set callback, which rclpy runs before its own type check, and which
  turns an INTEGER for a float parameter into the same DOUBLE.

Any other type is still refused by rclpy, with its one-line reason, and
nothing changes; a bad override at start-up becomes a one-line
:class:`~gear_sim_ros.errors.ParameterError`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

from ..errors import ParameterError
from ..parameters import ParamSpec, check_value, nested_get

if TYPE_CHECKING:
    from rclpy.node import Node


def _bound(x: float) -> float:
    # 6000 rpm computed through rad/s comes back as 6000.000000000001; a range
    # printed in an error must read as the user wrote it
    return float(f"{x:.12g}")


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    d = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
    # ranges on what can be set; a read-only model parameter is checked by the model,
    # with the model's message (and three values of a list each against the range)
    if spec.read_only and "." in spec.name:
        pass
    elif spec.low is not None and spec.high is not None and spec.type is float:
        d.floating_point_range = [FloatingPointRange(from_value=_bound(spec.low),
                                                     to_value=_bound(spec.high), step=0.0)]
    elif spec.low is not None and spec.high is not None and spec.type is int:
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high),
                                        step=1)]
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    return d


def _as_double(p: Parameter) -> Parameter:
    if p.type_ == Parameter.Type.INTEGER:
        return Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
    if p.type_ == Parameter.Type.INTEGER_ARRAY:
        return Parameter(p.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in p.value])
    return p


def declare(node: Node, specs: Sequence[ParamSpec], defaults: dict,
            values: dict | None = None) -> None:
    """Declare every spec on ``node``: default from ``defaults`` (or the spec),
    descriptor with its range; integers accepted for floats (see module doc).

    ``values`` gives explicit defaults for names (e.g. ``geometry.teeth_pinion``)
    whose spec has no entry in ``defaults``. Raises ParameterError (one line)
    for an override of the wrong type or out of range.
    """
    from ..parameters import default_of
    floats = {s.name for s in specs if s.type is float}
    float_lists = {s.name for s in specs if s.type is list and _is_float_list(s, defaults, values)}
    # rclpy keeps the overrides of the command line and params files in this
    # dict until the parameter is declared; it is the only place to convert them
    overrides = getattr(node, "_parameter_overrides", {})
    for name in floats | float_lists:
        if name in overrides:
            overrides[name] = _as_double(overrides[name])
    # a choice that reads as a number (an accuracy grade: -p gears.accuracy_grade:=6)
    for spec in specs:
        o = overrides.get(spec.name)
        if spec.choices and o is not None and o.type_ == Parameter.Type.INTEGER:
            overrides[spec.name] = Parameter(o.name, Parameter.Type.STRING, str(o.value))
    for s in specs:
        default = values[s.name] if values and s.name in values else default_of(s, defaults)
        if s.type is float and default is not None:
            default = float(default)
        try:
            node.declare_parameter(s.name, default, descriptor(s))
        except InvalidParameterTypeException:
            given = overrides[s.name].value if s.name in overrides else default
            raise ParameterError(s.name, given, f"a {_type_word(s)} is needed") from None
        except InvalidParameterValueException:
            given = overrides[s.name].value if s.name in overrides else default
            raise ParameterError(s.name, given, _allowed(s)) from None
        if s.name in overrides:
            reason = check_value(s, node.get_parameter(s.name).value)
            if reason:
                raise ParameterError(s.name, node.get_parameter(s.name).value,
                                     reason.split("is not allowed: ", 1)[-1])

    # rclpy concatenates the lists that all pre-set callbacks return, so a node
    # must have exactly one: later declarations add their names to it, a set kept on
    # the node in an attribute of this package (which rclpy's Node does not declare)
    holder: Any = node
    known = getattr(node, "_gear_sim_float_parameters", None)
    if known is None:
        known = holder._gear_sim_float_parameters = set()
        node.add_pre_set_parameters_callback(
            lambda params: [_as_double(p) if p.name in known else p for p in params])
    known |= floats | float_lists


def declare_model(node: Node, specs: Sequence[ParamSpec], defaults: dict) -> None:
    """Declare the read-only model parameters (``geometry.*``, ``model.*``,
    ``sampling.*``) with the shipped file's values as defaults.

    A value the shipped file leaves out is derived, and the node declares what it
    derived, so that ``ros2 param get`` and ``ros2 param dump`` show the value in
    use and a dump fed back with ``--params-file`` starts the same model: the
    wheels' inertias are solid discs of the declared geometry (its masses and
    pitch radii, overrides included)."""
    from ..physics.geometry import GearGeometry
    from ..physics.model import DRAWN, drawn_values
    geometry = [s for s in specs if s.name.startswith("geometry.")]
    others = [s for s in specs if not s.name.startswith("geometry.")]

    def file_value(s: ParamSpec) -> Any:
        return nested_get(defaults, s.name)
    declare(node, geometry, {}, values={s.name: file_value(s) for s in geometry})
    geo = GearGeometry.from_table(**{s.short: node.get_parameter(s.name).value
                                     for s in geometry})
    derived = {"model.inertia_pinion": geo.inertia_pinion(),
               "model.inertia_gear": geo.inertia_gear()}
    values = {s.name: file_value(s) for s in others}
    values.update({k: v for k, v in derived.items() if values.get(k) is None})
    # the gear pair's runout and deviations: the draw's where the file gives none, once
    # the grade and seed (the parameters they are drawn by) are declared
    drawn = [s for s in others if s.name in DRAWN and values.get(s.name) is None]
    first = [s for s in others if s not in drawn]
    missing = [s.name for s in first if values[s.name] is None]
    if missing:
        raise ParameterError(missing[0], None, "the shipped parameters file gives no value")
    declare(node, first, {}, values=values)
    if drawn:
        grade = node.get_parameter("gears.accuracy_grade").value
        seed = node.get_parameter("gears.gear_seed").value
        declare(node, drawn, {}, values=drawn_values(geo, str(grade), int(seed)))


def _is_float_list(spec: ParamSpec, defaults: dict, values: dict | None) -> bool:
    d = values.get(spec.name) if values and spec.name in values else \
        defaults.get(spec.name, spec.default)
    return isinstance(d, list) and bool(d) and all(isinstance(v, float) for v in d)


def _type_word(spec: ParamSpec) -> str:
    return {float: "number", int: "integer", bool: "boolean (true or false)",
            str: "string", list: "list"}[spec.type]


def _allowed(spec: ParamSpec) -> str:
    if spec.choices:
        return "one of " + ", ".join(spec.choices)
    if spec.low is not None:
        return f"must lie in [{spec.low:g}, {spec.high:g}]"
    return "see --help"
