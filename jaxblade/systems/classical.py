"""The classical model's equations of motion (the paper's Eq. 16) for one input
frequency bin, as a real periodic first-order system (MODEL.md sections 5 and 8).

Strip theory (Greenberg + Theodorsen + Sears, MODEL.md section 5), w up, alpha =
theta0 + phi, per unit span:

    L = pi rho b^2 (-wdd + U phid + Ud alpha - b a phidd)
        + 2 pi rho b U {(u0 + u_r1) theta0 + C(k)[u0 phi - wd + b(1/2 - a) phid] + u_r2 phi}
        + 2 pi rho b U u0 S(k) alpha_G
    M_ea = pi rho b^2 (-b a wdd - U b(1/2 - a) phid + Ud b a alpha - b^2 (1/8 + a^2) phidd)
        + b(1/2 + a) [the circulatory and gust lift terms]

with C and S at the bin's reduced frequency k_i = omega_i b / u0, and C acting in real
time as F x + (G/omega_i) xdot (so C puts terms into the aerodynamic mass and damping).
u_r1 = u_r2 = u_s (F_Om sin Om t + G_Om cos Om t) (u_s sin Om t through C at
k_Om = Om b / u0), plus, with longitudinal turbulence u_eta = sum_j a_j cos(nu_j t +
phi_j), each component through C at its own k (u_r1) and at k(nu_j + Om) (u_r2), as the
paper writes.

Each section load is -A2 [wdd, phidd] - A1 [wd, phid] - A0 [w, phi] + f (2x2 matrices,
uniform in span), and Galerkin over the span (Gauss quadrature, w = R psi . W,
phi = Theta . Phi) gives

    (M_s + M_a(t)) qdd + (C_s + C_a(t)) qd + (K_s + K_a(t)) q
        = F_theta(t) theta0 + Re[F_g(t) e^{i omega_i t}] (alpha_G = cos omega_i t),

written as xdot = A_i(t) x + B_i(t) . input for x = [q, qd] (2N states, the paper's
"4N" with N modes of each kind). SI throughout: q = [W (-), Phi (rad)], forces in N*m.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from dataclasses import field

from ..params import Case, pytree_dataclass
from ..structure.shapes import span_projections, tip_vectors
from ..structure.galerkin import structural_matrices

__all__ = [
    "ClassicalSystem",
    "BinAero",
    "UEta",
    "classical_system",
    "bin_aero",
    "u_eta_components",
    "no_u_eta",
    "section_coefficients",
    "OUTPUT_NAMES",
]

#: Rows of ``ClassicalSystem.outputs``: tip flap (m), tip twist (rad) and their rates.
OUTPUT_NAMES = ("w_tip", "phi_tip", "w_tip_dot", "phi_tip_dot")


@pytree_dataclass
class BinAero:
    """One input bin: omega (rad/s), C = C(k_i) and S = S(k_i) (complex, -)."""

    omega: jax.Array
    C: jax.Array
    S: jax.Array


@pytree_dataclass
class UEta:
    """Longitudinal turbulence u_eta(t) = sum_j amp_j cos(nu_j t + phase_j) (m/s), with
    C at each component's own k (C_own) and at k(nu_j + Omega) (C_plus) for u_r1, u_r2.
    Shapes (n,); n = 0 is no turbulence."""

    nu: jax.Array
    amp: jax.Array
    phase: jax.Array
    C_own: jax.Array
    C_plus: jax.Array

    def at(self, t):
        """(u_eta, du_eta/dt, its part of u_r1, its part of u_r2) at t (m/s, m/s^2)."""
        arg = self.nu * t + self.phase
        c, s = jnp.cos(arg), jnp.sin(arg)
        u = jnp.sum(self.amp * c)
        ud = -jnp.sum(self.amp * self.nu * s)
        # C acting on cos: F cos + (G/nu) d/dt cos = F cos - G sin
        r1 = jnp.sum(self.amp * (jnp.real(self.C_own) * c - jnp.imag(self.C_own) * s))
        r2 = jnp.sum(self.amp * (jnp.real(self.C_plus) * c - jnp.imag(self.C_plus) * s))
        return u, ud, r1, r2


def no_u_eta() -> UEta:
    z = jnp.zeros(0)
    return UEta(nu=z, amp=z, phase=z, C_own=z.astype(complex), C_plus=z.astype(complex))


@pytree_dataclass
class ClassicalSystem:
    """Constant pieces of Eq. 16 for a case (SI).

    Ms, Cs, Ks: structural (N, N); S: (2, 2, N, N) span Gram matrices
    R int P_a^T P_b dxb of the section-to-modal maps P = [[R psi, 0], [0, Theta]] (m^3,
    m^2, m); s: (2, N) R int P_a dxb; outputs: (4, 2N) rows of OUTPUT_NAMES over
    x = [q, qd]; scalars rho, b, a, u0, us (= mu u0), Om (rad/s), theta0 (rad);
    C_Om: C(k_Omega).
    """

    Ms: jax.Array
    Cs: jax.Array
    Ks: jax.Array
    S: jax.Array
    s: jax.Array
    outputs: jax.Array
    rho: jax.Array
    b: jax.Array
    a: jax.Array
    u0: jax.Array
    us: jax.Array
    Om: jax.Array
    theta0: jax.Array
    C_Om: jax.Array
    n_dof: int = field(default=5, metadata=dict(static=True))

    @property
    def T(self):
        """The period 2 pi / Omega (s)."""
        return 2.0 * jnp.pi / self.Om

    def stream(self, t, u_eta: UEta | None = None):
        """U, Udot, u_r1, u_r2 at t (m/s, m/s^2, m/s, m/s)."""
        wt = self.Om * t
        U = self.u0 + self.us * jnp.sin(wt)
        Ud = self.us * self.Om * jnp.cos(wt)
        ur = self.us * (jnp.real(self.C_Om) * jnp.sin(wt) + jnp.imag(self.C_Om) * jnp.cos(wt))
        ur1 = ur2 = ur
        if u_eta is not None:
            e, ed, r1, r2 = u_eta.at(t)
            U, Ud, ur1, ur2 = U + e, Ud + ed, ur + r1, ur + r2
        return U, Ud, ur1, ur2

    def matrices(self, t, C, omega, u_eta: UEta | None = None):
        """Total M, C, K (N, N) at t, with Theodorsen's C (complex) acting at omega (rad/s)."""
        U, Ud, _, ur2 = self.stream(t, u_eta)
        A2, A1, A0 = section_coefficients(self.rho, self.b, self.a, self.u0, U, Ud, ur2, C, omega)
        gen = lambda A: jnp.einsum("ab,abij->ij", A, self.S)
        return self.Ms + gen(A2), self.Cs + gen(A1), self.Ks + gen(A0)

    def A(self, t, C, omega, u_eta: UEta | None = None):
        """A(t) (2N, 2N) of xdot = A x + ..., x = [q, qd]."""
        M, Cm, K = self.matrices(t, C, omega, u_eta)
        n = self.n_dof
        MiK = jnp.linalg.solve(M, jnp.concatenate([K, Cm], axis=1))
        top = jnp.concatenate([jnp.zeros((n, n)), jnp.eye(n)], axis=1)
        return jnp.concatenate([top, -MiK], axis=0)

    def _lift(self, M, f_sec):
        gen_f = jnp.einsum("a,ai->i", f_sec, self.s.astype(f_sec.dtype))
        return jnp.concatenate([jnp.zeros(self.n_dof, gen_f.dtype), jnp.linalg.solve(M.astype(gen_f.dtype), gen_f)])

    def b_gust(self, t, bin: BinAero, u_eta: UEta | None = None):
        """B(t) (2N,) complex: xdot = A x + Re[B e^{i omega t}] for alpha_G = cos(omega t) (rad)."""
        U, _, _, _ = self.stream(t, u_eta)
        M, _, _ = self.matrices(t, bin.C, bin.omega, u_eta)
        eL = jnp.stack([1.0, self.b * (0.5 + self.a)])
        f = eL * (2.0 * jnp.pi * self.rho * self.b * U * self.u0) * bin.S
        return self._lift(M, f)

    def b_theta(self, t, C, omega, u_eta: UEta | None = None):
        """B_theta(t) (2N,) real: the forcing per radian of theta0 (Eq. 16's F_1 theta0 term)."""
        U, Ud, ur1, _ = self.stream(t, u_eta)
        M, _, _ = self.matrices(t, C, omega, u_eta)
        pr = jnp.pi * self.rho * self.b**2
        eL = jnp.stack([1.0, self.b * (0.5 + self.a)])
        f = pr * Ud * jnp.stack([1.0, self.b * self.a]) + eL * 2.0 * jnp.pi * self.rho * self.b * U * (self.u0 + ur1)
        return self._lift(M, f)


