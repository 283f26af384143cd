"""Frozen dataclasses whose fields may hold numpy arrays, with value equality that works.

A plain ``@dataclass(frozen=True)`` compares its fields as a tuple, so two objects holding
arrays raise "the truth value of an array ... is ambiguous" on ``==``. :func:`frozen` makes
the same immutable dataclass with an ``__eq__`` that compares arrays by shape and value
(``NaN`` equal to ``NaN``, in arrays and in float fields), recursing into tuples,
lists, dicts and nested dataclasses, and a ``__hash__`` consistent with it.
:class:`DeferredArray` is a field of such a class computed on first access.
"""

from __future__ import annotations

import dataclasses
import sys
from typing import Any, TypeVar

__all__ = ["DeferredArray", "frozen", "values_equal"]

T = TypeVar("T", bound=type)


def values_equal(a: Any, b: Any) -> bool:
    """Tell whether two field values are equal, arrays compared by shape and value."""
    if a is b:
        return True
    np = sys.modules.get("numpy")  # not imported: no value is an array (`--help` stays light)
    if np is not None and (isinstance(a, np.ndarray) or isinstance(b, np.ndarray)):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            return False
        if a.shape != b.shape:
            return False
        try:
            return bool(np.array_equal(a, b, equal_nan=True))
        except TypeError:  # equal_nan is refused for non-numeric dtypes
            return bool(np.array_equal(a, b))
    if isinstance(a, (tuple, list)):
        return (type(a) is type(b) and len(a) == len(b)
                and all(values_equal(x, y) for x, y in zip(a, b, strict=True)))
    if isinstance(a, dict):
        return (isinstance(b, dict) and a.keys() == b.keys()
                and all(values_equal(a[k], b[k]) for k in a))
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True  # NaN equals NaN, as in arrays (a sine's overshoot is NaN)
    return bool(a == b)


def _hash_key(value: Any) -> Any:
    # arrays by shape only: equal arrays (0.0 and -0.0, NaN payloads) may differ in bytes
    np = sys.modules.get("numpy")
    if np is not None and isinstance(value, np.ndarray):
        return ("ndarray", value.shape)
    if isinstance(value, (tuple, list)):
        return (type(value).__name__, tuple(_hash_key(v) for v in value))
    if isinstance(value, dict):
        return ("dict", tuple(sorted((str(k), _hash_key(v)) for k, v in value.items())))
    if isinstance(value, float) and value != value:
        return "nan"  # hash(nan) is by identity: equal NaNs must hash alike
    return value


def _eq(self: Any, other: Any) -> bool:
    if other.__class__ is not self.__class__:
        return NotImplemented
    return all(values_equal(getattr(self, f.name), getattr(other, f.name))
               for f in dataclasses.fields(self) if f.compare)


def _hash(self: Any) -> int:
    return hash((self.__class__.__qualname__,
                 *(_hash_key(getattr(self, f.name)) for f in dataclasses.fields(self)
                   if f.compare)))


def frozen(cls: T) -> T:
    """Make ``cls`` a frozen dataclass whose ``==`` compares array fields by value.

    Use in place of ``@dataclass(frozen=True)`` on classes with array fields (or fields
    holding such objects). Everything else (``replace``, ``fields``, pickling, the repr) is
    the plain frozen dataclass's.
    """
    cls = dataclasses.dataclass(frozen=True, eq=False)(cls)
    cls.__eq__ = _eq  # type: ignore[method-assign]
    cls.__hash__ = _hash  # type: ignore[method-assign]
    return cls


class DeferredArray:
    """A dataclass field holding an array, or a function computing it on first access.

    For arrays that are cheap to describe and dear to fill (a run's ``u_ff`` in series, a time
    axis nobody reads): the dataclass's ``__init__`` stores the value through :meth:`__set__`;
    reading the attribute calls a stored function once and keeps its result, so the field
    reads as a plain ndarray.
    """

    def __set_name__(self, owner, name: str) -> None:
        self._key = "_deferred_" + name

    def __get__(self, obj, objtype=None):
        if obj is None:
            raise AttributeError(self._key)  # no default value for the dataclass field
        value = obj.__dict__[self._key]
        if callable(value):
            value = value()
            obj.__dict__[self._key] = value
        return value

    def __set__(self, obj, value) -> None:
        obj.__dict__[self._key] = value

    @staticmethod
    def stored(obj, name: str):
        """Give what ``obj.name`` holds, the array or the function, without computing it."""
        return obj.__dict__["_deferred_" + name]

    @staticmethod
    def replace(obj, **changes):
        """Give ``dataclasses.replace(obj, **changes)`` with no deferred field computed.

        ``dataclasses.replace`` reads every field, so it would compute them; here a deferred
        field not in ``changes`` passes on what it holds (:meth:`stored`).
        """
        def deferred(name: str) -> bool:
            return any(isinstance(c.__dict__.get(name), DeferredArray) for c in type(obj).__mro__)

        values = {f.name: DeferredArray.stored(obj, f.name) if deferred(f.name)
                  else getattr(obj, f.name) for f in dataclasses.fields(obj)
                  if f.init and f.name not in changes}
        return type(obj)(**values, **changes)
