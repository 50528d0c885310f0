"""Fourth-order Magnus expansion with two Gauss-Legendre points: the exponent of one
step of Y' = G(t) Y (written once) and its step map expm(Omega)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from .. import jax_config  # noqa: F401  (float64 before any of our computations)

__all__ = ["GAUSS_POINTS", "MAX_SQUARINGS", "magnus4_exponent", "magnus4_map", "magnus4_map_of_stages", "step_expm",
           "balancing", "balanced_expm"]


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


#: Sweeps of :func:`balancing`'s Osborne iteration (it settles within a few).
BALANCING_SWEEPS = 8


def balancing(M, sweeps: int = BALANCING_SWEEPS):
    """Powers of two d such that D^-1 M D (D = diag(d)) has off-diagonal row and column
    1-norms about equal: Osborne's balancing (Parlett & Reinsch 1969; LAPACK's gebal
    without permutations), a constant of the computation (no gradient flows through
    it). The ONERA system's states differ in scale by many orders, so its generator is
    far from normal: ||A||_1 ~ 6e9 1/s beside a fastest eigenvalue of 1.2e7 1/s at
    lambda = 2e4. expm then scales and squares far beyond the spectrum's need and loses
    digits that a long product of substeps accumulates (a stiff map's Gamma_0, 4e-6
    relative); balanced, the same product is right to 1e-10. Powers of two scale
    exactly."""
    A = jnp.abs(jax.lax.stop_gradient(M))
    n = A.shape[0]
    A = A * (1.0 - jnp.eye(n, dtype=A.dtype))
    one = jnp.ones(n, A.dtype)

    def sweep_one(i, logd):  # logd: integer exponents (exp2 of a float is not exact)
        k = i % n
        w = jnp.ldexp(one, logd)
        col = jnp.sum(A[:, k] / w) * w[k]  # column k of D^-1 A D
        row = jnp.sum(A[k, :] * w) / w[k]
        ok = (col > 0) & (row > 0)
        f = jnp.round(0.5 * jnp.log2(jnp.where(ok, row / jnp.where(ok, col, 1.0), 1.0)))
        return logd.at[k].add(f.astype(logd.dtype))

    return jnp.ldexp(one, jax.lax.fori_loop(0, sweeps * n, sweep_one, jnp.zeros(n, jnp.int32)))


def balanced_expm(Omega, d):
    """expm(Omega) = D expm(D^-1 Omega D) D^-1 for the powers of two d of
    :func:`balancing` (exact rescalings: only expm's scaling and squaring change)."""
    ratio = d[None, :] / d[:, None]
    return jax.scipy.linalg.expm(Omega * ratio) / ratio
