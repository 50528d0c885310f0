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
"""

from __future__ import annotations


import jax
import jax.numpy as jnp
import numpy as np

from ..params import Blade, Sizes, pytree_dataclass
from .shapes import gauss_legendre, modal_basis

__all__ = [
    "StructuralMatrices",
    "structural_matrices",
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


def structural_matrices(blade: Blade, sizes: Sizes) -> StructuralMatrices:
    """Galerkin mass, damping and stiffness matrices (Eqs. 1-2; docs/model.md section 3).

    Integrals by Gauss-Legendre quadrature with ``sizes.n_quad`` points. The
    damping is modal: C_ii = 2 zeta sqrt(K_ii M_ii) (zero in the paper).
    """
    basis = modal_basis(blade, sizes)
    x, wq = (jnp.asarray(a) for a in gauss_legendre(sizes.n_quad))
    R, m = blade.R, blade.m
    psi, psi1, psi2 = (basis.flap(x, d) for d in (0, 1, 2))
    th, th1 = basis.torsion(x), basis.torsion(x, 1)
    th_root = basis.torsion(jnp.zeros(()))

    inner = lambda f, g: jnp.einsum("q,qi,qj->ij", wq, f, g)
    M_ww = m * R**3 * inner(psi, psi)
    M_wp = m * blade.e * R**2 * inner(psi, th)
    M_pp = m * blade.K_m**2 * R * inner(th, th)
    K_ww = blade.EI / R * inner(psi2, psi2) - m * blade.g * R**2 * inner((1.0 - x)[:, None] * psi1, psi1)
    K_pp = blade.GJ / R * inner(th1, th1) + blade.K_phi * jnp.outer(th_root, th_root)

    nf, nt = sizes.n_flap, sizes.n_torsion
    M = jnp.block([[M_ww, M_wp], [M_wp.T, M_pp]])
    K = jnp.block([[K_ww, jnp.zeros((nf, nt))], [jnp.zeros((nt, nf)), K_pp]])
    C = jnp.diag(2.0 * blade.zeta * jnp.sqrt(jnp.diag(K) * jnp.diag(M)))
    return StructuralMatrices(M=M, C=C, K=K)


def _generalized_eig(M, K):
    """Eigenvalues omega^2 (ascending) and M-orthonormal vectors of K v = omega^2 M v."""
    L = jnp.linalg.cholesky(M)
    Li = jax.scipy.linalg.solve_triangular(L, jnp.eye(M.shape[0]), lower=True)
    w2, y = jnp.linalg.eigh(Li @ K @ Li.T)
    return w2, Li.T @ y


def natural_frequencies(blade: Blade, sizes: Sizes):
    """Coupled natural frequencies (Hz, ascending) and mode vectors (columns over q).

    Differentiable in every blade parameter. A negative omega^2 (buckled under
    gravity) gives a NaN frequency; ``mode_labels`` and the CLI check for it.
    """
    s = structural_matrices(blade, sizes)
    w2, v = _generalized_eig(s.M, s.K)
    return jnp.sqrt(w2) / (2.0 * jnp.pi), v


def flap_energy_fraction(blade: Blade, sizes: Sizes, v):
    s = structural_matrices(blade, sizes)
    nf = sizes.n_flap
    Tw = jnp.einsum("im,ij,jm->m", v[:nf], s.M[:nf, :nf], v[:nf])
    Tp = jnp.einsum("im,ij,jm->m", v[nf:], s.M[nf:, nf:], v[nf:])
    return Tw / (Tw + Tp)


def mode_labels(blade: Blade, sizes: Sizes) -> list[str]:
    """'flap k' or 'torsion k' for each coupled mode (ascending frequency), named by
    where its kinetic energy lies (the flap-flap or the torsion-torsion block)."""
    _, v = natural_frequencies(blade, sizes)
    return labels_from_flap_fraction(np.asarray(flap_energy_fraction(blade, sizes, v)))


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


