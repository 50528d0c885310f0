"""jaxblade.compiled: one compiled program per (function, static options, argument
shapes); the digest of host-side values that keys the by-value checks; by_value itself.
(The exported programs on disk: tests/test_disk_cache.py.)"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade import compiled
from jaxblade.api import default_case

from .compiles import compiles


def _scaled(x, *, k):
    return k * jnp.sin(x)


def test_jitted_is_one_program_per_function_and_options():
    assert compiled.jitted(_scaled, k=2.0) is compiled.jitted(_scaled, k=2.0)
    assert compiled.jitted(_scaled, k=2.0) is not compiled.jitted(_scaled, k=3.0)
    f = compiled.jitted(_scaled, k=2.0)
    x3, y3, x4 = jnp.asarray(np.arange(3.0)), jnp.asarray(np.arange(3.0) + 1.0), jnp.asarray(np.arange(4.0))
    with compiles() as n:
        a = f(x3)
        b = f(y3)  # new values, the same shape: no compile
        first = n()
        f(x4)  # a new shape: one more
    assert first == 1 and n() == 2
    np.testing.assert_array_equal(np.asarray(a), 2.0 * np.sin(np.arange(3.0)))
    np.testing.assert_array_equal(np.asarray(b), 2.0 * np.sin(np.arange(3.0) + 1.0))


def test_fingerprint_follows_the_contents_not_the_object():
    a = {"x": np.arange(3.0), "n": 2, "s": ["a", (1.5, None)]}
    b = {"s": ["a", (1.5, None)], "n": 2, "x": np.arange(3.0)}
    assert compiled.fingerprint(a) == compiled.fingerprint(b)
    for changed in ({**a, "x": np.arange(3.0) + 1e-15}, {**a, "x": np.arange(3, dtype=np.int64)},
                    {**a, "n": 3}, {**a, "s": ["a", [1.5, None]]}):
        assert compiled.fingerprint(changed) != compiled.fingerprint(a)
    with pytest.raises(TypeError):
        compiled.fingerprint(object())


def test_by_value_computes_once_per_value_and_returns_copies():
    """compiled.by_value (the warm variance's p-k verdict and truncation check): equal values
    (a new but equal Case) reuse the first result, a changed leaf computes again, the
    caller gets a copy, an exception is not kept, a traced call runs the function."""
    calls = []

    def f(case, scale=1.0):
        calls.append(1)
        if scale < 0:
            raise ValueError("negative")
        return dict(u=float(case.flow.u0) * scale, grid=[1.0, 2.0])

    g = compiled.by_value(f)
    a = default_case(n_flap=1, n_torsion=1)
    r1 = g(a)
    r1["grid"].append(3.0)  # the caller's copy only
    r2 = g(dataclasses.replace(a, flow=dataclasses.replace(a.flow, u0=float(a.flow.u0))))
    assert len(calls) == 1 and r2 == dict(u=float(a.flow.u0), grid=[1.0, 2.0])
    g(a, scale=2.0)
    g(dataclasses.replace(a, flow=dataclasses.replace(a.flow, u0=float(a.flow.u0) + 1e-12)))
    assert len(calls) == 3
    for _ in range(2):
        with pytest.raises(ValueError):
            g(a, scale=-1.0)
    assert len(calls) == 5
    h = compiled.by_value(lambda x: jnp.sin(x))
    np.testing.assert_array_equal(jax.grad(h)(0.3), np.cos(0.3))
