"""The classical model's equations of motion (the paper's Eq. 16) for one input
frequency bin, as a real periodic first-order system (docs/model.md sections 5 and 8):
ONE system, :class:`ClassicalSystem` = structure + section + stream, where the stream is
a value that supplies what differs between a blade that does not spin and a rotor blade
in forward flight (its speed at time t, the section Jacobian at that speed, the
deterministic loads, the flap-slope columns):

- :class:`PulsatingStream`: the paper's pulsating stream (``aero.stream.pulsating_stream``);
- :class:`RotorStream`: a rotor's, each quadrature station at its own mean speed.

The section loads are those of :func:`jaxblade.aero.classical.classical_loads`
(Greenberg + Theodorsen + Sears, docs/model.md section 5), the single source of the
classical aerodynamics: w up, alpha = theta0 + phi, per unit span,

    L = pi rho b^2 (-wdd + U phid + Ud alpha - b a phidd)
        + 2 pi rho b U {(u0 + u_r1) theta0 + C(k)[u0 phi - wd + b(1/2 - a) phid] + u_r2 phi}
        + 2 pi rho b U u0 S(k) alpha_G        (U^2 S(k) alpha_G with gust_force "u2")
    M_ea = pi rho b^2 (-b a wdd - U b(1/2 - a) phid + Ud b a alpha - b^2 (1/8 + a^2) phidd)
        + b(1/2 + a) [the circulatory and gust lift terms]

with C and S at the bin's reduced frequency k_i = omega_i b / u0, and C acting in real
time as F x + (G/omega_i) xdot (so C puts terms into the aerodynamic mass and damping).
U, Udot are the pulsating stream of :func:`jaxblade.aero.stream.pulsating_stream`;
u_r1 = u_r2 = u_s (F_Om sin Om t + G_Om cos Om t) (u_s sin Om t through C at
k_Om = Om b / u0, :func:`jaxblade.aero.classical.pulsation_through_c`), plus, with
longitudinal turbulence u_eta = sum_j a_j cos(nu_j t + phi_j), each component through
C at its own k (u_r1) and at k(nu_j + Om) (u_r2), as the paper writes.

The loads are linear in the kinematics, theta0 and alpha_G, so their Jacobian
(:func:`section_jacobian`, by :func:`linear_jacobian`) is exact: each section load is
-A2 [wdd, phidd] - A1 [wd, phid] - A0 [w, phi] + forcing (2x2 matrices, uniform in
span), and Galerkin over the span (the Gram matrices of
:func:`jaxblade.systems.strip.span_gram`) gives

    (M_s + M_a(t)) qdd + (C_s + C_a(t)) qd + (K_s + K_a(t)) q
        = F_theta(t) theta0 + Re[F_g(t) e^{i omega_i t}] (alpha_G = cos omega_i t),

written as xdot = A_i(t) x + B_i(t) . input for x = [q, qd] (2N states, the paper's
"4N" with N modes of each kind; :func:`first_order`). SI throughout: q = [W (-),
Phi (rad)] for the blade, [h (m), alpha (rad)] for a typical section; forces in N*m.

The blade and a typical section (the flutter checks) are both assembled from a
:class:`jaxblade.systems.strip.Strip` by :func:`assemble_classical`; a case's stream is
read in one place, ``systems.build.classical_stream`` (``systems.build.classical_system(case)``
= the two).

A rotor blade in forward flight (a Case with a Rotor; docs/model.md, "Forward flight:
the classical blade"): the ONERA forward flight
(:func:`jaxblade.systems.onera.forward_flight_jacobian`) mirrored on the classical
section. Quadrature station s (radius r_s = hub_radius + R xb_s) meets the stream

    U_s(t) = c_s + U(t),   c_s = Omega_R (r_s - r_ref),   Udot_s = Udot(t),

(U, Udot) the pulsating stream of ``aero.rotor.rotor_flow`` (u0 = U_ref = Omega_R r_ref,
u_s = mu_R Omega_R R_tip), mean a_s = Omega_R r_s, so C(k) and S(k) take the station's
own reduced frequency k = omega b / a_s. With V_r = Udot / Omega_R the radial flow (m/s)
and w' the flap slope, the section loads (lift N/m, nose-up moment N) are

    L    = pi rho b^2 (-wdd_e + U_s (phid + thd) + Udot (phi + th) - b a (phidd + thdd))
           + a_c rho b U_s q,
    M_ea = pi rho b^2 (-b a wdd_e - U_s b (1/2 - a)(phid + thd) + Udot b a (phi + th)
                       - b^2 (1/8 + a^2)(phidd + thdd)) + b (1/2 + a) a_c rho b U_s q,
    wdd_e = wdd + V_r wd' - Omega_R (U - U_ref) w'      (d/dt of the heave-like wd + V_r w')
    q = C[a_s phi - wd + b (1/2 - a) phid] + u_r2,s phi - C_Om[V_r] w'
        + q_det(t) + U_ref S[alpha_G],

with u_r2,s = C_Om[u_s sin psi] (Greenberg's reading of u_s sin psi * phi, the paper's
u_r2), C_Om[V_r] = u_s (F_Om cos psi - G_Om sin psi) the radial flow's likewise,
C_Om = C(Omega_R b / a_s), and q_det the deterministic part: C applied exactly, harmonic
by harmonic (0, Omega_R, 2 Omega_R), to U_s theta + b (1/2 - a) thetadot (the pitch
theta(psi) a rigid rotation of the section, as phi), plus the uniform inflow
-lambda Omega_R R_tip (steady: C(0) = 1). With the collective only this is the paper's
(u0 + u_r1) theta0 at the station. The gust is body-fixed, w_G = U_ref alpha_G (the
ONERA forward flight's). Linear in the kinematics and the inputs, so the section
Jacobian (:func:`rotor_section_jacobian`, by :func:`linear_jacobian`) is exact, and Galerkin over
the span (the quadrature rows of w, phi and w') gives the same system.

Reversed flow (docs/model.md "The classical blade in reversed flow"): where U_s < 0 (inside
the circle r < -mu_R R_tip sin psi) the station's circulatory lift is a_c rho b |U_s| q and
acts at the three-quarter chord (``aero.classical.circulatory_loads``' sign, the stream
tuple's sgn U_s), and C, S take k = omega b / a_T,s with a_T,s = max(a_s,
mu_R Omega_R R_tip / sqrt 2) (``aero.rotor.time_speeds``), as the ONERA elements do.

The rotationally sampled field (Rotor.turbulence = "rotational",
:mod:`jaxblade.periodic.classical_rotational`) drives the stations with their own
vertical gust velocities: :meth:`ClassicalSystem.b_field` at one input frequency
(C and S there, :func:`frequency_aero`), its lift a_c rho b U_s S w_s, the
body-fixed gust's with w_G = U_ref alpha_G replaced by the station's w_s.

Refused for a rotor case (``systems.build.check_classical_rotor``, InputError naming the
parameter): a rotationally sampled field where the caller does not take it
(Rotor.turbulence), u_eta, and Classical.gust_force = "u2" (the paper's U^2 scaling of a
gust angle; a gust here is a velocity).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from ..aero.classical import (apparent_mass_loads, circulatory_loads, circulatory_velocity, classical_loads,
                              pulsation_through_c)
from ..aero.functions import sears, theodorsen
from ..aero.rotor import inflow_ratio, pitch, time_speeds, tip_radius
from ..aero.stream import pulsating_stream
from ..errors import InputError
from ..params import Case, Flow, Rotor, pytree_dataclass, static_field
from ..structure.shapes import gauss_legendre, modal_basis
from ..turbulence.spectra import bins_from_gust
from ..turbulence.synthesis import STREAM_U_ETA, realization_phases
from .strip import Strip, section_stations, span_gram
from .linsolve import batched_solve

__all__ = [
    "ClassicalSystem",
    "PulsatingStream",
    "RotorStream",
    "BinAero",
    "UEta",
    "assemble_classical",
    "classical_rotor_limits",
    "quadrature_semichord",
    "frequency_aero",
    "u_eta_components",
    "section_jacobian",
    "rotor_section_jacobian",
    "section_matrices",
    "first_order",
    "first_order_forced",
    "mean_system",
    "stage_tables",
    "bin_table",
    "SECTION_INPUTS",
    "ROTOR_SECTION_INPUTS",
    "OUTPUT_NAMES",
    "station_radii",
]

#: Rows of ``ClassicalSystem.outputs``: tip flap (m), tip twist (rad) and their rates.
OUTPUT_NAMES = ("w_tip", "phi_tip", "w_tip_dot", "phi_tip_dot")

#: Columns of :func:`section_jacobian`: the section kinematics (m, rad and their
#: rates), the root pitch (rad) and the gust angle and its rate (rad, rad/s).
SECTION_INPUTS = ("w", "phi", "w_dot", "phi_dot", "w_ddot", "phi_ddot", "theta0", "alpha_g", "alpha_g_dot")

#: Columns of :func:`rotor_section_jacobian`: the section kinematics (m, rad and their
#: rates; the first six, as :data:`SECTION_INPUTS`), the flap slope w' (-) and its rate
#: (1/s), the pitch theta (rad) and its rates, the deterministic normal velocity q_det
#: (m/s), the gust angle and its rate.
ROTOR_SECTION_INPUTS = ("w", "phi", "w_dot", "phi_dot", "w_ddot", "phi_ddot", "slope", "slope_dot",
                        "theta", "theta_dot", "theta_ddot", "q_det", "alpha_g", "alpha_g_dot")
_I = {k: i for i, k in enumerate(ROTOR_SECTION_INPUTS)}



@pytree_dataclass
class BinAero:
    """One input bin: omega (rad/s), C = C(k_i) and S = S(k_i) (complex, -; one per
    quadrature station, k_i = omega_i b(x) / u0, where b varies along the span)."""

    omega: jax.Array
    C: jax.Array
    S: jax.Array


@pytree_dataclass
class UEta:
    """Longitudinal turbulence u_eta(t) = sum_j amp_j cos(nu_j t + phase_j) (m/s), with
    C at each component's own k (C_own) and at k(nu_j + Omega) (C_plus) for u_r1, u_r2.
    Shapes (n,) (C_own, C_plus: (n, nq) where b varies along the span); n = 0 is no
    turbulence."""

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
        if self.C_own.ndim == 2:  # C per quadrature station (n, nq): u_r1, u_r2 (nq,)
            amp, c, s = self.amp[:, None], c[:, None], s[:, None]
            r1 = jnp.sum(amp * (jnp.real(self.C_own) * c - jnp.imag(self.C_own) * s), axis=0)
            r2 = jnp.sum(amp * (jnp.real(self.C_plus) * c - jnp.imag(self.C_plus) * s), axis=0)
            return u, ud, r1, r2
        # C acting on cos: F cos + (G/nu) d/dt cos = F cos - G sin
        r1 = jnp.sum(self.amp * (jnp.real(self.C_own) * c - jnp.imag(self.C_own) * s))
        r2 = jnp.sum(self.amp * (jnp.real(self.C_plus) * c - jnp.imag(self.C_plus) * s))
        return u, ud, r1, r2


def linear_jacobian(f, n: int):
    """d f / d v of an f affine in v (n,): f at the unit vectors less f at 0, by one vmapped
    evaluation (the input axis last). Exact for such an f: ``jax.jacfwd``'s numbers, by a
    smaller program to trace and lower (no tangent pass)."""
    y = jax.vmap(f, out_axes=-1)(jnp.eye(n + 1, n, k=-1))  # row 0 zero, row i the unit e_(i-1)
    return y[..., 1:] - y[..., :1]


def section_jacobian(b, a, rho, u0, U, Udot, u_r1, u_r2, C, omega, S_g=1.0, omega_g=0.0, gust_force="u-u0",
                     lift_slope=2.0 * math.pi):
    """d[L, M_ea] / d[SECTION_INPUTS], shape (2, 9): the classical section loads of
    :func:`jaxblade.aero.classical.classical_loads` (lift N/m, nose-up moment N, per
    unit span) per unit of w, phi, their rates, theta0, alpha_G and its rate.

    b (m), a (semichords), rho (kg/m^3), u0 (m/s), U (m/s), Udot (m/s^2), u_r1 and
    u_r2 (m/s), C = C(k) acting at omega (rad/s), S_g = S(k_g) at omega_g (rad/s),
    gust_force ("u-u0" or "u2", ``params.Classical``), lift_slope: the circulatory lift
    slope (1/rad). Exact: the loads are linear in these inputs for fixed stream and
    transfer functions.
    """
    def loads(v):
        _, phi, w_dot, phi_dot, w_ddot, phi_ddot, theta0, alpha_g, alpha_g_dot = v  # w: no load
        return jnp.stack(classical_loads(b, a, rho, u0, U, Udot, theta0, u_r1, u_r2, phi, phi_dot, phi_ddot,
                                         w_dot, w_ddot, C, omega, alpha_g, alpha_g_dot, S_g, omega_g,
                                         gust_force, lift_slope))

    return linear_jacobian(loads, len(SECTION_INPUTS))




def rotor_section_jacobian(b, a, rho, lift_slope, a_s, u_ref, us, omega_r, U, Udot, u_r2, VrC, C, omega,
                           S_g=1.0, omega_g=0.0, radial=1.0, sign=1.0):
    """d[L, M_ea] / d[ROTOR_SECTION_INPUTS], shape (2, nq, 14): the rotor section loads of
    the module docstring (lift N/m, nose-up moment N) per unit of each input, at every
    station (b, a (m, semichords) scalars or (nq,); a_s (nq,) the stations' mean speed,
    m/s). u_ref (m/s), us = mu_R Omega_R R_tip (m/s), omega_r (rad/s); U (m/s), Udot
    (m/s^2): the reference stream; u_r2, VrC (m/s, nq): u_s sin psi and V_r through
    C_Om; C at omega (rad/s), S_g at omega_g (rad/s), complex, scalars or (nq,);
    radial: 1.0, or 0.0 to drop the radial flow (the limit checks); sign (nq,): sgn(U_s), the
    reversed-flow section where -1 (``aero.classical.circulatory_loads``). Exact (linear)."""
    U_s = a_s - u_ref + U
    V_r = Udot / omega_r

    def loads(v):
        (_, phi, wd, phid, wdd, phidd, sl, sld, th, thd, thdd, qd, ag, agd) = v
        wdd_e = wdd + radial * (V_r * sld - omega_r * (U - u_ref) * sl)
        l_nc, m_nc = apparent_mass_loads(b, a, rho, U_s, Udot, phi + th, wdd_e, phid + thd, phidd + thdd)
        q = circulatory_velocity(b, a, a_s, 0.0, 0.0, u_r2, phi, phid, phidd, wd, wdd, C, omega, ag, agd, S_g,
                                 omega_g, u_gust=u_ref)
        q = q - radial * VrC * sl + qd
        l_c, m_c = circulatory_loads(b, a, rho, U_s, q, lift_slope, sign)
        return jnp.stack([l_nc + l_c, m_nc + m_c])

    return linear_jacobian(loads, len(ROTOR_SECTION_INPUTS))


def _harmonic(C, A, B, n, psi):
    """C applied to A cos(n psi) + B sin(n psi) (C at that harmonic): Re[C (A - iB) e^{i n psi}]."""
    return jnp.real(C * (A - 1j * B) * jnp.exp(1j * n * psi))



def _matrices_of(J):
    """(A2, A1, A0) of a section Jacobian: [L, M_ea] = -A2 [wdd, phidd] - A1 [wd, phid]
    - A0 [w, phi] + forcing. J (2, 9), or (2, nq, 9) per station (then each A is
    (2, nq, 2))."""
    return -J[..., 4:6], -J[..., 2:4], -J[..., 0:2]


def section_matrices(b, a, rho, u0, U, Udot, u_r2, C, omega):
    """The 2x2 section matrices (A2, A1, A0) of docs/model.md section 5: [L, M_ea] =
    -A2 [wdd, phidd] - A1 [wd, phid] - A0 [w, phi] + forcing, per unit span (N/m and N
    for the rows; w in m, phi in rad), from :func:`section_jacobian`.

    C = F + iG (Theodorsen at the input frequency omega, rad/s) acts as
    F x + (G/omega) xdot; u_r2 (m/s) is the stream fluctuation through C on phi."""
    return _matrices_of(section_jacobian(b, a, rho, u0, U, Udot, 0.0, u_r2, C, omega))


def first_order(M, C, K):
    """A (2N, 2N) of xdot = A x, x = [q, qd], for M qdd + C qd + K q = 0:
    [[0, I], [-M^-1 K, -M^-1 C]], by one linear solve (no inverse)."""
    n = M.shape[0]
    MiKC = jnp.linalg.solve(M, jnp.concatenate([K, C], axis=1))
    top = jnp.concatenate([jnp.zeros((n, n)), jnp.eye(n)], axis=1)
    return jnp.concatenate([top, -MiKC], axis=0)


def first_order_forced(M, C, K, f):
    """(A (2N, 2N), b (2N,)) of xdot = A x + b for M qdd + C qd + K q = f, x = [q, qd],
    by ONE linear solve (A as :func:`first_order`; f real or complex)."""
    n = M.shape[0]
    sol = jnp.linalg.solve(M, jnp.concatenate([K, C, jnp.real(f)[:, None], jnp.imag(f)[:, None]], axis=1))
    top = jnp.concatenate([jnp.zeros((n, n)), jnp.eye(n)], axis=1)
    b = jnp.concatenate([jnp.zeros(n, complex), sol[:, 2 * n] + 1j * sol[:, 2 * n + 1]])
    return jnp.concatenate([top, -sol[:, : 2 * n]], axis=0), b


def mean_system(sys, t):
    """(A(t), b_mean(t)) of the periodic mean response (C on the motion at k_Omega): A as
    ``sys.A(t, sys.C_Om, sys.Om)``, b_mean the rate of the deterministic inputs (theta0;
    a rotor's pitch, its rates and inflow), complex, by one linear solve."""
    J = sys.section(t, sys.C_Om, sys.Om)
    M, C, K = sys._generalized(J)
    return first_order_forced(M, C, K, sys._project_forcing(sys.mean_load(t, J)))




# ---------------------------------------------------------------- the streams


@pytree_dataclass
class PulsatingStream:
    """The paper's pulsating stream, of a blade that does not spin (a pytree value).

    flow: the :class:`Flow` (its u0, mu, omega, theta0; rho is the section's);
    C_Om: C(k_Omega), k_Omega = Omega b / u0 (complex; (nq,) where b varies along the
    span); gust_force (static): the gust lift's stream scaling, "u-u0" or "u2"
    (``params.Classical``). Its stream tuple is (U, Udot, u_r1, u_r2) (m/s, m/s^2, m/s,
    m/s), its section Jacobian :func:`section_jacobian`'s (columns SECTION_INPUTS)."""

    flow: Flow
    C_Om: jax.Array
    gust_force: str = static_field("u-u0")

    #: the columns of the gust angle and its rate in the section Jacobian
    GUST_COLUMNS = (7, 8)
    #: whether a station can meet reversed flow (never: mu < 1, Flow's limit)
    REVERSES = False

    @staticmethod
    def of(b, flow: Flow, gust_force: str = "u-u0") -> "PulsatingStream":
        """The stream ``flow`` met by a section of semichord b (m; scalar or (nq,))."""
        return PulsatingStream(flow=flow, C_Om=theodorsen(flow.omega * b / flow.u0), gust_force=gust_force)

    @property
    def speed(self):
        """The mean speed the section meets (m/s): u0."""
        return self.flow.u0

    def at(self, t, u_eta: UEta | None = None):
        """U, Udot, u_r1, u_r2 at t (m/s, m/s^2, m/s, m/s)."""
        U, Ud = pulsating_stream(self.flow, t)
        ur = pulsation_through_c(self.flow.u0, self.flow.mu, self.flow.omega, t, self.C_Om)
        ur1 = ur2 = ur
        if u_eta is not None:
            e, ed, r1, r2 = u_eta.at(t)
            U, Ud, ur1, ur2 = U + e, Ud + ed, ur + r1, ur + r2
        return U, Ud, ur1, ur2

    def jacobian(self, sec, stream, C, omega, S_g=1.0, omega_g=0.0):
        """The section Jacobian (2, [nq,] 9) of ``sec`` (a :class:`ClassicalSystem`: its
        b, a, rho, lift_slope) at the stream tuple ``stream`` of :meth:`at`."""
        U, Ud, ur1, ur2 = stream
        return section_jacobian(sec.b, sec.a, sec.rho, self.flow.u0, U, Ud, ur1, ur2, C, omega, S_g, omega_g,
                                self.gust_force, sec.lift_slope)

    def with_slope(self, sec, J, M, C, K, stations=False):
        """(M, C, K) unchanged: the paper's section has no flap-slope columns."""
        return M, C, K

    def forward(self, stream):
        """``stream`` itself: the pulsating stream never reverses."""
        return stream

    def mean_load(self, t, J):
        """The section loads (2,) or (2, nq) of theta0 (the mean response's input)."""
        return self.flow.theta0 * J[..., 6]


@pytree_dataclass
class RotorStream:
    """A rotor blade's stream in forward flight (a pytree value; the module docstring).

    flow: ``aero.rotor.rotor_flow`` (u0 = U_ref, us = mu_R Omega_R R_tip, omega =
    Omega_R); rotor: the Rotor (its pitch and inflow); a_s (nq,): the stations' mean
    stream Omega_R r_s (m/s); a_T (nq,): the speed of the stations' reduced frequencies
    k = omega b / a_T (m/s, ``aero.rotor.time_speeds``: a_s, bounded below by
    mu_R Omega_R R_tip / sqrt 2 inside the reversed-flow circle); C_Om, C_2Om (nq,): C at
    Omega_R b / a_T and twice that;
    v_inflow: lambda Omega_R R_tip (m/s, down); arm: b (1/2 - a) (m), the pitch rate's
    lever in q_det; Ps (nq, N): the rows of the flap slope w' (-) per q at the
    stations. Static: radial (bool): with the radial flow (True; False only for the
    limit checks). Its stream tuple is (U, Udot, u_r2, VrC, sign), its section Jacobian
    :func:`rotor_section_jacobian`'s (columns ROTOR_SECTION_INPUTS); sign = sgn(U_s) per
    station, -1 in reversed flow (docs/model.md "The classical blade in reversed flow")."""

    flow: Flow
    rotor: Rotor
    a_s: jax.Array
    a_T: jax.Array
    C_Om: jax.Array
    C_2Om: jax.Array
    v_inflow: jax.Array
    arm: jax.Array
    Ps: jax.Array
    radial: bool = static_field(True)

    #: the columns of the gust angle and its rate in the section Jacobian
    GUST_COLUMNS = (_I["alpha_g"], _I["alpha_g_dot"])
    #: whether a station can meet reversed flow (U_s < 0 inside the circle r < -mu_R R_tip sin psi)
    REVERSES = True

    @staticmethod
    def of(case: Case, b, a, *, radial: bool = True) -> "RotorStream":
        """The stream of a rotor case (``systems.build.rotor_case``'s: its flow the rotor's)
        met by the section b (m), a (-) (scalars or (nq,)) at the classical stations."""
        rot = case.rotor
        xq = jnp.asarray(gauss_legendre(case.sizes.n_quad)[0])
        slope = modal_basis(case.blade, case.sizes).flap(xq, deriv=1)
        Ps = jnp.concatenate([slope, jnp.zeros((xq.shape[0], case.sizes.n_torsion))], axis=1)
        r_s = station_radii(case)
        a_s = rot.speed * r_s
        a_T = time_speeds(case, r_s)  # a_s itself outside the reversed-flow circle
        k_Om = rot.speed * b / a_T
        return RotorStream(flow=case.flow, rotor=rot, a_s=a_s, a_T=a_T, C_Om=theodorsen(k_Om),
                           C_2Om=theodorsen(2.0 * k_Om),
                           v_inflow=inflow_ratio(rot) * rot.speed * tip_radius(case),
                           arm=jnp.asarray(b) * (0.5 - jnp.asarray(a)), Ps=Ps, radial=radial)

    @property
    def speed(self):
        """The speed of each station's reduced frequencies (m/s, nq,): a_T (a_s, the
        station's mean stream, outside the reversed-flow circle)."""
        return self.a_T

    def at(self, t, u_eta: UEta | None = None):
        """(U (m/s), Udot (m/s^2), u_r2 (m/s, nq), VrC (m/s, nq), sign (nq,)) at t (s): the
        reference stream, u_s sin psi and the radial flow through C_Om
        (:func:`rotor_section_jacobian`), and sgn(U_s) of each station's stream."""
        if u_eta is not None:
            raise InputError("u_eta", "a UEta", "None for a rotor stream (systems.build.check_rotor refuses u_eta_rms_ratio)")
        U, Ud = pulsating_stream(self.flow, t)
        Om = self.flow.omega
        psi = Om * t
        u_r2 = pulsation_through_c(self.flow.u0, self.flow.mu, Om, t, self.C_Om)
        VrC = self.flow.mu * self.flow.u0 * (jnp.real(self.C_Om) * jnp.cos(psi) - jnp.imag(self.C_Om) * jnp.sin(psi))
        return U, Ud, u_r2, VrC, jnp.sign(self.a_s - self.flow.u0 + U)

    def with_sign(self, stream, sign):
        """The stream tuple ``stream`` with the stations' sgn(U_s) replaced by ``sign`` (nq,)."""
        return stream[:-1] + (sign,)

    def forward(self, stream):
        """The stream tuple ``stream`` with every station in forward flow (sign 1)."""
        return self.with_sign(stream, jnp.ones_like(stream[-1]))

    def reversal(self, stream):
        """sgn(U_s) - 1 (nq,) of the stream tuple ``stream``: -2 at a station in reversed
        flow, 0 in forward flow (the reversed-flow part's weight, :func:`bin_table`)."""
        return stream[-1] - 1.0

    def jacobian(self, sec, stream, C, omega, S_g=1.0, omega_g=0.0):
        """The station Jacobians (2, nq, 14) of ``sec`` (its b, a, rho, lift_slope) at the
        stream tuple ``stream`` of :meth:`at`."""
        U, Ud, u_r2, VrC, sign = stream
        fl = self.flow
        return rotor_section_jacobian(sec.b, sec.a, sec.rho, sec.lift_slope, self.a_s, fl.u0, fl.mu * fl.u0,
                                      fl.omega, U, Ud, u_r2, VrC, C, omega, S_g, omega_g,
                                      1.0 if self.radial else 0.0, sign)

    def with_slope(self, sec, J, M, C, K, stations=False):
        """(M, C, K) with the flap-slope columns' stiffness and damping:
        -R int P^T (slope columns) Ps dxb (stations: each station's term, (nq, N, N))."""
        spec = "q,aq,qai,qj->qij" if stations else "q,aq,qai,qj->ij"

        def slope(col):
            return jnp.einsum(spec, sec.wR, J[..., col], sec.P, self.Ps)

        return M, C - slope(_I["slope_dot"]), K - slope(_I["slope"])

    def q_det(self, t):
        """The deterministic normal velocity (m/s, nq,): C, harmonic by harmonic, on
        U_s theta + b (1/2 - a) thetadot, and the inflow -lambda Omega_R R_tip."""
        rot, us, Om = self.rotor, self.flow.mu * self.flow.u0, self.flow.omega
        th0, thc, ths = rot.collective, rot.cyclic_cos, rot.cyclic_sin
        e = self.arm
        psi = Om * t
        h0 = self.a_s * th0 + 0.5 * us * ths
        h1 = _harmonic(self.C_Om, self.a_s * thc + e * Om * ths, self.a_s * ths + us * th0 - e * Om * thc, 1, psi)
        h2 = _harmonic(self.C_2Om, -0.5 * us * ths, 0.5 * us * thc, 2, psi)
        return h0 + h1 + h2 - self.v_inflow

    def mean_load(self, t, J):
        """The station loads (2, nq) of the deterministic inputs (pitch, its rates, q_det)
        from the station Jacobians J at t (s)."""
        th, thd = pitch(self.rotor, t)
        Om = self.flow.omega
        psi = Om * t
        thdd = -Om**2 * (self.rotor.cyclic_cos * jnp.cos(psi) + self.rotor.cyclic_sin * jnp.sin(psi))
        return (J[..., _I["theta"]] * th + J[..., _I["theta_dot"]] * thd + J[..., _I["theta_ddot"]] * thdd
                + J[..., _I["q_det"]] * self.q_det(t))


# ---------------------------------------------------------------- the system


@pytree_dataclass
class ClassicalSystem:
    """Constant pieces of Eq. 16 for a strip in a stream (SI; a pytree).

    Ms, Cs, Ks: structural (N, N); S: (2, 2, N, N) span Gram matrices
    R int P_a^T P_b dxb of the section-to-modal maps P = [[R psi, 0], [0, Theta]] (m^3,
    m^2, m); s: (2, N) R int P_a dxb (``strip.span_gram``); outputs: (4, 2N) rows of
    OUTPUT_NAMES over x = [q, qd]; b (m), a (-), rho (kg/m^3): the section and the air
    (b, a scalars for one section along the span, else (nq,) at the quadrature
    stations); lift_slope: the circulatory lift slope (1/rad); P (nq, 2, N): the
    strip's quadrature rows of w (m), phi (rad) per q, wR (nq,): R times its weights
    (m), which project section loads given per station (the section varying along the
    span, or a rotor stream's station speeds) inside the span integral; stream: a
    :class:`PulsatingStream` or a :class:`RotorStream`. Properties u0, us (m/s), Om
    (rad/s), theta0 (rad), T (s), C_Om: the stream's.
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
    lift_slope: jax.Array
    P: jax.Array
    wR: jax.Array
    stream: PulsatingStream | RotorStream
    n_dof: int = static_field(5)

    @property
    def u0(self):
        """The (reference) mean speed (m/s)."""
        return self.stream.flow.u0

    @property
    def us(self):
        """The pulsation amplitude u_s = mu u0 (m/s)."""
        return self.stream.flow.mu * self.stream.flow.u0

    @property
    def Om(self):
        """The pulsation (rotation) frequency Omega (rad/s)."""
        return self.stream.flow.omega

    @property
    def theta0(self):
        """The root pitch (collective) (rad)."""
        return self.stream.flow.theta0

    @property
    def T(self):
        """The period 2 pi / Omega (s)."""
        return 2.0 * jnp.pi / self.Om

    @property
    def C_Om(self):
        """C at the pulsation's reduced frequency (complex; scalar or (nq,))."""
        return self.stream.C_Om

    def stream_at(self, t, u_eta: UEta | None = None):
        """The stream tuple at t (s) (``stream.at``)."""
        return self.stream.at(t, u_eta)

    def section(self, t, C, omega, u_eta: UEta | None = None, S_g=1.0, omega_g=0.0):
        """The section Jacobian at t, with C acting at omega (rad/s) and Sears' S_g at
        omega_g (rad/s)."""
        return self.section_at(self.stream_at(t, u_eta), C, omega, S_g, omega_g)

    def section_at(self, stream, C, omega, S_g=1.0, omega_g=0.0):
        """:meth:`section` at the stream tuple ``stream`` of :meth:`stream_at`."""
        return self.stream.jacobian(self, stream, C, omega, S_g, omega_g)

    def _gen(self, A):
        """sum_ab A_ab S_ab (one section), or R int P^T A(xb) P dxb (per station)."""
        if A.ndim == 2:
            return jnp.einsum("ab,abij->ij", A, self.S)
        return jnp.einsum("q,aqb,qai,qbj->ij", self.wR, A, self.P, self.P)

    def _project(self, J):
        """The aerodynamic (M, C, K) (N, N) of a section Jacobian J (linear in J)."""
        gen = self._gen
        A2, A1, A0 = _matrices_of(J)
        return self.stream.with_slope(self, J, gen(A2), gen(A1), gen(A0))

    def _project_stations(self, J):
        """Each station's part (nq, N, N) of :meth:`_project` of a per-station Jacobian J
        (2, nq, ncols): their sum over the stations is :meth:`_project`'s (M, C, K)."""
        def gen(A):
            return jnp.einsum("q,aqb,qai,qbj->qij", self.wR, A, self.P, self.P)

        A2, A1, A0 = _matrices_of(J)
        return self.stream.with_slope(self, J, gen(A2), gen(A1), gen(A0), stations=True)

    def _project_forcing_stations(self, f_sec):
        """Each station's part (nq, N) of :meth:`_project_forcing` of loads f_sec (2, nq)."""
        return jnp.einsum("q,aq,qai->qi", self.wR.astype(f_sec.dtype), f_sec, self.P.astype(f_sec.dtype))

    def _generalized(self, J):
        Ma, Ca, Ka = self._project(J)
        return self.Ms + Ma, self.Cs + Ca, self.Ks + Ka

    def _project_forcing(self, f_sec):
        """The generalized force (N,) of section loads f_sec (2,) or (2, nq) per unit input."""
        if f_sec.ndim == 1:
            return jnp.einsum("a,ai->i", f_sec, self.s.astype(f_sec.dtype))
        # per station, inside the span integral
        return jnp.einsum("q,aq,qai->i", self.wR.astype(f_sec.dtype), f_sec, self.P.astype(f_sec.dtype))

    def matrices(self, t, C, omega, u_eta: UEta | None = None):
        """Total M, C, K (N, N) at t, with Theodorsen's C (complex) acting at omega (rad/s)."""
        return self._generalized(self.section(t, C, omega, u_eta))

    def A(self, t, C, omega, u_eta: UEta | None = None):
        """A(t) (2N, 2N) of xdot = A x + ..., x = [q, qd]."""
        return first_order(*self.matrices(t, C, omega, u_eta))

    def _forcing(self, J, f_sec):
        M, _, _ = self._generalized(J)
        gen_f = self._project_forcing(f_sec)
        return jnp.concatenate([jnp.zeros(self.n_dof, gen_f.dtype), jnp.linalg.solve(M.astype(gen_f.dtype), gen_f)])

    def _gust_loads(self, J, omega):
        """Section loads complex per rad of alpha_G = Re e^{i omega t} (its rate i omega)."""
        g, gd = self.stream.GUST_COLUMNS
        return J[..., g] + 1j * omega * J[..., gd]

    def b_gust(self, t, bin: BinAero, u_eta: UEta | None = None):
        """B(t) (2N,) complex: xdot = A x + Re[B e^{i omega t}] for alpha_G = cos(omega t) (rad)."""
        J = self.section(t, bin.C, bin.omega, u_eta, bin.S, bin.omega)
        return self._forcing(J, self._gust_loads(J, bin.omega))

    def field_force(self, t, bin: BinAero, w_s):
        """The generalized force (N,) complex of station gust velocities Re[w_s e^{i omega t}]
        (w_s (nq,) complex, m/s, up; omega = bin.omega, rad/s, of either sign, with C and S
        there: :func:`frequency_aero`): the body-fixed gust's loads with U_ref alpha_G
        replaced by w_s (lift a_c rho b U_s S w_s). :meth:`b_field` is its rate."""
        J = self.section(t, bin.C, bin.omega, None, bin.S, bin.omega)
        return self._project_forcing(self._gust_loads(J, bin.omega) * (w_s / self.u0))

    def b_field(self, t, bin: BinAero, w_s):
        """B(t) (2N,) complex: xdot = A x + Re[B e^{i omega t}] for the station gust
        velocities Re[w_s e^{i omega t}] (m/s) of :meth:`field_force`."""
        J = self.section(t, bin.C, bin.omega, None, bin.S, bin.omega)
        return self._forcing(J, self._gust_loads(J, bin.omega) * (w_s / self.u0))

    def mean_load(self, t, J):
        """The section loads of the deterministic inputs (theta0; a rotor's pitch, its
        rates and inflow) from the section Jacobian J at t (s) (``stream.mean_load``)."""
        return self.stream.mean_load(t, J)

    def b_mean(self, t):
        """B(t) (2N,) real: the rate the deterministic inputs give, with C on the motion at
        k_Om (the mean response's)."""
        J = self.section(t, self.C_Om, self.Om)
        return self._forcing(J, self.mean_load(t, J))


# ---------------------------------------------------------------- assembly


def station_radii(case: Case):
    """r_s (m, nq,): the rotation-axis distance of the classical quadrature stations."""
    xq = jnp.asarray(gauss_legendre(case.sizes.n_quad)[0])
    return case.rotor.hub_radius + case.blade.R * xq


def classical_rotor_limits(case: Case, *, rotational: bool = False) -> None:
    """This model's own limits of the classical forward flight of the rotor case ``case``,
    host side, before any compile (for any case, with ``aero.rotor.rotor_limits``:
    ``systems.build.check_classical_rotor``). rotational: whether the caller takes
    Rotor.turbulence = "rotational" (``periodic.classical_rotational``). InputError
    naming the parameter."""
    if case.rotor.turbulence != "body-fixed" and not rotational:
        raise InputError("Rotor.turbulence", case.rotor.turbulence, "'body-fixed' for the body-fixed classical "
                         "route (the rotationally sampled field is periodic.classical_rotational's)")
    if case.classical.gust_force != "u-u0":
        raise InputError("Classical.gust_force", case.classical.gust_force, "'u-u0' for a rotor case (the "
                         "gust is a velocity, w_G = U_ref alpha_G or the field's w_s: lift a_c rho b U_s w)")


def assemble_classical(strip: Strip, stream: PulsatingStream | RotorStream) -> ClassicalSystem:
    """The classical system of ``strip`` in ``stream`` (the air density is the strip's).
    Differentiable in every leaf of both."""
    S, s = span_gram(strip)
    z = jnp.zeros_like(strip.c_w)
    outputs = jnp.stack([jnp.concatenate([strip.c_w, z]), jnp.concatenate([strip.c_p, z]),
                         jnp.concatenate([z, strip.c_w]), jnp.concatenate([z, strip.c_p])])
    return ClassicalSystem(Ms=strip.M, Cs=strip.C, Ks=strip.K, S=S, s=s, outputs=outputs, rho=jnp.asarray(strip.rho),
                           b=jnp.asarray(strip.b), a=jnp.asarray(strip.a), lift_slope=jnp.asarray(strip.lift_slope),
                           P=strip.P, wR=strip.R * strip.wq, stream=stream, n_dof=strip.n_dof)


def frequency_aero(system: ClassicalSystem, omega) -> BinAero:
    """C and S at one input frequency omega (rad/s, scalar, of either sign; traceable)
    for every station, k = |omega| b / U (U the stream's mean speed there): a real input
    Re[X e^{i omega t}] with omega < 0 meets C(-k) = conj C(k), S(-k) = conj S(k) (the
    transfer functions of real systems), and omega = 0 the steady C = S = 1 (no division
    by 0, no NaN in a derivative)."""
    k = jnp.abs(omega) * system.b / system.stream.speed
    pos = k > 0
    ks = jnp.where(pos, k, 1.0)
    C = jnp.where(pos, theodorsen(ks), 1.0 + 0j)
    S = jnp.where(pos, sears(ks), 1.0 + 0j)
    neg = omega < 0
    return BinAero(omega=omega, C=jnp.where(neg, jnp.conj(C), C), S=jnp.where(neg, jnp.conj(S), S))


def quadrature_semichord(case: Case):
    """b (m) as the classical model takes it: the scalar of one section, or (nq,) at
    the quadrature stations (``systems.strip.section_stations``)."""
    return section_stations(case.blade, case.sizes)[0]


def u_eta_components(case: Case, key, r) -> UEta:
    """Realization r of the longitudinal turbulence (Shinozuka, docs/model.md section 4):
    the u_eta bins of ``turbulence.spectra.bins_from_gust(case.gust, u0)``
    (case.gust.u_eta_bins components on [0, u_eta_band_hz], PSD flat
    (u_eta_rms_ratio u0)^2 / u_eta_f_hi_hz on [0, u_eta_f_hi_hz] and zero above),
    amplitudes sqrt(2 G df); phases from
    ``turbulence.synthesis.realization_phases(key, r, n, STREAM_U_ETA)``.
    """
    g, flow, b = case.gust, case.flow, quadrature_semichord(case)
    _, bins = bins_from_gust(g, flow.u0)
    # only the bins with a part in the band [0, u_eta_f_hi_hz] (the rest carry nothing);
    # their lower edges as ``flat_band`` computes them
    on = np.flatnonzero(bins.f_lo_hz + np.arange(bins.n_bins) * bins.df_hz < g.u_eta_f_hi_hz)
    amp = bins.amplitudes()[on]
    phase = realization_phases(key, r, g.u_eta_bins, STREAM_U_ETA)[on]
    nu = 2.0 * jnp.pi * jnp.asarray(bins.f_hz[on])
    nu_ = nu if jnp.ndim(b) == 0 else nu[:, None]  # (n, nq) where b varies along the span
    C_own = theodorsen(nu_ * b / flow.u0)
    C_plus = theodorsen((nu_ + flow.omega) * b / flow.u0)
    return UEta(nu=nu, amp=amp, phase=phase, C_own=C_own, C_plus=C_plus)



def _taylor_in_u(f):
    """(f(0), f'(0), f''(0)/2) of a function f(U) of the stream speed U: f itself where
    f is a polynomial of degree <= 2 in U (forward-mode derivatives, exact)."""
    def value_and_slope(u):
        return jax.jvp(f, (u,), (jnp.ones_like(u),))

    (f0, f1), (_, f2) = jax.jvp(value_and_slope, (jnp.zeros(()),), (jnp.ones(()),))  # one nested pass
    return f0, f1, 0.5 * f2


def stage_tables(sys, bins: BinAero, ts):
    """A(t) (n_bins, *ts.shape, 2N, 2N) real and b_gust(t) (n_bins, *ts.shape, 2N) complex
    of every bin at the times ts (s, any shape): ``sys.A(t, bin.C, bin.omega)`` and
    ``sys.b_gust(t, bin)`` of a :class:`ClassicalSystem` (either stream), the same
    numbers to rounding,
    evaluated together (vectorized, for ``periodic.steady.periodic_steady_state_stages``).
    :func:`bin_table` once per bin."""
    return jax.vmap(bin_table(sys, bins, ts))(bins)


def bin_table(sys, bins: BinAero, ts):
    """The function bin -> (A (*ts.shape, 2N, 2N), b_gust (*ts.shape, 2N)) of one bin
    (a :class:`BinAero` of one bin; ``bins`` gives the shapes) at the times ts, with
    everything that does not depend on the bin computed once, here.

    The section loads are linear in the bin's transfer values (C = F + iG acting as
    F x + (G/omega) xdot, S likewise on alpha_G), with coefficients that depend on time
    through the stream speed U(t) alone, as a polynomial of degree <= 2 (the
    circulatory lift a_c rho b U_s q, U_s = U or a station's offset + U; U^2 with the
    "u2" gust force). So the section Jacobian is J(t) = J_0(t) + sum_p U(t)^p X_p(bin):
    J_0 (no C, no S) is projected on the modes once per time, each bin's X_p (by exact
    forward-mode derivatives) once per bin, and only the sums and one linear solve
    (M^-1 [K, C, force]) are taken per bin and time (tests/systems/test_classical_stages.py
    checks them against ``sys.A``, ``sys.b_gust``).

    A rotor stream's stations in reversed flow (sign s_q(t) = sgn U_s = -1) change the
    circulatory loads, which are affine in each station's sign
    (``aero.classical.circulatory_loads``): the bin part is then
    X(t) = X_+(U) + sum_q (s_q(t) - 1) E_q(U), X_+ the forward-flow part above and E_q
    station q's slope in its sign, projected station by station (zero, bit for bit, where
    every station is in forward flow)."""
    flat = jnp.reshape(ts, (-1,))
    st = jax.vmap(sys.stream_at)(flat)
    U = st[0]
    zc = jnp.zeros(bins.C.shape[1:], complex)
    zs = jnp.zeros(bins.S.shape[1:], complex)
    J0 = jax.vmap(lambda s: sys.section_at(s, zc, 1.0, zs, 1.0))(st)  # C = S = 0: (n_t, 2, [nq,] ncols)
    g, gd = sys.stream.GUST_COLUMNS
    M0, C0, K0 = jax.vmap(sys._project)(J0)
    fg0 = jax.vmap(sys._project_forcing)(J0[..., g])
    fgd0 = jax.vmap(sys._project_forcing)(J0[..., gd])
    # the other stream terms: the bin part does not depend on them (in forward flow; the signs below)
    ref = sys.stream.forward(tuple(x[0] for x in st))

    def bin_part(u, dc, ds, stream):  # the bin part of J per unit (real or imaginary) transfer value
        return jax.jvp(lambda c, s: sys.section_at((u,) + stream[1:], c, 1.0, s, 1.0), (zc, zs), (dc, ds))[1]

    def part(dc, ds):  # (3, ...) powers of U
        return jnp.stack(_taylor_in_u(lambda u: bin_part(u, dc, ds, ref)))

    def sign_part(dc, ds):  # its slope in each station's sign, at forward flow (affine: exact)
        one = jnp.ones_like(ref[-1])

        def f(u):
            return jax.jvp(lambda sg: bin_part(u, dc, ds, sys.stream.with_sign(ref, sg)), (one,), (one,))[1]

        return jnp.stack(_taylor_in_u(f))

    one_c, one_s = jnp.ones_like(zc), jnp.ones_like(zs)
    # F, G/omega of C, of S: the four unit transfer values, one vmapped pass
    units = (jnp.stack([one_c, 1j * one_c, zc, zc]), jnp.stack([zs, zs, one_s, 1j * one_s]))
    D = jax.vmap(part)(*units)  # (4, 3, 2, [nq,] ncols)
    if sys.stream.REVERSES:
        E = jax.vmap(sign_part)(*units)
        rev = jax.vmap(sys.stream.reversal)(st)  # (n_t, nq): s_q(t) - 1

    def transfer(h, omega):  # apply_transfer's coefficients (F, G/omega), G/omega dropped at omega = 0
        zero = omega == 0.0
        return jnp.real(h), jnp.where(zero, 0.0, jnp.imag(h) / jnp.where(zero, 1.0, omega))

    def expand(c):  # (nq,) or () coefficients over J's station axis
        return c[..., None] if c.ndim == 0 else c[None, :, None]

    def one_bin(bi):
        coef = (*transfer(bi.C, bi.omega), *transfer(bi.S, bi.omega))
        X = sum(expand(c)[None] * d for c, d in zip(coef, D))  # (3, 2, [nq,] ncols)
        Mp, Cp, Kp = jax.vmap(sys._project)(X)
        fp = jax.vmap(sys._project_forcing)(X[..., g] + 1j * bi.omega * X[..., gd])  # (3, N)
        Up = jnp.stack([jnp.ones_like(U), U, U * U], axis=1)  # (n_t, 3)
        M = sys.Ms + M0 + jnp.einsum("tp,pij->tij", Up, Mp)
        C = sys.Cs + C0 + jnp.einsum("tp,pij->tij", Up, Cp)
        K = sys.Ks + K0 + jnp.einsum("tp,pij->tij", Up, Kp)
        f = fg0 + 1j * bi.omega * fgd0 + Up.astype(complex) @ fp
        if sys.stream.REVERSES:
            Xr = sum(expand(c)[None] * e for c, e in zip(coef, E))  # (3, 2, nq, ncols)
            Mr, Cr, Kr = jax.vmap(sys._project_stations)(Xr)  # (3, nq, N, N)
            fr = jax.vmap(sys._project_forcing_stations)(Xr[..., g] + 1j * bi.omega * Xr[..., gd])  # (3, nq, N)
            W = Up[:, :, None] * rev[:, None, :]  # (n_t, 3, nq)
            M = M + jnp.einsum("tpq,pqij->tij", W, Mr)
            C = C + jnp.einsum("tpq,pqij->tij", W, Cr)
            K = K + jnp.einsum("tpq,pqij->tij", W, Kr)
            f = f + jnp.einsum("tpq,pqi->ti", W.astype(complex), fr)
        return M, C, K, f

    n = sys.n_dof
    nt = flat.shape[0]
    top = jnp.broadcast_to(jnp.concatenate([jnp.zeros((n, n)), jnp.eye(n)], axis=1), (nt, n, 2 * n))

    def table(bi):
        M, C, K, f = one_bin(bi)  # (n_t, ...)
        # one linear solve for A's rows and the force's, every time at once (systems.linsolve)
        sol = batched_solve(M, jnp.concatenate([K, C, jnp.real(f)[..., None], jnp.imag(f)[..., None]], axis=-1))
        A = jnp.concatenate([top, -sol[..., : 2 * n]], axis=-2)
        b = jnp.concatenate([jnp.zeros((nt, n), complex), sol[..., 2 * n] + 1j * sol[..., 2 * n + 1]], axis=-1)
        shape = jnp.shape(ts)
        return A.reshape(shape + A.shape[-2:]), b.reshape(shape + b.shape[-1:])

    return table


