"""Node parameters declared from :class:`mrm_common.schema.Field` dicts.

Each field becomes a ROS parameter with a ``ParameterDescriptor``: the description (with
unit and allowed range) and a ``FloatingPointRange`` / ``IntegerRange`` for numbers, so
``ros2 param describe`` shows them and out-of-range ``ros2 param set`` is refused. A field is
``read_only`` unless it is marked ``runtime`` (then :func:`apply_at_runtime` validates a new value
and applies it while the node runs; a refused value leaves the old one). Values
from ``--params-file`` / ``-p`` are then validated again with the schema; a bad value raises
:class:`~mrm_common.errors.ParameterError` naming the parameter and the allowed range, which
:func:`mrm_common.ros.node.run_node` turns into one clear line and exit code 2.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

from mrm_common.errors import ParameterError
from mrm_common.schema import Field, check_value

_INT_MAX = 2**63 - 1
_TYPES = {"float": Parameter.Type.DOUBLE, "int": Parameter.Type.INTEGER, "bool": Parameter.Type.BOOL,
          "str": Parameter.Type.STRING, "floats": Parameter.Type.DOUBLE_ARRAY}


def allowed_text(f: Field) -> str:
    """Human-readable allowed values of a field: ``[0, 100]``, ``one of a, b``, ``true/false``."""
    if f.kind in ("float", "int", "floats"):
        lo = "-inf" if f.low is None else f"{f.low:g}"
        hi = "inf" if f.high is None else f"{f.high:g}"
        each = "each in " if f.kind == "floats" else ""
        return f"{each}[{lo}, {hi}]"
    if f.kind == "str":
        return "one of " + ", ".join(repr(c) for c in f.choices) if f.choices else "any string"
    return "true or false" if f.kind == "bool" else f.kind


def descriptor(name: str, f: Field) -> ParameterDescriptor:
    """The ParameterDescriptor of one field (description + range)."""
    when = "changeable at run time" if f.runtime else "read-only: set at start-up"
    d = ParameterDescriptor(name=name, type=_TYPES[f.kind].value, read_only=not f.runtime,
                            description=f"{f.doc or name} (allowed: {allowed_text(f)}; {when})")
    if f.kind == "float":
        d.floating_point_range = [FloatingPointRange(from_value=float(-sys.float_info.max if f.low is None else f.low),
                                                     to_value=float(sys.float_info.max if f.high is None else f.high),
                                                     step=0.0)]
    elif f.kind == "int":
        d.integer_range = [IntegerRange(from_value=int(-_INT_MAX if f.low is None else f.low),
                                        to_value=int(_INT_MAX if f.high is None else f.high), step=1)]
    if f.kind == "floats" and f.length:
        d.additional_constraints = f"exactly {f.length} elements"
    return d


def declare_fields(node, fields: Mapping[str, Field], prefix: str = "",
                   defaults: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Declare every field as parameter ``prefix + key`` and return the validated values.

    Args:
        node: the rclpy node.
        fields: ``key -> Field`` (kinds ``map``/``any`` are skipped: not ROS parameters).
        prefix: e.g. ``"controller."`` for a controller's ``PARAMS``.
        defaults: values replacing the fields' defaults (e.g. from the scenario).

    Raises:
        ParameterError: a value of the wrong type or outside its range, naming the parameter.
    """
    out: dict[str, Any] = {}
    for key, f in fields.items():
        if f.kind not in _TYPES:
            continue
        name = prefix + key
        default = (defaults or {}).get(key, None if f.required else f.default)
        desc = descriptor(name, f)
        try:
            if default is None:
                param = node.declare_parameter(name, _TYPES[f.kind], desc)
            else:
                if f.kind == "float":
                    default = float(default)
                elif f.kind == "floats":
                    default = [float(x) for x in default]
                param = node.declare_parameter(name, default, desc)
        except InvalidParameterValueException as exc:
            raise ParameterError(name, f"must be {allowed_text(f)} ({f.doc}); {exc}") from None
        except (InvalidParameterTypeException, TypeError) as exc:
            raise ParameterError(name, f"must be a {f.kind} {allowed_text(f)}; {exc}") from None
        value = param.value
        if value is None:
            if f.required:
                raise ParameterError(name, f"is required ({f.doc}; allowed: {allowed_text(f)})")
            out[key] = None
            continue
        if f.kind == "floats":
            value = list(value)
        out[key] = check_value(name, value, f, err=_err(f))
    return out


def _err(f: Field):
    def make(key: str, msg: str) -> ParameterError:
        return ParameterError(key, f"{msg}; allowed: {allowed_text(f)}")
    return make


def apply_at_runtime(node, fields: Mapping[str, Field], values: dict[str, Any], prefix: str = "") -> list[str]:
    """Apply ``ros2 param set`` of the ``runtime`` fields to ``values`` (the dict the node reads).

    A new value is checked like a start-up value (type, range); a bad one is refused with the
    reason, the old value stays. Read-only fields never get here (rclpy refuses them).

    Returns:
        the names of the run-time parameters.
    """
    runtime = {prefix + k: (k, f) for k, f in fields.items() if f.runtime and f.kind in _TYPES}

    def on_set(params: list[Parameter]) -> SetParametersResult:
        updates = {}
        for prm in params:
            if prm.name not in runtime:
                continue
            key, f = runtime[prm.name]
            value = list(prm.value) if f.kind == "floats" and prm.value is not None else prm.value
            try:
                updates[key] = check_value(prm.name, value, f, err=_err(f))
            except ParameterError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        values.update(updates)
        for key, value in updates.items():
            node.get_logger().info(f"parameter {prefix + key} = {value!r} (applied at run time)")
        return SetParametersResult(successful=True)

    if runtime:
        node.add_on_set_parameters_callback(on_set)
    return sorted(runtime)
