"""A small validator for nested YAML mappings that names every bad key.

A schema is a dict ``key -> Field`` (or a nested dict for a sub-mapping).
Unknown keys, missing required keys, wrong types and values outside their
range are reported as :class:`~mrm_common.errors.ConfigError` naming the
dotted key, so ``human.stiffness[1]: must be > 0, got -3`` is what a user reads.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from mrm_common.errors import ConfigError

_MISSING = object()


@dataclass(frozen=True)
class Field:
    """One scalar or list value.

    Attributes:
        kind: ``float``, ``int``, ``bool``, ``str``, ``floats`` (list of floats),
            ``map`` (free mapping, validated elsewhere) or ``any``.
        default: value used when the key is absent; ``_MISSING`` = required.
        low, high: inclusive numeric range (each list element for ``floats``).
        choices: allowed values for ``str``.
        length: required list length for ``floats`` (None = any, >= 1).
        nullable: ``None`` is allowed.
        doc: one line for the docs and error messages, with the unit.
        runtime: a node parameter that may change while the node runs (``ros2 param set``); the
            others are declared read-only (they take effect at start-up only).
    """

    kind: str
    default: Any = _MISSING
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    length: int | None = None
    nullable: bool = False
    doc: str = ""
    runtime: bool = False

    @property
    def required(self) -> bool:
        return self.default is _MISSING


Schema = Mapping[str, "Field | Schema"]


def _check_number(key: str, value: Any, f: Field, integer: bool, err: Callable[[str, str], ConfigError]) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise err(key, f"must be a {'integer' if integer else 'number'}, got {value!r}")
    if integer and not float(value).is_integer():
        raise err(key, f"must be an integer, got {value!r}")
    if not math.isfinite(value):
        raise err(key, f"must be finite, got {value!r}")
    if f.low is not None and value < f.low:
        raise err(key, f"must be >= {f.low}, got {value!r}" + (f" ({f.doc})" if f.doc else ""))
    if f.high is not None and value > f.high:
        raise err(key, f"must be <= {f.high}, got {value!r}" + (f" ({f.doc})" if f.doc else ""))
    return int(value) if integer else float(value)


def check_value(key: str, value: Any, f: Field, err: Callable[[str, str], ConfigError] = ConfigError) -> Any:
    """Validate and normalise one value against its field."""
    if value is None:
        if f.nullable:
            return None
        raise err(key, "must not be null")
    if f.kind == "float":
        return _check_number(key, value, f, False, err)
    if f.kind == "int":
        return _check_number(key, value, f, True, err)
    if f.kind == "bool":
        if not isinstance(value, bool):
            raise err(key, f"must be true or false, got {value!r}")
        return value
    if f.kind == "str":
        if not isinstance(value, str):
            raise err(key, f"must be a string, got {value!r}")
        if f.choices is not None and value not in f.choices:
            raise err(key, f"must be one of {', '.join(f.choices)}; got {value!r}")
        return value
    if f.kind == "floats":
        if not isinstance(value, (list, tuple)) or not value:
            raise err(key, f"must be a non-empty list of numbers, got {value!r}")
        if f.length is not None and len(value) != f.length:
            raise err(key, f"must have {f.length} elements, got {len(value)}")
        return [_check_number(f"{key}[{i}]", v, f, False, err) for i, v in enumerate(value)]
    if f.kind == "map":
        if not isinstance(value, Mapping):
            raise err(key, f"must be a mapping, got {value!r}")
        return dict(value)
    return value


def validate(data: Any, schema: Schema, prefix: str = "", err: Callable[[str, str], ConfigError] = ConfigError) -> dict[str, Any]:
    """Validate ``data`` against ``schema``; return a new dict with defaults filled in.

    Raises:
        ConfigError (or the ``err`` subclass): naming the first bad key.
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise err(prefix.rstrip("."), f"must be a mapping, got {type(data).__name__}")
    unknown = [k for k in data if k not in schema]
    if unknown:
        known = ", ".join(sorted(schema))
        raise err(prefix + str(unknown[0]), f"unknown key (allowed here: {known})")
    out: dict[str, Any] = {}
    for key, spec in schema.items():
        path = prefix + key
        if isinstance(spec, Mapping):
            out[key] = validate(data.get(key), spec, path + ".", err)
            continue
        if key not in data:
            if spec.required:
                raise err(path, "is required" + (f" ({spec.doc})" if spec.doc else ""))
            out[key] = spec.default
            continue
        out[key] = check_value(path, data[key], spec, err)
    return out
