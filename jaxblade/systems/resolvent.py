"""The closed-form inverse of the ONERA dof mass (docs/model.md section 8), for the
per-realization right-hand side of the u_eta != 0 Monte Carlo.

The apparent mass of :class:`jaxblade.systems.onera.OneraSystem` lives only in the
nf flap-acceleration columns, so the dof mass is M - U^2 Ma with Ma of rank
<= min(nf, NN). ``MassResolvent`` (made once, host side, by ``mass_resolvent``)
inverts it for every stream speed U in closed form (Woodbury on the nf apparent-mass
columns and a diagonalisation of an nf x nf matrix), so that the right-hand side is
a few GEMMs with no linear solve; ``with_mass_resolvent`` attaches it to the system
(``OneraSystem.rhs`` then uses it).
"""

from __future__ import annotations

from dataclasses import field, replace

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import InputError
from ..params import pytree_dataclass
from .onera import OneraSystem, StateLayout

__all__ = ["MassResolvent", "mass_resolvent", "with_mass_resolvent", "MAX_EIGVEC_COND"]

#: Largest condition number of the eigenvector matrix X of C (see ``mass_resolvent``)
#: for which the closed-form dof-mass inverse is used; its relative error is about
#: cond(X) * 1e-16, far below RK4's truncation error at this bound.
MAX_EIGVEC_COND = 1e8


@pytree_dataclass
class MassResolvent:
    """The ONERA right-hand side with the dof mass inverted in closed form for every
    stream speed (a pytree of constants; built host side by ``mass_resolvent``).

    The apparent mass is only in the nf flap-acceleration columns:
    Mdof(s) = M0 - s Ja2 S^T, s = U^2, M0 = M - [Ja0 0] (Ja0, Ja2: the (nd, nf)
    acceleration blocks of J0, J2; S^T takes the flap rows). Woodbury gives

        Mdof(s)^-1 = M0^-1 + s M0^-1 Ja2 (I - s C)^-1 S^T M0^-1,   C = S^T M0^-1 Ja2,

    and with C = X diag(lam) X^-1 (nf x nf, constant),

        Mdof(s)^-1 r = M0^-1 r + P diag(s / (1 - s lam)) Q r,
        P = M0^-1 Ja2 X (nd, nf),  Q = X^-1 S^T M0^-1 (nf, nd).

    The maps from [x, u] to M0^-1 r, Q r, the position rates and Gammadot, per
    monomial 1, U, U^2, U Udot (the structural C, K folded into the constant one),
    are one matrix W, so that qdot = z_base + (g(s) * z_small) @ Pout with
    z = sum_k w_k ([x, u] @ W)_k: one GEMM, a weighted sum over the four monomials,
    an elementwise scaling and one small GEMM per evaluation.

    lam: (nf,) eigenvalues of C (1/(m/s)^2; complex if C has complex pairs, and then
    W and Pout are complex and the result is the real part); W: (n + 1, 4 (n + nf));
    Pout: (nf, n), P placed on the acceleration columns of the state.
    """

    lam: jax.Array
    W: jax.Array
    Pout: jax.Array
    layout: StateLayout = field(default=None, metadata=dict(static=True))
    Fmap: jax.Array = None  # (nd, n + nf): a generalized force's [M0^-1 f placed, Q f] (``force_rate``)

    def rhs(self, x, u, U, Udot):
        """qdot for a batch: x (B, n), u (rad), U (m/s), Udot (m/s^2) (B,) -> (B, n);
        equal to ``OneraSystem.rhs_solve`` to rounding (about cond(X) eps)."""
        n, nf = self.layout.n, self.layout.n_flap
        B = x.shape[0]
        xu = jnp.concatenate([x, u[:, None]], axis=1)
        Y = (xu @ self.W).reshape(B, 4, n + nf)
        s = U * U
        z = (Y[:, 0] + U[:, None] * Y[:, 1] + s[:, None] * Y[:, 2] + (U * Udot)[:, None] * Y[:, 3])
        g = s[:, None] / (1.0 - s[:, None] * self.lam)
        out = z[:, :n] + (g * z[:, n:]) @ self.Pout
        return jnp.real(out) if jnp.iscomplexobj(out) else out

    def force_rate(self, f, U):
        """The state rate (B, n) of extra generalized forces f (B, nd) (N m) at the
        stream U (B,): Mdof(U^2)^-1 f on the acceleration rows, by the same Woodbury
        form as ``rhs`` (``OneraSystem.force_rate``)."""
        n = self.layout.n
        z = f.astype(self.Fmap.dtype) @ self.Fmap
        s = U * U
        g = s[:, None] / (1.0 - s[:, None] * self.lam)
        out = z[:, :n] + (g * z[:, n:]) @ self.Pout
        return jnp.real(out) if jnp.iscomplexobj(out) else out


