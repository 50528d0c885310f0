"""Counting XLA compilations: the tests that a second call with new values of the same
shapes compiles nothing (one listener for the whole session)."""

from __future__ import annotations

import contextlib

import jax

_EVENT = "/jax/core/compile/backend_compile_duration"
_COMPILES = []


def _on_event(event, duration_secs, **kw):
    if event == _EVENT:
        _COMPILES.append(event)


jax.monitoring.register_event_duration_secs_listener(_on_event)


@contextlib.contextmanager
def compiles():
    """``with compiles() as n: ...; n()``: the backend compilations inside the block."""
    start = len(_COMPILES)
    yield lambda: len(_COMPILES) - start


def assert_no_recompile(fn, first, second):
    """``fn(first)`` then ``fn(second)`` (new values, the same shapes): the second compiles
    nothing. Returns the second result."""
    fn(first)
    with compiles() as n:
        out = fn(second)
    assert n() == 0, f"{n()} compilation(s) on the second call"
    return out
