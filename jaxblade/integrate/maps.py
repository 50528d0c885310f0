"""The fixed-step one-step maps of a linear system Y' = G(t) Y, by name."""

from __future__ import annotations

from ..errors import InputError
from .magnus import GAUSS_POINTS, magnus4_map, magnus4_map_of_stages
from .rk4 import RK4_STAGES, rk4_map, rk4_map_of_stages

__all__ = ["METHODS", "STAGES", "step_map", "stage_map", "per_stage"]

#: The fourth-order one-step maps: classical RK4, and Magnus-4 (an expm a step).
METHODS = ("rk4", "magnus4")


def step_map(method: str):
    """The map (gen, t, h) -> M with Y(t + h) = M Y(t) for ``method`` in METHODS;
    InputError naming ``method`` otherwise."""
    if method not in METHODS:
        raise InputError("method", method, f"one of {METHODS}")
    return rk4_map if method == "rk4" else magnus4_map


#: Where each method evaluates G in a step, as fractions of the step.
STAGES = {"rk4": RK4_STAGES, "magnus4": GAUSS_POINTS}


def stage_map(method: str):
    """The map (G, h) -> M of ``method`` from G at its ``STAGES[method]`` of the step
    (G: (n_stages, m, m)): the same step map as :func:`step_map`, from matrices
    evaluated beforehand (e.g. vectorized over all the steps of a period)."""
    if method not in METHODS:
        raise InputError("method", method, f"one of {METHODS}")
    return rk4_map_of_stages if method == "rk4" else magnus4_map_of_stages


def per_stage(X, method: str = "rk4"):
    """A table X (n_t, ...) at ``periodic.steady.stage_times`` as one array (n_steps, ...) per stage
    of the step (a tuple, ``integrate.maps.STAGES``' order)."""
    if method == "rk4":
        return X[:-1:2], X[1::2], X[2::2]
    return X[0::2], X[1::2]
