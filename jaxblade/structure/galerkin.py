"""Structural model of the blade (docs/model.md section 3, the paper's Eqs. 1-2, 15).

Galerkin on clamped-free beam functions for flap and on the modes of a shaft on a
root pitch spring (free tip) for torsion:

    w(x, t) = R sum_j W_j(t) psi_j(xb),     phi(x, t) = sum_j Phi_j(t) Theta_j(xb)

with xb = x/R. Both mode sets are orthonormal on [0, 1] (int psi^2 dxb = 1, |psi(1)| = 2;
int Theta^2 dxb = 1). Generalized coordinates q = [W_1..W_nf, Phi_1..Phi_nt]
(W dimensionless, Phi in rad); the mass matrix is in kg*m^2 and the stiffness in
N*m, so that the generalized forces are Q_W = R int L psi dx (N*m) and
Q_Phi = int M_ea Theta dx (N*m).

Energies (w in the lift direction, mass centroid ahead of the elastic axis by e):
    T = 1/2 int m (wdot^2 + 2 e wdot phidot + K_m^2 phidot^2) dx
    V = 1/2 int EI w''^2 dx + 1/2 int GJ phi'^2 dx + 1/2 K_phi phi(0)^2
        - 1/2 int m g (R - x) w'^2 dx
and, for a rotating blade (a :class:`jaxblade.params.Rotor`), the centrifugal terms of
``structure.rotation`` added to K (docs/model.md section 3.2).
"""

from __future__ import annotations


import jax
import jax.numpy as jnp
import numpy as np

from ..compiled import jitted
from ..errors import InputError
from ..params import Blade, Rotor, Sizes, pytree_dataclass
from .rotation import rotation_stiffness, tail_integral
from .shapes import gauss_legendre, modal_basis

__all__ = [
    "StructuralMatrices",
    "structural_matrices",
    "tail_integral",
    "natural_frequencies",
    "flap_energy_fraction",
    "mode_labels",
    "labels_from_flap_fraction",
]


@pytree_dataclass
class StructuralMatrices:
    """M qddot + C qdot + K q = Q for q = [W, Phi]; M in kg*m^2, K in N*m, C in N*m*s."""

    M: jax.Array
    C: jax.Array
    K: jax.Array


def structural_matrices(blade: Blade, sizes: Sizes, rotor: Rotor | None = None) -> StructuralMatrices:
    """Galerkin mass, damping and stiffness matrices (Eqs. 1-2; docs/model.md sections 3
    and 3.1), with the section values inside the integrals.

    Integrals by Gauss-Legendre quadrature with ``sizes.n_quad`` points. A uniform
    blade's values are scalars taken outside them (the closed products of the paper's
    blade); a blade with station tables (``blade.r_stations``) has them interpolated
    at the quadrature points. The gravity term carries the weight outboard of x,
    g R int_xb^1 m dxb' (exact for the piecewise-linear m). The damping is modal per
    Galerkin coordinate: C_ii = 2 zeta_i sqrt(K_ii M_ii) (zero in the paper).
    rotor: None (the nonrotating blade, the paper's), or the rotor whose spin stiffens
    the blade (:func:`jaxblade.structure.rotation.rotation_stiffness`, added to K before
    the damping is formed; the same matrices bit for bit at speed 0; none when
    ``rotor.stiffening`` is False).
    """
    basis = modal_basis(blade, sizes)
    x, wq = (jnp.asarray(a) for a in gauss_legendre(sizes.n_quad))
    R = blade.R
    m, e, EI, GJ = (blade.section(n, x) for n in ("m", "e", "EI", "GJ"))
    I = blade.inertia(x)
    psi, psi1, psi2 = (basis.flap(x, d) for d in (0, 1, 2))
    th, th1 = basis.torsion(x), basis.torsion(x, 1)
    th_root = basis.torsion(jnp.zeros(()))

    def inner(p, f, g):
        """int p f g dxb; a uniform p (a scalar) outside the integral."""
        if blade.uniform:
            return p * jnp.einsum("q,qi,qj->ij", wq, f, g)
        return jnp.einsum("q,q,qi,qj->ij", wq, p, f, g)

    M_ww = inner(m * R**3, psi, psi)
    M_wp = inner(m * e * R**2, psi, th)
    M_pp = inner(I * R, th, th)
    if blade.uniform:
        K_g = inner(m * blade.g * R**2, (1.0 - x)[:, None] * psi1, psi1)
    else:
        K_g = inner(blade.g * R**2 * tail_integral(blade.r_stations, jnp.asarray(blade.m) * jnp.ones_like(
            blade.r_stations), x), psi1, psi1)
    K_ww = inner(EI / R, psi2, psi2) - K_g
    K_pp = inner(GJ / R, th1, th1)
    if blade.root == "spring":
        K_pp = K_pp + blade.K_phi * jnp.outer(th_root, th_root)

    nf, nt = sizes.n_flap, sizes.n_torsion
    M = jnp.block([[M_ww, M_wp], [M_wp.T, M_pp]])
    K = jnp.block([[K_ww, jnp.zeros((nf, nt))], [jnp.zeros((nt, nf)), K_pp]])
    if rotor is not None and rotor.stiffening:
        K = K + rotation_stiffness(blade, sizes, rotor)
    zeta = jnp.asarray(blade.zeta)
    if zeta.ndim != 0 and zeta.shape != (nf + nt,):
        raise InputError("Blade.zeta", f"an array of shape {zeta.shape}",  # the shape is known under jit too
                         f"one damping ratio, or one per Galerkin coordinate (n_flap + n_torsion = {nf + nt})")
    C = jnp.diag(2.0 * blade.zeta * jnp.sqrt(jnp.diag(K) * jnp.diag(M)))
    return StructuralMatrices(M=M, C=C, K=K)


