"""Fourth-order Magnus expansion with two Gauss-Legendre points: the exponent of one
step of Y' = G(t) Y (written once) and its step map expm(Omega)."""

from __future__ import annotations

import math

import jax
from .. import jax_config  # noqa: F401  (float64 before any of our computations)

__all__ = ["GAUSS_POINTS", "MAX_SQUARINGS", "magnus4_exponent", "magnus4_map", "magnus4_map_of_stages", "step_expm"]


#: The two Gauss-Legendre points of a step, as fractions of it.
GAUSS_POINTS = (0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0)


def magnus4_exponent(G1, G2, h):
    """Omega = h/2 (G1 + G2) + sqrt(3)/12 h^2 [G2, G1] of one step of length h, from
    G at the step's two Gauss points (``GAUSS_POINTS``)."""
    return 0.5 * h * (G1 + G2) + (math.sqrt(3.0) / 12.0) * h**2 * (G2 @ G1 - G1 @ G2)


#: Squarings the step map's expm may take: jax.scipy.linalg.expm returns NaN where
#: its scaling needs more than ``max_squarings`` (16 by default: ||Omega||_1 above about
#: 3.5e5, a stiff ONERA lag state over a long step, whose map is near 0 and fine); 64
#: reaches ||Omega||_1 ~ 1e20. Unused squarings cost nothing outside vmap (lax.cond);
#: integrate/discretize.py keeps the default (its maps are batched).
MAX_SQUARINGS = 64


def step_expm(Omega):
    """expm(Omega) of one step's exponent, scaled and squared as far as its norm needs
    (:data:`MAX_SQUARINGS`); for step maps built one at a time (lax.map: the unused
    squarings are skipped, not computed as under vmap)."""
    return jax.scipy.linalg.expm(Omega, max_squarings=MAX_SQUARINGS)


def magnus4_map_of_stages(G, h):
    """The Magnus-4 step map expm(Omega) of a step of h from G at its two
    ``GAUSS_POINTS`` (two (m, m) matrices, or an array (2, m, m))."""
    return step_expm(magnus4_exponent(G[0], G[1], h))


def magnus4_map(gen, t, h):
    """Fourth-order Magnus step map expm(Omega) of Y' = G(t) Y over [t, t + h]."""
    c1, c2 = GAUSS_POINTS
    return magnus4_map_of_stages((gen(t + c1 * h), gen(t + c2 * h)), h)
