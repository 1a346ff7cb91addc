"""Plug-in declarations: one typed dataclass per law, vehicle and curve is the single source.

A plug-in's parameters are dataclass fields declared with :func:`param`, which records the
unit, the admissible range and whether the field belongs to the scenario schema. Everything else
is derived from that one declaration:

* the scenario schema (``[guidance]``, ``[vehicle]``, ``[curve]`` sections, see
  :mod:`glass_guidance.io.scenario`) and its defaults,
* the fields a sweep may vary (``vehicle.k_chi``, ...),
* the checks the dataclass runs on construction (:func:`check_params`),
* the units printed in tables.

A plug-in registers itself with one line, the decorator of its class::

    @LAWS.register
    @dataclass(frozen=True)
    class MyLaw(GuidanceLaw):
        name: ClassVar[str] = "my-law"
        k: float = param(0.1, unit="1/m", gt=0, doc="gain")

and is found by name from then on (``LAWS["my-law"]``); no code outside the plug-in's own file
names its class.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import typing
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np

__all__ = ["Param", "ParamField", "param", "param_fields", "check_params", "Registry"]


@dataclass(frozen=True)
class Param:
    """What one plug-in parameter means and admits.

    Attributes
    ----------
    unit : str
        SI unit for tables and docs (``""`` dimensionless).
    doc : str
        One-line description.
    gt, ge, lt, le : float, optional
        Bounds (strictly greater than, greater or equal, ...).
    nonzero : bool
        The value must not be 0.
    allow_inf : bool
        ``+inf`` is admissible (e.g. "no limit").
    choices : tuple, optional
        Admissible values of a string field.
    length : int, optional
        Number of components of a vector field (a tuple of floats).
    required : bool
        A scenario file must give the field (the dataclass default serves the Python API only).
    scenario : bool
        The field is part of the scenario schema (and so sweepable). Fields that only the
        Python API sets (or that a scenario supplies another way) say False.
    scenario_deg : bool
        The field is an angle in radians that scenario files give in degrees, as
        ``<name>_deg``.
    """

    unit: str = ""
    doc: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    nonzero: bool = False
    allow_inf: bool = False
    choices: tuple[Any, ...] | None = None
    length: int | None = None
    required: bool = False
    scenario: bool = True
    scenario_deg: bool = False

    def describe_range(self) -> str:
        """The admissible range in words (``"> 0"``, ``"one of 'a', 'b'"``, ...)."""
        parts = []
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        for op, v in ((">", self.gt), (">=", self.ge), ("<", self.lt), ("<=", self.le)):
            if v is not None:
                parts.append(f"{op} {v:g}")
        if self.nonzero:
            parts.append("non-zero")
        return " and ".join(parts)

    def check(self, name: str, value: Any, typ: Any = float) -> Any:
        """Return ``value`` normalised (tuple for vectors) or raise naming the parameter.

        ``typ`` is the field's annotation (``float``, ``bool``, ``str``, ``X | None``,
        ``tuple[float, ...]``): a value of the wrong kind is a ``TypeError``, one out of range a
        ``ValueError``.
        """
        args = typing.get_args(typ)
        optional = type(None) in args
        base = next((a for a in args if a is not type(None)), typ) if args else typ
        if value is None:
            if optional:
                return None
            raise TypeError(f"{name} must be given (got None)")
        if self.choices is not None:
            if value not in self.choices:
                raise ValueError(f"{name} must be {self.describe_range()}, got {value!r}")
            return value
        if base is bool:
            if not isinstance(value, bool | np.bool_):
                raise TypeError(f"{name} must be true or false, got {value!r}")
            return bool(value)
        if base is str:
            if not isinstance(value, str):
                raise TypeError(f"{name} must be a string, got {value!r}")
            return value
        if self.length is not None:
            try:
                vals = tuple(_number(name, v) for v in value)
            except TypeError:
                raise TypeError(f"{name} must be {self.length} numbers, got {value!r}") from None
            if len(vals) != self.length or not all(math.isfinite(v) for v in vals):
                raise ValueError(f"{name} must be {self.length} finite numbers, got {value!r}")
            if any(self._out_of_range(v) for v in vals):
                raise ValueError(f"{name} must be {self.length} numbers, each "
                                 f"{self.describe_range()}, got {value!r}")
            return vals
        v = _number(name, value)
        if math.isnan(v) or (math.isinf(v) and not (self.allow_inf and v > 0)):
            raise ValueError(f"{name} must be a finite number, got {value!r}")
        if self._out_of_range(v):
            raise ValueError(f"{name} must be a finite number {self.describe_range()}, "
                             f"got {value!r}")
        return value

    def _out_of_range(self, v: float) -> bool:
        return ((self.gt is not None and not v > self.gt)
                or (self.ge is not None and not v >= self.ge)
                or (self.lt is not None and not v < self.lt)
                or (self.le is not None and not v <= self.le)
                or (self.nonzero and v == 0.0))


def _number(name: str, value: Any) -> float:
    """``value`` as a float; strings, booleans and non-numbers are a ``TypeError``."""
    if isinstance(value, str | bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a number, got {value!r}")
    return float(value)


def param(default: Any, **meta: Any) -> Any:
    """A dataclass field with its :class:`Param` declaration (keywords of :class:`Param`)."""
    info = Param(**meta)
    if isinstance(default, list | tuple):
        return dataclasses.field(default=tuple(default), metadata={"glass": info})
    return dataclasses.field(default=default, metadata={"glass": info})


@dataclass(frozen=True)
class ParamField:
    """A declared parameter of a plug-in class: name, resolved type, default, declaration."""

    name: str
    type: Any
    default: Any
    info: Param


_FIELDS: dict[Any, tuple[ParamField, ...]] = {}


def param_fields(cls: Any) -> tuple[ParamField, ...]:
    """Declared parameters of dataclass ``cls`` (fields made with :func:`param`), in order
    (computed once per class)."""
    if cls in _FIELDS:
        return _FIELDS[cls]
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        info = f.metadata.get("glass")
        if info is not None:
            out.append(ParamField(f.name, hints[f.name], f.default, info))
    _FIELDS[cls] = tuple(out)
    return _FIELDS[cls]


def check_params(obj: Any) -> None:
    """Check every declared parameter of dataclass instance ``obj`` (``ValueError`` naming it).

    Vector fields are normalised to tuples of floats in place (frozen dataclasses too).
    """
    for pf in param_fields(type(obj)):
        value = pf.info.check(pf.name, getattr(obj, pf.name), pf.type)
        if value is not getattr(obj, pf.name):
            object.__setattr__(obj, pf.name, value)


T = TypeVar("T")


class Registry(Generic[T]):
    """Plug-in classes by name (each class has a ``name`` class attribute).

    Parameters
    ----------
    kind : str
        What is registered (``"law"``, ``"vehicle model"``, ``"curve type"``), for messages.
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._classes: dict[str, type[T]] = {}

    def register(self, cls: type[T]) -> type[T]:
        """Register ``cls`` under ``cls.name`` (use as a class decorator)."""
        name = getattr(cls, "name", None)
        if not isinstance(name, str) or not name:
            raise TypeError(f"{cls.__name__} needs a class attribute 'name' to be registered")
        if name in self._classes and self._classes[name] is not cls:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._classes[name] = cls
        return cls

    def __getitem__(self, name: str) -> type[T]:
        if name not in self._classes:
            raise ValueError(f"unknown {self.kind} {name!r} (expected one of "
                             f"{', '.join(self._classes)})")
        return self._classes[name]

    def __contains__(self, name: object) -> bool:
        return name in self._classes

    def __iter__(self) -> Iterator[str]:
        return iter(self._classes)

    def __len__(self) -> int:
        return len(self._classes)

    def names(self) -> list[str]:
        """Registered names, in registration order."""
        return list(self._classes)

    def items(self) -> list[tuple[str, type[T]]]:
        """(name, class) pairs in registration order."""
        return list(self._classes.items())