def mass_resolvent(system: OneraSystem, max_cond: float = MAX_EIGVEC_COND) -> MassResolvent | None:
    """The ``MassResolvent`` of ``system`` (concrete arrays: NumPy, host side, not
    differentiable), or None when the eigenvector matrix X of C is ill-conditioned
    (cond(X) > max_cond: C defective or nearly so), in which case the caller keeps
    the per-realization solve (``OneraSystem.rhs_solve``), the fallback."""
    system.refuse_forward_flight("mass_resolvent")
    lay = system.layout
    n, nf, nt = lay.n, lay.n_flap, lay.n_torsion
    nd = nf + nt
    try:
        J = [np.asarray(system.J0), np.asarray(system.J1), np.asarray(system.J2), np.asarray(system.J3)]
        M, C, K = (np.asarray(v) for v in (system.M, system.C, system.K))
    except jax.errors.TracerArrayConversionError as e:
        raise InputError("system", "a traced OneraSystem",
                         "a system with concrete arrays (build it outside jit)", where="mass_resolvent") from e
    acc_cols = slice(n, n + nf)
    if np.any(J[1][:nd, acc_cols]) or np.any(J[3][:nd, acc_cols]):
        raise InputError("system", "J1, J3 with nonzero flap-acceleration blocks",
                         "a system whose apparent mass depends on U^2 only", where="mass_resolvent")
    M0 = M.copy()
    M0[:, :nf] -= J[0][:nd, acc_cols]
    Ja2 = J[2][:nd, acc_cols]
    M0inv = np.linalg.inv(M0)
    T = M0inv @ Ja2  # (nd, nf)
    lam, X = np.linalg.eig(T[:nf])
    if not np.all(np.isfinite(X)) or np.linalg.cond(X) > max_cond:
        return None
    P = T @ X
    Q = np.linalg.solve(X, M0inv[:nf])
    acc = np.r_[np.arange(lay.wdot.start, lay.wdot.stop), np.arange(lay.phidot.start, lay.phidot.stop)]
    pos = np.r_[np.arange(lay.w.start, lay.w.stop), np.arange(lay.phi.start, lay.phi.stop)]
    cols = np.r_[np.arange(n), n + nf]  # [x, u]: the acceleration columns are in the mass
    blocks = []
    for k in range(4):
        R = J[k][:nd, cols].copy()  # r = loads - C qdot - K q, per monomial
        base = np.zeros((n, n + 1))
        if k == 0:
            R[:, acc] -= C
            R[:, pos] -= K
            base[pos, acc] = 1.0  # W' = Wdot, Phi' = Phidot
        base[acc] = M0inv @ R
        base[lay.gamma] = J[k][nd:, cols]
        blocks.append(np.concatenate([base.astype(P.dtype), Q @ R], axis=0))  # (n + nf, n + 1)
    W = np.stack(blocks).transpose(2, 0, 1).reshape(n + 1, 4 * (n + nf))
    Pout = np.zeros((nf, n), dtype=P.dtype)
    Pout[:, acc] = P.T
    Fmap = np.zeros((nd, n + nf), dtype=P.dtype)
    Fmap[:, acc] = M0inv.T  # f @ M0^-T = (M0^-1 f)^T on the acceleration columns
    Fmap[:, n:] = Q.T
    return MassResolvent(lam=jnp.asarray(lam), W=jnp.asarray(W), Pout=jnp.asarray(Pout), layout=lay,
                         Fmap=jnp.asarray(Fmap))


def with_mass_resolvent(system: OneraSystem, max_cond: float = MAX_EIGVEC_COND) -> OneraSystem:
    """``system`` with its ``MassResolvent`` attached, so that ``system.rhs`` does no
    solve; unchanged (solve fallback) when ``mass_resolvent`` returns None."""
    return replace(system, resolvent=mass_resolvent(system, max_cond))
