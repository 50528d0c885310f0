"""The fixed-step one-step maps of a linear system Y' = G(t) Y, by name."""

from __future__ import annotations

from ..errors import InputError
from .magnus import magnus4_map
from .rk4 import rk4_map

__all__ = ["METHODS", "step_map"]

#: The fourth-order one-step maps: classical RK4, and Magnus-4 (an expm a step).
METHODS = ("rk4", "magnus4")


def step_map(method: str):
    """The map (gen, t, h) -> M with Y(t + h) = M Y(t) for ``method`` in METHODS;
    InputError naming ``method`` otherwise."""
    if method not in METHODS:
        raise InputError("method", method, f"one of {METHODS}")
    return rk4_map if method == "rk4" else magnus4_map
