"""Frozen dataclasses with array fields compare by value (`piezostage._frozen`).

Independent truth: equality is checked against a field-by-field comparison written here with
``np.array_equal``; every frozen dataclass in the package is found by walking its modules, so a
new one that holds arrays and uses a plain ``@dataclass(frozen=True)`` fails the last test.
"""

from __future__ import annotations

import dataclasses
import importlib
import pkgutil

import numpy as np
import pytest

import piezostage
from piezostage._frozen import frozen, values_equal
from piezostage.control import low_pass, notch


@frozen
class _Holder:
    name: str
    values: np.ndarray
    parts: tuple = ()


def test_arrays_compare_by_value_not_identity():
    a = _Holder("x", np.array([1.0, 2.0]), (np.zeros(2),))
    b = _Holder("x", np.array([1.0, 2.0]), (np.zeros(2),))
    assert a == b and not (a != b)
    assert hash(a) == hash(b)  # equal objects, equal hashes
    assert a != _Holder("x", np.array([1.0, 2.5]), (np.zeros(2),))
    assert a != _Holder("x", np.array([1.0, 2.0, 3.0]), (np.zeros(2),))  # shape
    assert a != _Holder("y", np.array([1.0, 2.0]), (np.zeros(2),))
    assert a != _Holder("x", np.array([1.0, 2.0]), (np.ones(2),))  # inside a tuple
    assert a != "x"


def test_nan_equals_nan_in_arrays_and_the_object_stays_frozen():
    a = _Holder("x", np.array([np.nan, 1.0]))
    assert a == _Holder("x", np.array([np.nan, 1.0]))
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.name = "y"  # type: ignore[misc]
    assert dataclasses.replace(a, name="y").name == "y"


def test_nan_float_fields_compare_equal_and_hash_alike():
    import pickle

    a = _Holder("x", np.zeros(1), (float("nan"),))
    b = pickle.loads(pickle.dumps(a))  # another NaN object
    assert a == b and hash(a) == hash(b)
    assert a != _Holder("x", np.zeros(1), (1.0,))


def test_designed_filters_compare():
    # the case that raised: two designs of the same notch / low-pass
    assert notch(600.0) == notch(600.0)
    assert notch(600.0) != notch(610.0)
    assert low_pass(45.0) == low_pass(45.0)
    assert low_pass(45.0) != low_pass(45.0, order=1)


def test_values_equal_matches_a_field_by_field_comparison():
    rng = np.random.default_rng(0)
    for _ in range(50):
        x = rng.integers(0, 3, size=rng.integers(1, 4)).astype(float)
        y = rng.integers(0, 3, size=x.size).astype(float)
        assert values_equal(x, y) == bool(np.array_equal(x, y))
        assert values_equal((x, 1), (y, 1)) == bool(np.array_equal(x, y))
        assert values_equal({"a": x}, {"a": y}) == bool(np.array_equal(x, y))
    assert not values_equal(np.zeros(2), [0.0, 0.0])  # an array is not a list
    assert not values_equal((1,), [1])


def _package_dataclasses():
    for info in pkgutil.walk_packages(piezostage.__path__, "piezostage."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for obj in vars(module).values():
            if (isinstance(obj, type) and dataclasses.is_dataclass(obj)
                    and obj.__module__ == info.name):
                yield obj


def test_every_frozen_dataclass_uses_the_array_aware_equality():
    plain = sorted(f"{c.__module__}.{c.__qualname__}" for c in _package_dataclasses()
                   if c.__dataclass_params__.frozen and c.__dataclass_params__.eq)
    assert plain == [], f"use piezostage._frozen.frozen instead of @dataclass(frozen=True): {plain}"


def test_deferred_replace_computes_no_deferred_field():
    # DeferredArray.replace is dataclasses.replace that passes a deferred field on as it is
    # held: the function not called, the other fields and the changes as replace gives them
    import dataclasses

    import numpy as np

    from piezostage._frozen import DeferredArray, frozen

    calls = []

    @frozen
    class Run:
        t: np.ndarray = DeferredArray()
        y: np.ndarray
        name: str = "a"

    run = Run(t=lambda: calls.append(1) or np.arange(3.0), y=np.ones(3))
    other = DeferredArray.replace(run, name="b")
    assert calls == [] and other.name == "b" and other.y is run.y
    assert DeferredArray.stored(other, "t") is DeferredArray.stored(run, "t")
    np.testing.assert_array_equal(other.t, [0.0, 1.0, 2.0])
    assert calls == [1]
    assert other == dataclasses.replace(run, name="b")  # reads t: a second call