def section_coefficients(rho, b, a, u0, U, Ud, ur2, C, omega):
    """The 2x2 section matrices (A2, A1, A0) of MODEL.md section 5: [L, M_ea] =
    -A2 [wdd, phidd] - A1 [wd, phid] - A0 [w, phi] + forcing, per unit span
    (N/m and N for the rows; w in m, phi in rad).

    C = F + iG (Theodorsen at the input frequency) acts as F x + (G/omega) xdot.
    """
    F, Gw = jnp.real(C), jnp.imag(C) / omega
    pr = jnp.pi * rho * b**2
    q = 2.0 * jnp.pi * rho * b * U
    eL = jnp.stack([1.0, b * (0.5 + a)])
    c2 = q * Gw * jnp.stack([1.0, -b * (0.5 - a)])
    c1 = q * jnp.stack([F, -F * b * (0.5 - a) - Gw * u0])
    c0 = q * jnp.stack([0.0 * F, -(F * u0 + ur2)])
    A2 = pr * jnp.array([[1.0, b * a], [b * a, b**2 * (0.125 + a**2)]]) + jnp.outer(eL, c2)
    A1 = pr * jnp.array([[0.0, -U], [0.0, U * b * (0.5 - a)]]) + jnp.outer(eL, c1)
    A0 = pr * jnp.array([[0.0, -Ud], [0.0, -Ud * b * a]]) + jnp.outer(eL, c0)
    return A2, A1, A0


