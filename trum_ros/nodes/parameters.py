"""Parameters declared with :func:`trum_ros.model.parameter.param` as ROS 2 parameters.

:func:`descriptor` turns any such field into a ``ParameterDescriptor`` (type, meaning, unit,
range or choices, read-only), so the nodes' own parameters and the physics parameters are
declared alike (:func:`declare_fields` declares a whole dataclass). For the ``sim`` node,
every field of :class:`~trum_ros.model.params.ModelParams` but the ``drive`` and ``load``
sections (commands arrive on ``cmd/drive`` and ``cmd/load`` only) becomes a parameter with
its dotted name (``spring.preload_N``), its type, a description that says where the default
comes from (and, for an unmeasured one, its plausible range), and its range as a ``FloatingPointRange`` or ``IntegerRange``. The config file
gives the defaults; ``--ros-args -p spring.preload_N:=1.5`` overrides them.
"""

from __future__ import annotations

import dataclasses
import math
from difflib import get_close_matches
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.node import Node
from rclpy.parameter import Parameter

from trum_ros.model.parameter import ParameterError, default_of, spec_of
from trum_ros.model.params import ModelParams, parse_override

COMMAND_SECTIONS = ("drive", "load")
"""Sections that are commands (topics), not parameters."""


def physics_fields() -> dict[str, tuple[str, dataclasses.Field]]:
    """Map ``section.key`` to (section, dataclass field) for every physics parameter."""
    out = {}
    for section in dataclasses.fields(ModelParams):
        if not dataclasses.is_dataclass(section.default_factory) or section.name in COMMAND_SECTIONS:
            continue
        for f in dataclasses.fields(section.default_factory):
            out[f"{section.name}.{f.name}"] = (section.name, f)
    return out


def descriptor(name: str, f: dataclasses.Field, additional_constraints: str = "") -> ParameterDescriptor:
    """The descriptor of a :func:`~trum_ros.model.parameter.param` field: type, meaning
    with unit and source, range or choices, read-only."""
    default = default_of(f)
    spec = spec_of(f)
    unit = spec.unit_of(f.name)
    text = spec.description + (f" [{unit}]" if unit and unit != "1" else "")
    if spec.source:
        text += f" (default: {spec.source})"
    if spec.plausible is not None:
        text += f"; plausible {spec.plausible}: {spec.plausible.why}"
    desc = ParameterDescriptor(name=name, description=text.strip(), read_only=spec.read_only,
                               additional_constraints="; ".join(
                                   c for c in (spec.allowed() if spec.choices else "", additional_constraints) if c))
    if isinstance(default, bool):
        desc.type = ParameterType.PARAMETER_BOOL
    elif isinstance(default, int):
        desc.type = ParameterType.PARAMETER_INTEGER
        if spec.lo is not None and spec.hi is not None:
            desc.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    elif isinstance(default, float):
        desc.type = ParameterType.PARAMETER_DOUBLE
        if spec.lo is not None and spec.hi is not None:
            desc.floating_point_range = [FloatingPointRange(from_value=float(spec.lo), to_value=float(spec.hi),
                                                            step=0.0)]
    elif isinstance(default, str):
        desc.type = ParameterType.PARAMETER_STRING
    elif default and all(isinstance(v, str) for v in default):
        desc.type = ParameterType.PARAMETER_STRING_ARRAY
    else:
        desc.type = ParameterType.PARAMETER_DOUBLE_ARRAY
        if not default:
            desc.additional_constraints = "; ".join(
                c for c in ("[nan] (.nan in YAML) stands for the empty list", desc.additional_constraints) if c)
    return desc


def declare_fields(node: Node, cls: type, prefix: str = "") -> dict[str, Any]:
    """Declare every field of the :func:`~trum_ros.model.parameter.param` dataclass ``cls``
    as the parameter ``prefix + field`` of ``node``, at its default.

    Returns
    -------
    dict
        Each field's value (the override, else the default), by field name.

    Raises
    ------
    ParameterError
        An override of the wrong type or out of range, naming the parameter.
    """
    return {f.name: ros_value(declare(node, prefix + f.name, f, default_of(f)), f) for f in dataclasses.fields(cls)}


def declare(node: Node, name: str, f: dataclasses.Field, value: Any, additional_constraints: str = "") -> Any:
    """Declare the :func:`~trum_ros.model.parameter.param` field ``f`` as parameter ``name``
    of ``node`` with its descriptor and the default ``value``; returns the parameter's value
    (the override, else ``value``).

    Raises
    ------
    ParameterError
        An override of the wrong type or out of range, naming the parameter, the value and
        what is allowed.
    """
    given = node._parameter_overrides.get(name)
    if given is not None and given.type_ == Parameter.Type.NOT_SET and isinstance(default_of(f), list):
        # `-p name:=[]` or `name: []` in a params file: rcl reads an empty list as "not set"
        node._parameter_overrides[name] = Parameter(name, value=declared_value([], f))
    try:
        return node.declare_parameter(name, declared_value(value, f),
                                      descriptor(name, f, additional_constraints)).value
    except Exception as exc:  # rclpy's InvalidParameter*Exception
        given = node._parameter_overrides.get(name)
        raise ParameterError(f"{name} = {given.value if given else value!r} is not accepted "
                             f"(allowed: {spec_of(f).allowed()}): {exc}") from None


#: what the sim node says of a physics parameter besides its range
REBUILD_NOTE = "taken only while paused (~/pause with data: true): a change rebuilds the model from rest"


#: the ROS value of an empty list of numbers: rcl's YAML parser reads ``[]`` as "not set", so
#: an empty array would not come back from ``ros2 param dump`` through ``--params-file``
EMPTY_NUMBERS = (math.nan,)


def declared_value(value: Any, f: dataclasses.Field) -> Any:
    """The value to declare: typed like the field (an empty list of numbers as
    :data:`EMPTY_NUMBERS`)."""
    default = default_of(f)
    if isinstance(default, list) and default and isinstance(default[0], str):
        return [str(v) for v in value]
    if isinstance(default, list):
        return [float(v) for v in value] if value else list(EMPTY_NUMBERS)
    if isinstance(default, float):
        return float(value)
    return value


def ros_value(value: Any, f: dataclasses.Field) -> Any:
    """A parameter value as the model wants it (:data:`EMPTY_NUMBERS`, or an unset array, is [])."""
    if not isinstance(default_of(f), list):
        return value
    if value is None or (len(value) == 1 and isinstance(value[0], float) and math.isnan(value[0])):
        return []
    return list(value)


def override_parameters(texts: list[str]) -> list[Parameter]:
    """``section.key=value`` texts (``--set``) as typed ROS parameters.

    Raises
    ------
    ParameterError
        Malformed text, an unknown key, a command section or a value of the wrong type.
    """
    known = physics_fields()
    params = []
    for text in texts:
        path, value = parse_override(text)
        name = ".".join(path)
        if path[0] in COMMAND_SECTIONS:
            raise ParameterError(f"{name}: drive and load are commands: publish on cmd/drive and cmd/load")
        if name not in known:
            close = get_close_matches(name, known, n=1)
            raise ParameterError(f"unknown parameter {name}" + (f" (did you mean {close[0]}?)" if close else ""))
        default = default_of(known[name][1])
        if isinstance(default, float) and isinstance(value, (int, float)) and not isinstance(value, bool):
            value = float(value)
        params.append(Parameter(name, value=declared_value(value, known[name][1])))
    return params