def _generalized_eig(M, K):
    """Eigenvalues omega^2 (ascending) and M-orthonormal vectors of K v = omega^2 M v."""
    L = jnp.linalg.cholesky(M)
    Li = jax.scipy.linalg.solve_triangular(L, jnp.eye(M.shape[0]), lower=True)
    w2, y = jnp.linalg.eigh(Li @ K @ Li.T)
    return w2, Li.T @ y


def natural_frequencies(blade: Blade, sizes: Sizes, rotor: Rotor | None = None):
    """Coupled natural frequencies (Hz, ascending) and mode vectors (columns over q),
    of the blade rotating with ``rotor`` (None: not rotating).

    Differentiable in every blade parameter. A negative omega^2 (buckled under
    gravity) gives a NaN frequency; ``mode_labels`` and the CLI check for it.
    """
    s = structural_matrices(blade, sizes, rotor)
    w2, v = _generalized_eig(s.M, s.K)
    return jnp.sqrt(w2) / (2.0 * jnp.pi), v


def flap_energy_fraction(blade: Blade, sizes: Sizes, v):
    """The flap share of each mode's kinetic energy (the mass matrix: rotation leaves it
    as it is)."""
    s = structural_matrices(blade, sizes)
    nf = sizes.n_flap
    Tw = jnp.einsum("im,ij,jm->m", v[:nf], s.M[:nf, :nf], v[:nf])
    Tp = jnp.einsum("im,ij,jm->m", v[nf:], s.M[nf:, nf:], v[nf:])
    return Tw / (Tw + Tp)


def mode_labels(blade: Blade, sizes: Sizes, rotor: Rotor | None = None) -> list[str]:
    """'flap k' or 'torsion k' for each coupled mode (ascending frequency), named by
    where its kinetic energy lies (the flap-flap or the torsion-torsion block)."""
    # one compiled program: op by op it compiled about a hundred kernels per new size
    return labels_from_flap_fraction(np.asarray(jitted(_flap_fractions)(blade, sizes, rotor)))


def _flap_fractions(blade: Blade, sizes: Sizes, rotor: Rotor | None = None):
    """:func:`flap_energy_fraction` of each coupled mode of :func:`natural_frequencies`."""
    return flap_energy_fraction(blade, sizes, natural_frequencies(blade, sizes, rotor)[1])


def labels_from_flap_fraction(frac) -> list[str]:
    """'flap k' where a mode's flap share of kinetic energy is >= 1/2, else 'torsion k'."""
    labels, nf, nt = [], 0, 0
    for f in frac:
        if f >= 0.5:
            nf += 1
            labels.append(f"flap {nf}")
        else:
            nt += 1
            labels.append(f"torsion {nt}")
    return labels