def classical_system(case: Case) -> ClassicalSystem:
    """Assemble the constant pieces of Eq. 16 for ``case`` (differentiable in every
    physical leaf of blade and flow)."""
    from ..aero.functions import theodorsen

    blade, flow, sizes = case.blade, case.flow, case.sizes
    st = structural_matrices(blade, sizes)
    P, wq = span_projections(blade, sizes)  # (nq, 2, N)
    S = blade.R * jnp.einsum("q,qai,qbj->abij", wq, P, P)
    s = blade.R * jnp.einsum("q,qai->ai", wq, P)
    c_w, c_p = tip_vectors(blade, sizes)
    z = jnp.zeros_like(c_w)
    outputs = jnp.stack([jnp.concatenate([c_w, z]), jnp.concatenate([c_p, z]),
                         jnp.concatenate([z, c_w]), jnp.concatenate([z, c_p])])
    k_Om = flow.omega * blade.b / flow.u0
    return ClassicalSystem(Ms=st.M, Cs=st.C, Ks=st.K, S=S, s=s, outputs=outputs, rho=jnp.asarray(flow.rho),
                           b=jnp.asarray(blade.b), a=jnp.asarray(blade.a), u0=jnp.asarray(flow.u0),
                           us=jnp.asarray(flow.mu * flow.u0), Om=jnp.asarray(flow.omega),
                           theta0=jnp.asarray(flow.theta0), C_Om=theodorsen(k_Om), n_dof=sizes.n_dof)


def bin_aero(case: Case, f_hz=None) -> BinAero:
    """C(k_i) and S(k_i) at the gust bins f_i (Hz; default case.gust's bin centres),
    k_i = 2 pi f_i b / u0. Fields have shape (n_bins,)."""
    from ..aero.functions import sears, theodorsen

    f_hz = case.gust.bin_centres_hz() if f_hz is None else f_hz
    omega = 2.0 * jnp.pi * jnp.asarray(f_hz)
    k = omega * case.blade.b / case.flow.u0
    return BinAero(omega=omega, C=theodorsen(k), S=sears(k))


def u_eta_components(case: Case, key, r) -> UEta:
    """Realization r of the longitudinal turbulence (Shinozuka, MODEL.md section 4):
    case.gust.u_eta_bins components on [0, u_eta_band_hz], PSD flat
    (u_eta_rms_ratio u0)^2 / u_eta_f_hi_hz on [0, u_eta_f_hi_hz] and zero above;
    phases from ``turbulence.synthesis.realization_phases(key, r, n, STREAM_U_ETA)``.
    """
    from ..aero.functions import theodorsen
    from ..turbulence.synthesis import STREAM_U_ETA, bin_centres_hz, realization_phases

    g, flow, b = case.gust, case.flow, case.blade.b
    f = bin_centres_hz(0.0, g.u_eta_band_hz, g.u_eta_bins)
    on = f <= g.u_eta_f_hi_hz
    f = f[on]  # components with zero PSD carry nothing
    df = g.u_eta_band_hz / g.u_eta_bins
    level = (g.u_eta_rms_ratio * flow.u0) ** 2 / g.u_eta_f_hi_hz
    amp = jnp.sqrt(2.0 * level * df) * jnp.ones(f.shape)
    phase = realization_phases(key, r, g.u_eta_bins, STREAM_U_ETA)[np.flatnonzero(on)]
    nu = 2.0 * jnp.pi * jnp.asarray(f)
    C_own = theodorsen(nu * b / flow.u0)
    C_plus = theodorsen((nu + flow.omega) * b / flow.u0)
    return UEta(nu=nu, amp=amp, phase=phase, C_own=C_own, C_plus=C_plus)
