"""The 4N + NN ONERA state space of the blade (MODEL.md sections 6 and 8; the paper's
Eq. 17):

    Mhat(t) qdot = Khat(t) q + Fhat(t) (theta0 + alpha_G)

State, in block order (``StateLayout`` gives the slices):

    q = [Wdot_1..Wdot_nf, W_1..W_nf, Phidot_1..Phidot_nt, Phi_1..Phi_nt, Gamma_1..Gamma_NN]

W dimensionless (w = R sum W_j psi_j), Phi in rad, Gamma in m/s (the element's
circulation state: circulatory lift rho b U Gamma), rates per second. Size
2 (nf + nt) + NN (14 by default).

The blade is cut into NN equal spanwise elements; each carries one ONERA element
(``jaxblade.aero.onera``) evaluated with the flap rate/acceleration and the twist at
the element midpoint, and its uniform lift L_l and moment M_ea,l are projected on the
mode shapes over the element by Gauss quadrature:

    Q_W_j = R^2 sum_l L_l int_l psi_j dxb,   Q_Phi_j = R sum_l M_ea,l int_l Theta_j dxb.

The element loads are linear in (alpha, alpha_dot, Gamma, phi_dot) with coefficients
in the monomials {1, U, U^2, U Udot} of the stream (U, Udot): ``U Udot_z`` gives
U Udot and U^2, ``rho b U Gamma`` and the circulation equation give 1 and U. So the
whole load Jacobian is

    J(U, Udot) = J0 + U J1 + U^2 J2 + U Udot J3,

taken once from the aero functions (four evaluations; exact by that linearity), and
every per-step quantity is a few scalar-weighted sums of constant matrices. The
apparent mass lives only in the flap-acceleration columns: the dof mass is
M - U^2 Ma with Ma of rank <= min(nf, NN), constant.

``MassResolvent`` (made once, host side, by ``mass_resolvent``) inverts that dof
mass for every U in closed form (Woodbury on the nf apparent-mass columns and a
diagonalisation of an nf x nf matrix), so that the per-realization right-hand side
of the u_eta != 0 Monte Carlo is a few GEMMs with no linear solve.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import jax
import jax.numpy as jnp
import numpy as np

from ..aero.onera import onera_circulation_rate, onera_loads
from ..params import Case, Sizes, pytree_dataclass
from ..structure.shapes import gauss_legendre, modal_basis, tip_vectors
from ..structure.galerkin import structural_matrices

__all__ = ["StateLayout", "OneraSystem", "onera_system", "element_projections", "MassResolvent",
           "mass_resolvent", "with_mass_resolvent", "MAX_EIGVEC_COND"]

#: Gauss points per element for the projection of the element loads on the modes.
ELEMENT_QUAD = 12
#: Largest condition number of the eigenvector matrix X of C (see ``mass_resolvent``)
#: for which the closed-form dof-mass inverse is used; its relative error is about
#: cond(X) * 1e-16, far below RK4's truncation error at this bound.
MAX_EIGVEC_COND = 1e8


@dataclass(frozen=True)
class StateLayout:
    """Index slices of the ONERA state q = [Wdot, W, Phidot, Phi, Gamma]."""

    n_flap: int
    n_torsion: int
    n_elements: int

    @property
    def n(self) -> int:
        return 2 * (self.n_flap + self.n_torsion) + self.n_elements

    @property
    def wdot(self) -> slice:
        return slice(0, self.n_flap)

    @property
    def w(self) -> slice:
        return slice(self.n_flap, 2 * self.n_flap)

    @property
    def phidot(self) -> slice:
        nf = self.n_flap
        return slice(2 * nf, 2 * nf + self.n_torsion)

    @property
    def phi(self) -> slice:
        nf, nt = self.n_flap, self.n_torsion
        return slice(2 * nf + nt, 2 * nf + 2 * nt)

    @property
    def gamma(self) -> slice:
        nd = self.n_flap + self.n_torsion
        return slice(2 * nd, 2 * nd + self.n_elements)

    @staticmethod
    def of(sizes: Sizes) -> "StateLayout":
        return StateLayout(sizes.n_flap, sizes.n_torsion, sizes.n_elements)


def element_projections(case: Case):
    """Mode shapes at the element midpoints and integrated over each element.

    Returns (psi_mid [NN, nf], theta_mid [NN, nt], P_psi [NN, nf], P_theta [NN, nt])
    with P_l,j = int over element l of the mode shape d xb (dimensionless; xb = x/R),
    by ``ELEMENT_QUAD``-point Gauss-Legendre on each element.
    """
    sizes = case.sizes
    basis = modal_basis(case.blade, sizes)
    NN = sizes.n_elements
    h = 1.0 / NN
    mid = (jnp.arange(NN) + 0.5) * h
    xg, wg = (jnp.asarray(v) for v in gauss_legendre(ELEMENT_QUAD))
    xq = (jnp.arange(NN)[:, None] + xg[None, :]) * h  # (NN, nq)
    P_psi = jnp.einsum("q,lqj->lj", wg * h, basis.flap(xq))
    P_theta = jnp.einsum("q,lqj->lj", wg * h, basis.torsion(xq))
    return basis.flap(mid), basis.torsion(mid), P_psi, P_theta


def _load_jacobian(case: Case, U, Udot):
    """d[Q_W, Q_Phi, Gammadot] / d[q_state, Wddot, u] at (U, Udot), shape
    (n_dof + NN, n + nf + 1). Q in N*m, Gammadot in m/s^2."""
    blade, flow, onera, sizes = case.blade, case.flow, case.onera, case.sizes
    lay = StateLayout.of(sizes)
    psi_m, th_m, P_psi, P_th = element_projections(case)
    R, b, u0 = blade.R, blade.b, flow.u0

    def f(v):
        x, wdd, u = v[: lay.n], v[lay.n: lay.n + sizes.n_flap], v[-1]
        wdot_m = R * psi_m @ x[lay.wdot]
        wddot_m = R * psi_m @ wdd
        phi_m = th_m @ x[lay.phi]
        phidot_m = th_m @ x[lay.phidot]
        alpha = u + phi_m - wdot_m / u0
        alpha_dot = phidot_m - wddot_m / u0
        gamma = x[lay.gamma]
        L, M_ea = onera_loads(onera, b, blade.a, flow.rho, u0, U, Udot, alpha, alpha_dot, gamma)
        gdot = onera_circulation_rate(onera, b, u0, U, alpha, phidot_m, gamma)
        return jnp.concatenate([R**2 * P_psi.T @ L, R * P_th.T @ M_ea, gdot])

    v0 = jnp.zeros(lay.n + sizes.n_flap + 1)
    return jax.jacfwd(f)(v0)


@pytree_dataclass
class OneraSystem:
    """The assembled ONERA blade system, constant parts only (a pytree; every leaf is
    differentiable w.r.t. the physical parameters it came from).

    J0..J3: load Jacobian coefficients (n_dof + NN, n + nf + 1) of the monomials
    1, U, U^2, U Udot (see the module docstring); M, C, K: structural matrices over
    [W, Phi] (kg m^2, N m s, N m); outputs: (4, n) rows giving [w_tip (m),
    phi_tip (rad), wdot_tip (m/s), phidot_tip (rad/s)] from the state; resolvent:
    None, or the ``MassResolvent`` that ``rhs`` then uses (``with_mass_resolvent``).
    """

    J0: jax.Array
    J1: jax.Array
    J2: jax.Array
    J3: jax.Array
    M: jax.Array
    C: jax.Array
    K: jax.Array
    outputs: jax.Array
    layout: StateLayout = field(default=None, metadata=dict(static=True))
    resolvent: MassResolvent | None = None

    # -- per-(U, Udot) pieces ------------------------------------------------------
    def jacobian(self, U, Udot):
        """J(U, Udot) = J0 + U J1 + U^2 J2 + U Udot J3."""
        return self.J0 + U * self.J1 + U**2 * self.J2 + (U * Udot) * self.J3

    def matrices(self, U, Udot):
        """(Mhat [n, n], Khat [n, n], Fhat [n]) of Eq. 17 at stream speed U (m/s) and
        rate Udot (m/s^2)."""
        lay = self.layout
        n, nf, nt = lay.n, lay.n_flap, lay.n_torsion
        nd = nf + nt
        J = self.jacobian(U, Udot)
        Jx, Ja, Ju = J[:, :n], J[:nd, n: n + nf], J[:, -1]
        acc = jnp.r_[jnp.arange(lay.wdot.start, lay.wdot.stop), jnp.arange(lay.phidot.start, lay.phidot.stop)]
        pos = jnp.r_[jnp.arange(lay.w.start, lay.w.stop), jnp.arange(lay.phi.start, lay.phi.stop)]
        # dof rows: (M - [Ja 0]) qddot = Jx x + Ju u - C qdot - K q
        Mdof = self.M - jnp.concatenate([Ja, jnp.zeros((nd, nt))], axis=1)
        Kdof = Jx[:nd].at[:, acc].add(-self.C).at[:, pos].add(-self.K)
        Mhat = jnp.eye(n).at[acc[:, None], acc[None, :]].set(Mdof)
        Khat = jnp.zeros((n, n)).at[acc].set(Kdof)
        Khat = Khat.at[pos, acc].set(1.0)  # W' = Wdot, Phi' = Phidot
        Khat = Khat.at[lay.gamma].set(Jx[nd:])
        Fhat = jnp.zeros(n).at[acc].set(Ju[:nd]).at[lay.gamma].set(Ju[nd:])
        return Mhat, Khat, Fhat

    def AB(self, U, Udot):
        """A = Mhat^-1 Khat [n, n] (1/s) and B = Mhat^-1 Fhat [n] (state units/s/rad),
        by one linear solve (no inverse), so that qdot = A q + B (theta0 + alpha_G)."""
        Mhat, Khat, Fhat = self.matrices(U, Udot)
        sol = jnp.linalg.solve(Mhat, jnp.concatenate([Khat, Fhat[:, None]], axis=1))
        return sol[:, :-1], sol[:, -1]

    def rhs(self, x, u, U, Udot):
        """qdot for a batch of states: x (B, n), u (rad), U (m/s), Udot (m/s^2) (B,)
        -> (B, n), the per-realization right-hand side (u_eta != 0).

        With a ``resolvent`` (``with_mass_resolvent``): ``MassResolvent.rhs``, a
        few GEMMs and no solve. Without one (none made, or its eigenvector matrix
        was ill-conditioned and ``mass_resolvent`` fell back): ``rhs_solve``."""
        if self.resolvent is not None:
            return self.resolvent.rhs(x, u, U, Udot)
        return self.rhs_solve(x, u, U, Udot)

    def rhs_solve(self, x, u, U, Udot):
        """``rhs`` by the reference path: the load Jacobian applied as four constant
        matmuls weighted by the monomials, and the dof mass (M - U^2 Ma) solved per
        realization (n_dof x n_dof, batched LU: slow, and a batched LAPACK call
        inside a loop is what deadlocked XLA's 2-thread CPU pool)."""
        lay = self.layout
        n, nf, nt = lay.n, lay.n_flap, lay.n_torsion
        nd = nf + nt
        xu = jnp.concatenate([x, u[:, None]], axis=1)
        cols = jnp.r_[jnp.arange(n), n + nf]
        Js = jnp.stack([self.J0, self.J1, self.J2, self.J3])[:, :, cols]  # (4, nd+NN, n+1)
        parts = jnp.einsum("kij,bj->kbi", Js, xu)
        w = jnp.stack([jnp.ones_like(U), U, U**2, U * Udot])  # (4, B)
        loads = jnp.einsum("kb,kbi->bi", w, parts)
        qd = jnp.concatenate([x[:, lay.wdot], x[:, lay.phidot]], axis=1)
        q = jnp.concatenate([x[:, lay.w], x[:, lay.phi]], axis=1)
        r = loads[:, :nd] - qd @ self.C.T - q @ self.K.T
        # Ja depends on U^2 only (apparent mass): Ja(U) = U^2 Ja2 (+ J0 part, zero here)
        Ja0, Ja2 = self.J0[:nd, n: n + nf], self.J2[:nd, n: n + nf]
        Mdof = self.M[None] - jnp.concatenate(
            [Ja0[None] + (U**2)[:, None, None] * Ja2[None], jnp.zeros((x.shape[0], nd, nt))], axis=2)
        qdd = jnp.linalg.solve(Mdof, r[..., None])[..., 0]
        out = jnp.zeros_like(x)
        out = out.at[:, lay.wdot].set(qdd[:, :nf]).at[:, lay.phidot].set(qdd[:, nf:])
        out = out.at[:, lay.w].set(x[:, lay.wdot]).at[:, lay.phi].set(x[:, lay.phidot])
        out = out.at[:, lay.gamma].set(loads[:, nd:])
        return out

    def energy(self, x):
        """Structural energy 1/2 qdot' M qdot + 1/2 q' K q (J) of states x (..., n)."""
        lay = self.layout
        qd = jnp.concatenate([x[..., lay.wdot], x[..., lay.phidot]], axis=-1)
        q = jnp.concatenate([x[..., lay.w], x[..., lay.phi]], axis=-1)
        return 0.5 * jnp.einsum("...i,ij,...j->...", qd, self.M, qd) + 0.5 * jnp.einsum(
            "...i,ij,...j->...", q, self.K, q)


def onera_system(case: Case) -> OneraSystem:
    """Assemble the ONERA blade system of ``case`` (blade, flow, onera, sizes).

    Pure and differentiable in every physical parameter; the flow's u0 (t_T = b/u0)
    and rho enter, its mu/omega/theta0 do not (they define U(t) and the input).
    """
    lay = StateLayout.of(case.sizes)
    s = structural_matrices(case.blade, case.sizes)
    f = lambda U, Ud: _load_jacobian(case, U, Ud)  # noqa: E731
    fp, fm, f0, f11 = f(1.0, 0.0), f(-1.0, 0.0), f(0.0, 0.0), f(1.0, 1.0)
    J1 = 0.5 * (fp - fm)
    J2 = 0.5 * (fp + fm) - f0
    J3 = f11 - fp
    c_w, c_p = tip_vectors(case.blade, case.sizes)
    nf = lay.n_flap
    out = jnp.zeros((4, lay.n))
    out = out.at[0, lay.w].set(c_w[:nf]).at[1, lay.phi].set(c_p[nf:])
    out = out.at[2, lay.wdot].set(c_w[:nf]).at[3, lay.phidot].set(c_p[nf:])
    return OneraSystem(J0=f0, J1=J1, J2=J2, J3=J3, M=s.M, C=s.C, K=s.K, outputs=out, layout=lay)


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


def mass_resolvent(system: OneraSystem, max_cond: float = MAX_EIGVEC_COND) -> MassResolvent | None:
    """The ``MassResolvent`` of ``system`` (concrete arrays: NumPy, host side, not
    differentiable), or None when the eigenvector matrix X of C is ill-conditioned
    (cond(X) > max_cond: C defective or nearly so), in which case the caller keeps
    the per-realization solve (``OneraSystem.rhs_solve``), the fallback."""
    lay = system.layout
    n, nf, nt = lay.n, lay.n_flap, lay.n_torsion
    nd = nf + nt
    try:
        J = [np.asarray(system.J0), np.asarray(system.J1), np.asarray(system.J2), np.asarray(system.J3)]
        M, C, K = (np.asarray(v) for v in (system.M, system.C, system.K))
    except jax.errors.TracerArrayConversionError as e:
        raise ValueError("mass_resolvent needs a system with concrete arrays (build it outside jit)") from e
    acc_cols = slice(n, n + nf)
    if np.any(J[1][:nd, acc_cols]) or np.any(J[3][:nd, acc_cols]):
        raise ValueError("mass_resolvent: the apparent mass must depend on U^2 only (J1, J3 "
                         "acceleration blocks are not zero)")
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
    return MassResolvent(lam=jnp.asarray(lam), W=jnp.asarray(W), Pout=jnp.asarray(Pout), layout=lay)


def with_mass_resolvent(system: OneraSystem, max_cond: float = MAX_EIGVEC_COND) -> OneraSystem:
    """``system`` with its ``MassResolvent`` attached, so that ``system.rhs`` does no
    solve; unchanged (solve fallback) when ``mass_resolvent`` returns None."""
    return replace(system, resolvent=mass_resolvent(system, max_cond))
