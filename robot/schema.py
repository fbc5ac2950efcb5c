"""The conventions of every configuration section (the code's dataclasses are the configuration's schema).

A section is a frozen dataclass validated by pydantic on construction, from Python or from the composed
YAML (``pipeline.study.config``): an unknown field is an error, and every number carries its physical
range and unit in its type (``number(...)``), so a bad value is named with its path and range before
anything is simulated.  ``schema_defaults`` writes a section's defaults out (``conf/schema.yaml`` is
generated from them, ``./run params``).
"""

from __future__ import annotations

import dataclasses
import types
import typing
from typing import Annotated, Any

from pydantic import BeforeValidator, ConfigDict, Field, TypeAdapter, ValidationError
from pydantic.dataclasses import dataclass as _pydantic_dataclass

SCHEMA = ConfigDict(extra="forbid", arbitrary_types_allowed=False)


class ConfigError(ValueError):
    """A configuration value that is unknown, of the wrong type or out of range."""


def section(cls=None, /):
    """Class decorator: a frozen, validated configuration dataclass (unknown fields are errors)."""

    def wrap(c):
        return _pydantic_dataclass(frozen=True, config=SCHEMA)(c)

    return wrap if cls is None else wrap(cls)


def _not_bool(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError("must be a number, not true/false")
    return value


def number(
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    unit: str = "",
):
    """A finite float within the given bounds (unit for messages and the schema)."""
    return Annotated[
        float,
        BeforeValidator(_not_bool),
        Field(gt=gt, ge=ge, lt=lt, le=le, allow_inf_nan=False, json_schema_extra={"unit": unit}),
    ]


def integer(*, ge: int | None = None, le: int | None = None, unit: str = ""):
    """An integer within the given bounds."""
    return Annotated[
        int, BeforeValidator(_not_bool), Field(ge=ge, le=le, strict=True, json_schema_extra={"unit": unit})
    ]


#: common quantities
Positive = number(gt=0.0)
NonNegative = number(ge=0.0)
Fraction = number(gt=0.0, lt=1.0)
Gain = number(ge=0.0)


def schema_defaults(cls: type) -> dict:
    """The defaults of configuration dataclass ``cls`` as plain YAML-able data (tuples as lists)."""
    return plain(dataclasses.asdict(cls()))


def plain(obj: Any) -> Any:
    """Nested dicts, lists, floats, ints, strings, bools, None (numpy scalars and tuples converted)."""
    if isinstance(obj, dict):
        return {k: plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if hasattr(obj, "item") and callable(obj.item):  # numpy scalars
        return obj.item()
    return obj


# --- messages: a pydantic ValidationError as the parameter's path, range and value ---------------


def _field_of(cls: Any, loc: tuple) -> tuple[Any, Any]:
    """(the dataclass field's declared type, its pydantic FieldInfo) at ``loc`` below ``cls``."""
    hint, info = cls, None
    for key in loc:
        hint = _strip_optional(hint)
        if dataclasses.is_dataclass(hint) and isinstance(key, str):
            fields = {f.name: f for f in dataclasses.fields(hint)}
            if key not in fields:
                return None, None
            hints = typing.get_type_hints(hint, include_extras=True)
            hint, info = hints[key], None
        elif typing.get_origin(_strip_optional(hint)) is tuple and isinstance(key, int):
            args = typing.get_args(_strip_optional(hint))
            hint = args[0] if len(args) == 2 and args[1] is Ellipsis else (args[key] if key < len(args) else None)
        else:
            return hint, info
        hint, info = _annotated(hint)
    return hint, info


def _strip_optional(hint: Any) -> Any:
    """``X`` of ``X | None``."""
    args = typing.get_args(hint)
    if typing.get_origin(hint) in (typing.Union, types.UnionType) and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        return rest[0] if len(rest) == 1 else hint
    return hint


def _annotated(hint: Any) -> tuple[Any, Any]:
    hint = _strip_optional(hint)
    if typing.get_origin(hint) is typing.Annotated:
        base, *meta = typing.get_args(hint)
        info = next((m for m in meta if hasattr(m, "metadata") and hasattr(m, "json_schema_extra")), None)
        return base, info
    return hint, None


def _range(info: Any) -> str:
    """'in (0, 1)', '>= 0 N m', ... from a FieldInfo's bounds and unit."""
    if info is None:
        return ""
    bounds = {}
    for m in info.metadata:
        for k in ("gt", "ge", "lt", "le"):
            v = getattr(m, k, None)
            if v is not None:
                bounds[k] = v
    unit = (info.json_schema_extra or {}).get("unit", "") if isinstance(info.json_schema_extra, dict) else ""
    unit = f" {unit}" if unit else ""
    low = ("(", bounds["gt"]) if "gt" in bounds else (("[", bounds["ge"]) if "ge" in bounds else None)
    high = (")", bounds["lt"]) if "lt" in bounds else (("]", bounds["le"]) if "le" in bounds else None)
    if low and high:
        return f"in {low[0]}{low[1]:g}, {high[1]:g}{high[0]}{unit}"
    if low:
        return f"{'>' if low[0] == '(' else '>='} {low[1]:g}{unit}"
    if high:
        return f"{'<' if high[0] == ')' else '<='} {high[1]:g}{unit}"
    return ""


def describe(err: ValidationError, cls: Any, prefix: str = "") -> str:
    """One line per problem of a pydantic ``ValidationError`` against dataclass ``cls``: the full path of
    the parameter, what it must be, what was given."""
    lines = []
    for e in err.errors():
        loc = tuple(k for k in e["loc"] if not (isinstance(k, str) and k.startswith("function-")))
        path = prefix + ".".join(f"[{k}]" if isinstance(k, int) else str(k) for k in loc).replace(".[", "[")
        given = e.get("input")
        kind = e["type"]
        if kind in ("unexpected_keyword_argument", "extra_forbidden"):
            parent, _ = _field_of(cls, loc[:-1])
            parent = _strip_optional(parent)
            names = ", ".join(f.name for f in dataclasses.fields(parent)) if dataclasses.is_dataclass(parent) else ""
            where = ".".join(str(k) for k in loc[:-1]) or "the configuration"
            lines.append(f"unknown parameter {path}; {where} has: {names}")
            continue
        if kind == "missing":
            lines.append(f"{path} is missing")
            continue
        _, info = _field_of(cls, loc)
        allowed = _range(info)
        if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal", "finite_number"):
            lines.append(f"{path} must be {allowed or e['msg'].lower()}, got {given!r}")
        elif kind in ("float_parsing", "float_type", "int_type", "int_parsing", "int_from_float"):
            what = "an integer" if kind.startswith("int") else "a number"
            lines.append(f"{path} must be {what}{' ' + allowed if allowed else ''}, got {given!r}")
        elif kind == "literal_error":
            lines.append(f"{path} must be one of {e['ctx']['expected']}, got {given!r}")
        elif kind == "value_error":
            msg = str(e.get("ctx", {}).get("error", e["msg"]))
            if not path:
                lines.append(msg)
            elif msg.startswith("must"):
                lines.append(f"{path} {msg}, got {given!r}")
            else:
                lines.append(f"{path}: {msg}")
        else:
            lines.append(f"{path}: {e['msg']}, got {given!r}")
    return "; ".join(dict.fromkeys(lines))


def validate(cls: type, data: Any, prefix: str = "") -> Any:
    """``cls`` (a configuration dataclass) from plain ``data``; a ``ConfigError`` naming every bad value."""
    try:
        return TypeAdapter(cls).validate_python(data)
    except ValidationError as err:
        raise ConfigError(describe(err, cls, prefix)) from None
