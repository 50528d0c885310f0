"""The blade in rotation: the stiffness that the hub's spin adds to the Galerkin blade
(docs/model.md section 3.2; Hodges & Dowell 1974, NASA TN D-7818, flap and torsion
without the lag degree of freedom, linearized about the straight, unpitched blade).

The blade turns at Omega_R (rad/s) about an axis normal to its span, its root (x = 0)
at the hub radius h (m) from the axis; w is up (along the axis), phi nose-up, the mass
centroid AHEAD of the elastic axis by e (the chord's leading edge faces the rotation).
In the rotating frame the centrifugal field is the potential
-1/2 Omega_R^2 int dm (X^2 + Y^2), X the radius along the span, Y the chordwise distance
from the plane of the axis and the elastic axis. Kept to second order in (w, phi):

    V_T = 1/2 int T(x) w'^2 dx,    T(x) = Omega_R^2 int_x^R m(s) (h + s) ds
          (the centrifugal tension: the inboard pull of the span's foreshortening);
    V_P = 1/2 Omega_R^2 int m K_m^2 phi^2 dx
          (the propeller moment of a thin section: Y = eta cos phi, so that
          -1/2 Omega^2 int rho eta^2 (cos^2 phi - 1) ~ +1/2 Omega^2 m k_2^2 phi^2, with
          k_2 the chordwise radius of gyration about the elastic axis; the section's
          thickness-wise k_1, which enters as m (k_2^2 - k_1^2), is taken as zero, so
          that k_2 = K_m, the polar radius the blade already carries);
    V_C = Omega_R^2 int m e (h + x) w' phi dx
          (the centroid, raised e phi by the pitch, is turned inboard by the slope:
          X = h + x - e phi w' at the centroid; equivalently the radial force
          m Omega^2 (h + x) at the centroid has the component -m Omega^2 (h + x) w'
          along the section's normal, a nose-down moment e times that).

With w = R psi(xb) W, phi = Theta(xb) Phi (xb = x/R) the added stiffness is

    K_WW += R int T psi_i' psi_j' dxb,           T = Omega^2 R int_xb^1 m (h + R s) ds,
    K_PP += Omega^2 R int m K_m^2 Theta_i Theta_j dxb   (= Omega^2 M_PP),
    K_WP += Omega^2 R int m e (h + R xb) psi_i' Theta_j dxb,

the mass matrix unchanged (no Coriolis term survives without lag: the gyroscopic
products are time derivatives). Gyroscopic and lag terms, the section's warping and the
tension's "trapeze" term T k_A^2 phi'^2 are left out; the pitch (collective, cyclic)
enters the aerodynamics only (the structure is linearized at zero pitch, an error of
order 1 - cos 2 theta in the propeller moment).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..params import Blade, Rotor, Sizes
from .shapes import gauss_legendre, modal_basis

__all__ = ["rotation_stiffness", "tension", "tail_integral", "tail_moment"]


def tail_integral(r, v, x):
    """int_x^1 f(s) ds for f piecewise-linear through (r, v) on [0, 1] (r[0] = 0,
    r[-1] = 1), exactly (the trapezoid is exact on each segment), at the points x."""
    seg = jnp.diff(r) * 0.5 * (v[1:] + v[:-1])
    cum = jnp.concatenate([jnp.zeros(1), jnp.cumsum(seg)])  # int_0^r_k
    k = jnp.clip(jnp.searchsorted(r, x, side="right") - 1, 0, r.shape[0] - 2)
    fx = jnp.interp(x, r, v)
    head = cum[k] + (x - r[k]) * 0.5 * (v[k] + fx)  # int_0^x
    return cum[-1] - head


def tail_moment(r, v, x):
    """int_x^1 s f(s) ds for f piecewise-linear through (r, v) on [0, 1] (r[0] = 0,
    r[-1] = 1), exactly (Simpson's rule is exact on each segment's quadratic), at x."""
    mid, vm = 0.5 * (r[1:] + r[:-1]), 0.5 * (v[1:] + v[:-1])
    seg = jnp.diff(r) / 6.0 * (r[:-1] * v[:-1] + 4.0 * mid * vm + r[1:] * v[1:])
    cum = jnp.concatenate([jnp.zeros(1), jnp.cumsum(seg)])
    k = jnp.clip(jnp.searchsorted(r, x, side="right") - 1, 0, r.shape[0] - 2)
    fx = jnp.interp(x, r, v)
    rk, vk = r[k], v[k]
    head = cum[k] + (x - rk) / 6.0 * (rk * vk + 2.0 * (rk + x) * 0.5 * (vk + fx) + x * fx)
    return cum[-1] - head


def tension(blade: Blade, rotor: Rotor, x):
    """The centrifugal tension T (N) at the stations xb = x (-):
    Omega_R^2 int_x^R m(s) (h + s) ds, exact for the piecewise-linear m of a table."""
    R, h, W2 = blade.R, rotor.hub_radius, rotor.speed**2
    if blade.uniform:
        return W2 * R * blade.m * (h * (1.0 - x) + 0.5 * R * (1.0 - x**2))
    r = jnp.asarray(blade.r_stations)
    m = jnp.asarray(blade.m) * jnp.ones_like(r)
    return W2 * R * (h * tail_integral(r, m, x) + R * tail_moment(r, m, x))


def rotation_stiffness(blade: Blade, sizes: Sizes, rotor: Rotor) -> jax.Array:
    """The stiffness (N*m, (N, N) over q = [W, Phi]) that rotation at ``rotor.speed``
    with ``rotor.hub_radius`` adds to the blade's (module docstring): centrifugal
    tension in flap, the propeller moment in torsion, the centroid offset's coupling.
    Zero (exactly) at speed 0."""
    basis = modal_basis(blade, sizes)
    x, wq = (jnp.asarray(a) for a in gauss_legendre(sizes.n_quad))
    R, h, W2 = blade.R, rotor.hub_radius, rotor.speed**2
    m, e, I = blade.section("m", x), blade.section("e", x), blade.inertia(x)
    psi1, th = basis.flap(x, 1), basis.torsion(x)

    def inner(p, f, g):
        """int p f g dxb; a scalar p outside the integral."""
        if jnp.ndim(p) == 0:
            return p * jnp.einsum("q,qi,qj->ij", wq, f, g)
        return jnp.einsum("q,q,qi,qj->ij", wq, p, f, g)

    K_ww = R * jnp.einsum("q,q,qi,qj->ij", wq, tension(blade, rotor, x), psi1, psi1)
    K_pp = inner(W2 * R * I, th, th)
    K_wp = inner(W2 * R * m * e, (h + R * x)[:, None] * psi1, th)
    return jnp.block([[K_ww, K_wp], [K_wp.T, K_pp]])
