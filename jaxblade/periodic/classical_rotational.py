"""The classical blade in forward flight driven by the rotationally sampled (blade-fixed)
turbulence field (docs/model.md, "The classical blade in the rotationally sampled
field"): methods 'classical-exact' and 'classical-tf' on a rotor case with
Rotor.turbulence = "rotational".

The field is the one of :mod:`jaxblade.periodic.rotational` (the polar grid of
:mod:`jaxblade.turbulence.rotational`, components m with wavenumbers k_m and variances
G_m), sampled at the classical model's quadrature stations s (radius r_s,
``systems.classical.station_radii``), not at the ONERA elements:

    w_s(t) = sum_m Re[sqrt(2 G_m) e^{i Phi_m} sum_{|n|<=N} H[m, n, s] e^{i omega_mn t}],
    omega_mn = omega0_m + n Omega_R,   omega0_m = -k1_m V.

The classical model takes Theodorsen's C and Sears' S at the input's frequency
(C acting as F x + (G/omega) xdot), so the input is split into its frequencies: one
pair (m, n) is the classical rotor system (``systems.classical``) with C and S at
k_s = |omega_mn| b / a_s per station (conjugated for omega_mn < 0, 1 at omega_mn = 0:
``frequency_aero``) driven by the station gusts Re[H[m, n, s] e^{i omega_mn t}]
(``ClassicalSystem.b_field``: the body-fixed gust's loads with U_ref alpha_G
replaced by the station's velocity). Its periodic steady state p_mn (classical-exact:
``periodic_steady_state``; classical-tf: ``response_from_rest``, the paper's way) gives
the tip responses y_mn(t) = c p_mn(t) e^{i omega_mn t}; the harmonics of one component
share its phase Phi_m, so y_m = sum_n y_mn, and the phases being independent the
variance is sum_m G_m |y_m(t)|^2 (``variance_from_responses`` with the weights G_m).

Each pair's system is assembled by the classical rotor system's own functions
(``matrices``, ``field_force``). Where no quadrature station meets reversed flow, at
2 TRIG_DEGREE + 1 azimuths only: for a fixed frequency the generalized M, C, K and the
generalized gust force are then trigonometric polynomials of degree 2 in
psi = Omega_R t (the stream U = u0 + u_s sin psi and Udot = u_s Omega_R cos psi enter
linearly, times U_s or the radial flow's C_Om[V_r] at most), so they are interpolated
exactly from those samples (the tests check A(t) and B(t) against the system's at other
instants to rounding); A(t) = first_order(M, C, K) and B(t) = [0; M^{-1} f] are then
formed at every step. This is what makes a pair cost about the propagation of its
state, not 1500 section Jacobians. Where a station meets reversed flow somewhere in the
revolution (r_s < mu_R R_tip: U_s = Omega_R r_s + mu_R Omega_R R_tip sin psi < 0 on an
arc, :func:`meets_reversed_flow`), its circulatory lift goes with U_s |U_s| and its
aerodynamic centre to the three-quarter chord there (docs/model.md "The classical blade
in reversed flow"): M, C, K and the force are then not trigonometric polynomials (the
interpolation was 21 % off in A(t) at mu_R 0.25 with the root on the axis), and they
are evaluated directly at every step time instead (``pair_tables``' ``direct``; the
plan's ``reversed_flow`` decides, host side), a section Jacobian a time.

Truncations (each reported in the result's info["rotational"]):
- the field grid (``rotational.rotational_plan``: tail above kappa_max, the correlation's
  error out to the memory's separation) and the harmonics |n| <= N (harmonic_tol), as
  the ONERA route, at the stations;
- the pairs: a pair whose input variance G_m |H[m, n, s]|^2 is small at every station
  is dropped, the smallest first, as long as every station's dropped input variance
  stays below pair_tol of the grid's variance. By Neumann's identity
  (sum_n J_n^2 = 1) each station's exact input variance is the grid's, sum_m G_m, so
  what the kept pairs leave out is known exactly: ``input_dropped_fraction`` per
  station (the harmonics' and the pairs' together);
- time steps: h (omega_model + omega_max) <= H_LAMBDA (the body-fixed rule with the
  fastest kept pair's |omega_mn| for the gust band's top; at least
  DEFAULT_STEPS_PER_PERIOD a period).

Stability. The classical model puts C(omega) on the motion as F x + (G/omega) xdot, a
realization exact for motion at omega only. Its homogeneous system at a frequency far
below the blade's modes is not the blade's: G(k)/omega ~ (b/a_s) ln k grows without
bound as omega -> 0 (at omega = 0 exactly, C = 1 and the term is absent), and for the
paper's rotating blade the frozen system is unstable below about 0.5 rad/s, in hover
too, where the response at omega is still the classical frequency response. The
rotationally sampled field puts most of its variance there (omega0_m = -k1_m V with
k1 ~ 1/L). So the verdict of stability is the body-fixed route's (C at the case's
gust bins, 0.5 Hz and up, which span the blade's modes); each pair's periodic
solution (the unique T-periodic p, harmonic balance) is taken whatever its own
frozen system's multipliers, which are reported (``pairs_unstable_realization``, the
input variance they carry, their largest |omega|); classical-tf integrates from rest
the pairs whose frozen system is stable and settles within max_cycles (predicted from
its multipliers; the others would grow, or not reach a steady state) and takes the
periodic solution of the rest (``pairs_periodic_solution``).

The pairs run in chunks of ``chunk`` (vmapped, one compiled program for every chunk),
so memory is bounded by the chunk (``limits.classical_rotational_estimate``, checked
before anything is compiled).

Differentiable (:func:`classical_rotational_curves`, classical-exact; forward mode only
for classical-tf's settling loop) in every leaf of the case but the station radii of
the field sampling (H is a Bessel table built on the host): Rotor.sigma_w and
length_scale through G_m, Rotor.speed and advance_ratio through omega_mn and the
system.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from ..compiled import jitted
from ..aero.rotor import tip_radius
from ..checks import choice, integer, number
from ..errors import InputError
from ..integrate.maps import METHODS
from ..integrate.timegrid import highest_frequency_hz
from ..limits import DIRECT_TIME_BLOCK, blame, check_resources, classical_rotational_estimate
from ..systems.classical import first_order, frequency_aero, station_radii
from ..systems.build import check_classical_rotor, classical_parts, classical_system, rotor_case
from ..turbulence.rotational import field_grid
from .exact import check_periodic, classical_mean_response, classical_multipliers
from .floquet import confirmed_stable, floquet_multipliers, growth_rate, monodromy_stages
from .responses import DEFAULT_STEPS_PER_PERIOD, check_grid, sample_grid_over_pi, variance_from_responses, \
    variance_result
from .rotational import DEFAULT_HARMONIC_TOL, MEMORY_DECAY, correlation_error, field_weights, rotational_plan
from .steady import periodic_steady_state_stages, response_from_rest, stage_times
from .timefreq import check_settling, contraction_cycles
from .stepcount import H_LAMBDA

__all__ = ["ClassicalRotationalPlan", "classical_rotational_plan", "meets_reversed_flow", "pair_functions",
           "pair_tables", "pair_responses",
           "pair_multipliers", "classical_rotational_curves", "classical_rotational_variance", "DEFAULT_PAIR_TOL",
           "DEFAULT_CHUNK", "TRIG_DEGREE"]

#: Each station's input variance the dropped pairs may carry, a fraction of the grid's
#: (on top of the harmonic truncation's DEFAULT_HARMONIC_TOL).
DEFAULT_PAIR_TOL = 1e-4
#: Pairs a chunk (vmapped; one compiled program for every chunk).
DEFAULT_CHUNK = 64
#: The degree in psi of the generalized matrices and gust force at a fixed frequency.
TRIG_DEGREE = 2

_METHOD_NAMES = ("classical-exact", "classical-tf")


class ClassicalRotationalPlan:
    """The host-side part of the method (concrete; hashable by identity, a static argument
    of ``jitted``): ``field``, the :class:`jaxblade.periodic.rotational.RotationalPlan`
    at the station radii (grid, N, H (n, 2N + 1, nq), the harmonic truncation's dropped
    variance per station); the kept pairs, component ``comp`` (P,) and harmonic number
    ``harmonic`` (P,) (in component order), and their station amplitudes ``H``
    (P, nq) complex (an argument of the curves, too large for a constant); pair_tol;
    pairs_total = n (2N + 1); ``input_dropped`` (nq,) (m/s)^2, each station's input
    variance the kept pairs leave out (grid variance minus theirs: harmonics and pairs
    together); omega_max (rad/s): the fastest kept pair's |omega_mn| at the case's V;
    reversed_flow (bool): whether a quadrature station meets reversed flow at the plan's
    case (:func:`meets_reversed_flow`), so that the pairs' systems are evaluated at
    every step time, not interpolated (module docstring)."""

    def __init__(self, *, field, comp, harmonic, H, pair_tol, input_dropped, omega_max, kappa=None,
                 reversed_flow=False):
        self.field, self.comp, self.harmonic, self.H = field, comp, harmonic, H
        self.pair_tol, self.input_dropped, self.omega_max = pair_tol, input_dropped, omega_max
        self.reversed_flow = bool(reversed_flow)
        self.kappa = kappa  # (P,) rad/m: each pair's component's |k|
        self.field_weights = None  # G_m (n,) (m/s)^2 at the plan's sigma_w, L (NumPy)

    @property
    def n_pairs(self) -> int:
        return int(self.comp.size)

    @property
    def pairs_total(self) -> int:
        return self.field.n_components * (2 * self.field.n_harmonics + 1)

    @property
    def k1(self):
        """k1 (rad/m) of each kept pair's component, (P,): exactly 0 where the grid's
        kappa cos(theta) is the rounding of cos(pi/2) (below 1e-12 kappa), so that a
        wavevector across the flight gives the hub a steady gust (omega = 0, where C
        acts as C(0) = 1, not at a frequency of 1e-16 rad/s)."""
        k1 = self.field.k1[self.comp]
        kappa = np.hypot(k1, 0.0) if self.kappa is None else self.kappa
        return np.where(np.abs(k1) < 1e-12 * kappa, 0.0, k1)


def classical_rotational_plan(case, *, harmonic_tol: float = DEFAULT_HARMONIC_TOL,
                              pair_tol: float = DEFAULT_PAIR_TOL, max_separation=None, shells=None,
                              **shell_kw) -> ClassicalRotationalPlan:
    """The :class:`ClassicalRotationalPlan` of a concrete rotor case (``rotor_case``'s):
    the field plan at the station radii (``rotational.rotational_plan``, its
    harmonic_tol, max_separation, shells and shell_kw), then the pairs kept for pair_tol
    (module docstring: the smallest input variances dropped first while every
    station's dropped sum stays <= pair_tol of the grid's variance). Host side."""
    tol = number("pair_tol", pair_tol, lo=0.0, hi=0.5, allowed="a fraction in [0, 0.5] of the field's variance")
    rot = case.rotor
    radii = np.asarray(station_radii(case), dtype=float)
    field = rotational_plan(case, max_separation=max_separation, harmonic_tol=harmonic_tol, shells=shells,
                            radii=radii, **shell_kw)
    G = np.asarray(field_weights(rot, field))
    H = field.H  # (n, 2N + 1, nq)
    nh = H.shape[1]
    var = (G[:, None, None] * np.abs(H) ** 2).reshape(-1, radii.size)  # (n (2N+1), nq) input variance a pair
    order = np.argsort(np.max(var, axis=1), kind="stable")
    cum = np.max(np.cumsum(var[order], axis=0), axis=1)  # nondecreasing: the worst station's dropped sum
    n_drop = int(np.searchsorted(cum > tol * field.grid_variance, True)) if G.sum() > 0 else var.shape[0]
    kept = np.sort(order[n_drop:])
    comp, harmonic = kept // nh, kept % nh - field.n_harmonics
    Hp = H.reshape(-1, radii.size)[kept]
    input_dropped = np.clip(field.grid_variance - G[comp] @ np.abs(Hp) ** 2, 0.0, None)
    Om = float(rot.speed)
    V = float(rot.forward_speed(float(tip_radius(case))))
    om = -field.k1[comp] * V + harmonic * Om
    kappa = np.asarray(field.shells["kappa"])[field.shell_index][comp]
    plan = ClassicalRotationalPlan(field=field, comp=comp, harmonic=harmonic, H=Hp, pair_tol=tol,
                                   input_dropped=input_dropped,
                                   omega_max=float(np.max(np.abs(om))) if om.size else 0.0, kappa=kappa,
                                   reversed_flow=meets_reversed_flow(case))
    plan.field_weights = G
    return plan


def meets_reversed_flow(case) -> bool:
    """Whether a classical quadrature station of the concrete rotor case ``case`` meets
    reversed flow somewhere in the revolution: U_s = Omega_R r_s + mu_R Omega_R R_tip
    sin psi < 0 at some psi, i.e. r_s < mu_R R_tip (``station_radii``; Omega_R > 0).
    Host side: it decides, before any trace, whether the pairs' systems are interpolated
    in psi (False) or evaluated at every step time (True; module docstring)."""
    rot = case.rotor
    radii = np.asarray(station_radii(case), dtype=float)
    return bool(np.any(radii < float(rot.advance_ratio) * float(tip_radius(case))))


def _trig_basis(psi):
    """[1, cos psi, sin psi, ..., cos d psi, sin d psi] (2d + 1,) at psi (rad), d = TRIG_DEGREE."""
    h = jnp.arange(1, TRIG_DEGREE + 1)
    return jnp.concatenate([jnp.ones((1,)), jnp.stack([jnp.cos(h * psi), jnp.sin(h * psi)], axis=1).ravel()])


_NT = 2 * TRIG_DEGREE + 1
# the samples' basis matrix is invertible (equispaced points, degree d, 2d + 1 samples)
_PSI_SAMPLES = 2.0 * np.pi * np.arange(_NT) / _NT
# in NumPy: a JAX computation at import would start the XLA backend before jax.distributed
_BASIS_INV = np.linalg.inv(np.concatenate(
    [np.ones((_NT, 1)), np.stack([np.cos(np.outer(_PSI_SAMPLES, np.arange(1, TRIG_DEGREE + 1))),
                                  np.sin(np.outer(_PSI_SAMPLES, np.arange(1, TRIG_DEGREE + 1)))], axis=2).reshape(_NT, -1)],
    axis=1))


def _pair_system_at(system, bin, w_s, t):
    """One pair's M, C, K stacked (3, N, N) and generalized gust force (N,) complex at
    t (s), by the system's own functions (C and S of ``bin``, station gusts w_s)."""
    M, C, K = system.matrices(t, bin.C, bin.omega)
    return jnp.stack([M, C, K]), system.field_force(t, bin, w_s)


def _direct_tables(system, bin, w_s, times):
    """:func:`_pair_system_at` at every time (s, (n_t,)): (n_t, 3, N, N), (n_t, N), in
    blocks of DIRECT_TIME_BLOCK times (lax.map over the blocks), so that a chunk's
    section Jacobians in memory are a block's, not the period's."""
    n_t = times.shape[0]
    blk = min(n_t, DIRECT_TIME_BLOCK)
    pad = (-n_t) % blk
    tb = jnp.concatenate([times, jnp.broadcast_to(times[-1:], (pad,))]).reshape(-1, blk)
    mck, f = jax.lax.map(lambda ts: jax.vmap(lambda t: _pair_system_at(system, bin, w_s, t))(ts), tb)
    return mck.reshape((-1,) + mck.shape[2:])[:n_t], f.reshape((-1,) + f.shape[2:])[:n_t]


def _pair_coefficients(system, omega, w_s):
    """The trigonometric coefficients (2 TRIG_DEGREE + 1, ...) of one pair's M, C, K
    (stacked, (., 3, N, N)) and gust force ((., N) complex), and its BinAero, from the
    system's own functions at 2 TRIG_DEGREE + 1 azimuths (module docstring)."""
    bin = frequency_aero(system, omega)
    ts = jnp.asarray(_PSI_SAMPLES) / system.Om
    mck, f = jax.vmap(lambda t: _pair_system_at(system, bin, w_s, t))(ts)  # (n_t, 3, N, N), (n_t, N)
    inv = jnp.asarray(_BASIS_INV)
    return jnp.einsum("hj,jabc->habc", inv, mck), jnp.einsum("hj,ja->ha", inv.astype(f.dtype), f), bin


def pair_tables(system, omega, w_s, times, *, direct: bool):
    """A (n_t, 2N, 2N) and B (n_t, 2N) complex of one pair (:func:`pair_functions`) at the
    times (s, (n_t,); ``steady.stage_times``), by one real solve M^-1 [K, C, Re f, Im f]
    per time: the tables ``steady.periodic_steady_state_stages`` and
    ``steady.response_from_rest`` read. direct (static): M, C, K and f evaluated at each
    time by the system's own functions (True: exact in reversed flow, a section Jacobian
    a time) or interpolated in psi from 2 TRIG_DEGREE + 1 azimuths (False: exact only
    where no station meets reversed flow, :func:`meets_reversed_flow`). Traceable."""
    if direct:
        mck, f = _direct_tables(system, frequency_aero(system, omega), w_s, times)
        M, C, K = jnp.moveaxis(mck, 1, 0)
    else:
        c_mck, c_f, _ = _pair_coefficients(system, omega, w_s)
        basis = jax.vmap(_trig_basis)(system.Om * times)  # (n_t, 2 d + 1)
        M, C, K = jnp.moveaxis(jnp.einsum("th,habc->tabc", basis, c_mck), 1, 0)
        f = jnp.einsum("th,ha->ta", basis.astype(c_f.dtype), c_f)
    X = jnp.linalg.solve(M, jnp.concatenate([K, C, jnp.real(f)[..., None], jnp.imag(f)[..., None]], axis=-1))
    n = system.n_dof
    top = jnp.broadcast_to(jnp.concatenate([jnp.zeros((n, n)), jnp.eye(n)], axis=1), (times.shape[0], n, 2 * n))
    A = jnp.concatenate([top, -X[..., :2 * n]], axis=1)
    b = jnp.concatenate([jnp.zeros((times.shape[0], n), complex), X[..., 2 * n] + 1j * X[..., 2 * n + 1]], axis=1)
    return A, b


def pair_functions(system, omega, w_s, *, direct: bool):
    """(A_fn, b_fn, bin) of one pair: A(t) (2N, 2N) and B(t) (2N,) complex of
    xdot = A x + Re[B e^{i omega t}] for the station gusts Re[w_s e^{i omega t}]
    (w_s (nq,) complex, m/s; omega rad/s, of either sign), C and S at omega
    (``frequency_aero``), from the system's M, C, K and gust force: at each t (direct,
    static: True; ``ClassicalSystem.A``, ``b_field``) or interpolated from
    2 TRIG_DEGREE + 1 azimuths (False; exact only where no station meets reversed flow;
    module docstring). Traceable."""
    if direct:
        bin = frequency_aero(system, omega)
        return (lambda t: system.A(t, bin.C, bin.omega)), (lambda t: system.b_field(t, bin, w_s)), bin
    c_mck, c_f, bin = _pair_coefficients(system, omega, w_s)
    n = system.n_dof

    def mats(t):
        return jnp.einsum("h,habc->abc", _trig_basis(system.Om * t), c_mck)

    def A_fn(t):
        M, C, K = mats(t)
        return first_order(M, C, K)

    def b_fn(t):
        M = mats(t)[0]
        f_t = jnp.einsum("h,ha->a", _trig_basis(system.Om * t).astype(c_f.dtype), c_f)
        return jnp.concatenate([jnp.zeros(n, f_t.dtype), jnp.linalg.solve(M.astype(f_t.dtype), f_t)])

    return A_fn, b_fn, bin


def _pair_omega(case, k1, harmonic):
    """omega_mn = -k1 V + n Omega_R (rad/s) of pairs (k1 rad/m, n)."""
    rot = case.rotor
    V = rot.forward_speed(tip_radius(case))
    return -k1 * V + harmonic * rot.speed


def pair_responses(case, k1, harmonic, w, *, n_azimuth: int, steps_per_azimuth: int, direct: bool,
                   method: str = "rk4", from_rest: bool = False, tol: float = 1e-8, max_cycles: int = 2000):
    """Tip responses y (B, n_azimuth, 4) complex of B pairs (k1 (B,) rad/m of their
    component, harmonic (B,) their n, w (B, nq) complex their station amplitudes, m/s),
    at t_k = k T / n_azimuth, per m/s of the component's amplitude: the steady
    y_mn = c p e^{i omega_mn t}. Then, periodic steady state: (y, largest |multiplier|
    (B,)); from rest (``response_from_rest``, RK4 in real time to ``tol``): (y, cycles
    (B,), error estimate (B,), settled (B,)). direct (static): the pairs' systems at
    every step time (:func:`pair_tables`; True wherever :func:`meets_reversed_flow` of
    the case is). case: ``rotor_case``'s. Pure."""
    system = classical_system(case)
    T = system.T
    n_steps = n_azimuth * steps_per_azimuth
    ts = T * jnp.arange(n_azimuth) / n_azimuth
    out = system.outputs

    times = stage_times(0.0, T, n_steps, "rk4" if from_rest else method)

    def one(kk, nn, ww):
        om = _pair_omega(case, kk, nn)
        # A and B at every stage time once (one solve a time), read by the loop and every cycle
        A_tab, b_tab = pair_tables(system, om, ww, times, direct=direct)
        if from_rest:
            r = response_from_rest(None, None, om, T, n_steps, n_out=n_azimuth, tol=tol, max_cycles=max_cycles,
                                   observe=lambda z: jnp.abs(z @ out.T.astype(z.dtype)) ** 2,
                                   tables=(A_tab, b_tab))
            p, extra = r["p"], (r["cycles"], r["error_estimate"], r["settled"])
        else:
            ss = periodic_steady_state_stages(A_tab, b_tab, om, T, n_out=n_azimuth, method=method)
            p, extra = ss.p, (jnp.max(jnp.abs(ss.multipliers)),)
        y = (p @ out.T.astype(p.dtype)) * jnp.exp(1j * om * ts)[:, None]
        return (y,) + extra

    return jax.vmap(one)(k1, harmonic, w)


def _chunks(plan, chunk, idx=None):
    """The pairs ``idx`` (default all kept) padded to whole chunks: (k1, harmonic, H) as
    (n_chunks, chunk, ...) NumPy arrays (padding: zero amplitudes, harmonic 0)."""
    idx = np.arange(plan.n_pairs) if idx is None else np.asarray(idx)
    P = idx.size
    chunk = max(1, min(int(chunk), P))
    n_chunks = max(1, -(-P // chunk))
    pad = n_chunks * chunk - P
    k1 = np.concatenate([plan.k1[idx], np.zeros(pad)]).reshape(n_chunks, chunk)
    nh = np.concatenate([plan.harmonic[idx].astype(float), np.zeros(pad)]).reshape(n_chunks, chunk)
    H = np.concatenate([plan.H[idx], np.zeros((pad, plan.H.shape[1]), complex)]).reshape(n_chunks, chunk, -1)
    return k1, nh, H


def classical_rotational_curves(case, H, *, plan: ClassicalRotationalPlan, n_azimuth: int = 100,
                                steps_per_azimuth: int = 5, chunk: int = DEFAULT_CHUNK, method: str = "rk4",
                                from_rest: bool = False, tol: float = 1e-8, max_cycles: int = 2000):
    """The variance curves (dict of (n_azimuth,) arrays as
    :func:`jaxblade.periodic.responses.variance_from_responses`) at t_k = k T / n_azimuth
    of the classical blade in the field of ``plan`` (H: plan.H (P, nq)), plus
    'multipliers' (P,) the largest |rho| of each pair's system (periodic steady state)
    or 'settled' (P,) (from rest). Pure (the chunks in a Python loop: for a traced call
    on a few pairs; :func:`classical_rotational_variance` runs the chunks compiled once)
    and differentiable (reverse mode for the periodic steady state, forward mode from
    rest); no checks. case: ``rotor_case``'s. The pairs' systems are interpolated in psi
    or evaluated at every step time as plan.reversed_flow says (the plan's case's
    reversed flow: a case traced about it must not bring a station into reversed flow
    that the plan's does not have there)."""
    k1, nh, _ = _chunks(plan, chunk)
    P = plan.n_pairs
    Hc = jnp.concatenate([jnp.asarray(H), jnp.zeros((k1.size - P, H.shape[1]), complex)]).reshape(
        k1.shape + (H.shape[1],))

    def one_chunk(x):
        r = pair_responses(case, x[0], x[1], x[2], n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth,
                           direct=plan.reversed_flow, method=method, from_rest=from_rest, tol=tol,
                           max_cycles=max_cycles)
        return r[0], r[-1] if from_rest else r[1]

    # the chunks in turn (lax.map), never side by side: two batched LAPACK solves run
    # concurrently in one program deadlock on XLA's CPU thread pool (2 cores; this
    # function's Python loop over chunks did, in pytest and in CI)
    ys, extra = jax.lax.map(one_chunk, (jnp.asarray(k1), jnp.asarray(nh), Hc))
    ys, extra = ys.reshape((-1,) + ys.shape[2:]), extra.reshape(-1)
    y = ys[:P]
    ym = jax.ops.segment_sum(y, jnp.asarray(plan.comp), num_segments=plan.field.n_components)
    v = variance_from_responses(ym, field_weights(case.rotor, plan.field))
    v["settled" if from_rest else "multipliers"] = extra[:P]
    return v


#: The fewest cycles a response from rest runs (``steady.response_from_rest``'s min_cycles).
MIN_CYCLES = 3


def settle_cycles(rho, tol):
    """The cycles (float, inf where |rho| >= 1) a transient with per-cycle contraction rho
    (the pairs' largest multiplier moduli) takes to fall to tol: ln tol / ln rho, at least
    MIN_CYCLES (the settling rule's ``min_cycles``)."""
    return np.maximum(contraction_cycles(rho, tol), MIN_CYCLES)


def _chunk_cycles(cyc, chunk):
    """The mean cycles a pair runs when the pairs (in this order) run in chunks of ``chunk``,
    each chunk until its slowest has settled (plus the cycle the rule needs to see it)."""
    if cyc.size == 0:
        return 0.0
    total = sum(float(np.max(cyc[i:i + chunk]) + 1.0) * min(chunk, cyc.size - i) for i in range(0, cyc.size, chunk))
    return total / cyc.size


def _steps_per_azimuth(case, plan, n_azimuth, steps_per_azimuth):
    """The default step count: h (omega_model + omega_max) <= H_LAMBDA, at least
    DEFAULT_STEPS_PER_PERIOD a period (module docstring)."""
    if steps_per_azimuth is not None:
        return steps_per_azimuth
    T = 2.0 * math.pi / float(case.flow.omega)
    rate = 2.0 * math.pi * highest_frequency_hz(case)[0] + plan.omega_max
    need = max(DEFAULT_STEPS_PER_PERIOD, math.ceil(T * rate / H_LAMBDA))
    return -(-need // n_azimuth)


def pair_multipliers(case, k1, harmonic, w, *, n_azimuth: int, steps_per_azimuth: int, direct: bool,
                     method: str = "rk4"):
    """The largest Floquet multiplier modulus (B,) of B pairs' own homogeneous systems
    (:func:`pair_responses`' arguments; only A of the pairs' stage tables is used): RK4
    on A in real time, the scheme of the runs from rest (the periodic pass's p-frame
    multipliers agree to the scheme's error). What classical-tf predicts each pair's
    settling from before anything runs from rest. Pure."""
    system = classical_system(case)
    n_steps = n_azimuth * steps_per_azimuth
    times = stage_times(0.0, system.T, n_steps, method)

    def one(kk, nn, ww):
        A_tab, _ = pair_tables(system, _pair_omega(case, kk, nn), ww, times, direct=direct)
        return jnp.max(jnp.abs(floquet_multipliers(monodromy_stages(jnp.real(A_tab), system.T, method))))

    return (jax.vmap(one)(k1, harmonic, w),)


def _run_chunks(case, plan, chunk, idx=None, fn=None, **opts):
    """The pairs ``idx`` (default all kept) chunk by chunk (one compiled program of ``fn``,
    default :func:`pair_responses`): its outputs, by default the tip responses
    (len(idx), n_azimuth, 4) and extras (each (len(idx),)), NumPy."""
    idx = np.arange(plan.n_pairs) if idx is None else np.asarray(idx)
    k1, nh, H = _chunks(plan, chunk, idx)
    fn = jitted(pair_responses if fn is None else fn, **opts)
    out = []
    for c in range(k1.shape[0]):
        out.append([np.asarray(x) for x in fn(case, jnp.asarray(k1[c]), jnp.asarray(nh[c]), jnp.asarray(H[c]))])
    return [np.concatenate(x)[: idx.size] for x in zip(*out)]


def _component_responses(plan, y):
    """y_m = sum over each component's pairs of y_mn: (n, n_azimuth, 4) from (P, n_azimuth, 4)."""
    ym = np.zeros((plan.field.n_components,) + y.shape[1:], complex)
    np.add.at(ym, plan.comp, y)
    return ym


def _input_fraction(plan, idx):
    """The largest station share of the grid's variance that pairs idx carry (-)."""
    if len(idx) == 0 or plan.field.grid_variance <= 0:
        return 0.0
    G = np.asarray(plan.field_weights)
    return float(np.max(G[plan.comp[idx]] @ np.abs(plan.H[idx]) ** 2) / plan.field.grid_variance)


def classical_rotational_variance(case, method: str = "classical-exact", *, n_azimuth: int | None = None,
                                  steps_per_azimuth: int | None = None, integrator: str = "rk4",
                                  harmonic_tol: float = DEFAULT_HARMONIC_TOL, pair_tol: float = DEFAULT_PAIR_TOL,
                                  max_separation: float | None = None, chunk: int = DEFAULT_CHUNK,
                                  tol: float = 1e-8, max_cycles: int = 2000, **shell_kw):
    """'classical-exact' or 'classical-tf' (``method``) of a rotor case with
    Rotor.turbulence = "rotational": the classical blade's variance in the rotationally
    sampled field (module docstring) at n_azimuth (default 100) instants t_k = k T / n.
    The checks first (the case, the options, the resource estimate of
    ``limits.classical_rotational_estimate``: InputError before any compile), then the
    plan (harmonic_tol, pair_tol, max_separation, shell_kw: the field grid's), the
    stability verdict (the body-fixed route's: the classical system with C at the
    case's gust bins, UnstableSystemError, confirmed by step doubling; module
    docstring, "Stability"), then the pairs chunk by chunk (chunk pairs vmapped): their
    periodic steady states (``integrator`` 'rk4' or 'magnus4'); for classical-tf, the
    pairs' multipliers first (:func:`pair_multipliers`), then the responses from rest
    (RK4, to ``tol`` within ``max_cycles``) of every pair whose own frozen-frequency
    system is stable and settles within max_cycles (predicted from its multipliers,
    :func:`settle_cycles`; the work checked again with the pairs' own cycle counts before
    any run from rest), the others' periodic solutions (counted in info, with any pair
    that did not settle after all). The mean is the deterministic
    (pitch, inflow) response, ``exact.classical_mean_response``. info["rotational"]
    holds the truncations and the pairs' own multipliers."""
    choice("method", method, _METHOD_NAMES)
    choice("integrator", integrator, METHODS)
    from_rest = method == "classical-tf"
    if from_rest and integrator != "rk4":
        raise InputError("integrator", integrator, "'rk4' for classical-tf (the paper's RK4 from rest)")
    if from_rest:
        check_settling(tol, max_cycles)
    check_classical_rotor(case, rotational=True)
    case = rotor_case(case)
    check_periodic(case, method, "onera-mc")
    n_azimuth = 100 if n_azimuth is None else n_azimuth
    check_grid(n_azimuth, steps_per_azimuth)
    integer("chunk", chunk, lo=1, hi=100_000)
    plan = classical_rotational_plan(case, harmonic_tol=harmonic_tol, pair_tol=pair_tol,
                                     max_separation=max_separation, **shell_kw)
    spa = _steps_per_azimuth(case, plan, n_azimuth, steps_per_azimuth)
    n_steps = n_azimuth * spa
    T = 2.0 * math.pi / float(case.flow.omega)
    est = classical_rotational_estimate(plan.n_pairs, n_steps, case.sizes.n_dof, case.sizes.n_quad,
                                        min(chunk, max(plan.n_pairs, 1)), from_rest=from_rest,
                                        n_components=plan.field.n_components, n_azimuth=n_azimuth,
                                        direct=plan.reversed_flow)
    sizes = {"pair_tol": (pair_tol, DEFAULT_PAIR_TOL / max(pair_tol, 1e-300)),
             "harmonic_tol": (harmonic_tol, DEFAULT_HARMONIC_TOL / harmonic_tol),
             "n_azimuth": (n_azimuth, n_azimuth / 100), "chunk": (chunk, chunk / DEFAULT_CHUNK)}
    if steps_per_azimuth is not None:
        sizes["steps_per_azimuth"] = (steps_per_azimuth, math.inf)
    check_resources(*blame(sizes), **est)

    # stability first: the body-fixed route's verdict (C at the case's gust bins, which
    # span the blade's modes); the pairs' own frozen-frequency systems are reported
    parts = classical_parts(case)  # one assembly for the multipliers and the mean response
    mult_at = lambda n: jitted(classical_multipliers, n_steps=n, method=integrator)(case, parts)  # noqa: E731
    rho_max, n_chk = confirmed_stable(mult_at(n_steps), T, "the classical system (Eq. 16) at the gust bins", n_steps,
                                      mult_at)
    if n_chk != n_steps:
        spa = n_chk // n_azimuth
        n_steps = n_azimuth * spa
    rate = growth_rate(rho_max, T)
    info = dict(integrator="rk4 from rest" if from_rest else integrator, floquet_max_modulus=float(rho_max),
                floquet_growth_rate_per_s=rate, floquet_of="the classical system with C at the case's gust bins "
                "(the body-fixed route's verdict); the pairs' own systems: info.rotational")
    exact = dict(n_azimuth=n_azimuth, steps_per_azimuth=spa, method=integrator, from_rest=False,
                 direct=plan.reversed_flow)
    y = np.zeros((plan.n_pairs, n_azimuth, 4), complex)
    rho = np.zeros(plan.n_pairs)
    periodic = np.zeros(0, int)  # classical-tf: the pairs that take their periodic solution
    if plan.n_pairs and not from_rest:
        y, rho = _run_chunks(case, plan, chunk, **exact)
    if plan.n_pairs and from_rest:
        # the pairs' multipliers first (the periodic pass's monodromy alone), so the runs
        # from rest are planned, and their work checked, before any of them starts; a pair
        # that cannot settle within max_cycles (or is unstable) takes its periodic
        # solution, the paper's from-rest run having no steady state to reach there
        (rho,) = _run_chunks(case, plan, chunk, fn=pair_multipliers, n_azimuth=n_azimuth, steps_per_azimuth=spa,
                             method=integrator, direct=plan.reversed_flow)
        cyc = settle_cycles(rho, tol)
        periodic = np.flatnonzero(~(cyc <= max_cycles))
        # by settling rate (each chunk runs until its slowest pair has settled)
        done = np.flatnonzero(cyc <= max_cycles)
        done = done[np.argsort(rho[done], kind="stable")]
        cycles = err = np.zeros(0)
        est = classical_rotational_estimate(done.size, n_steps, case.sizes.n_dof, case.sizes.n_quad,
                                            min(chunk, max(done.size, 1)), from_rest=True,
                                            n_components=plan.field.n_components, n_azimuth=n_azimuth,
                                            cycles=_chunk_cycles(cyc[done], chunk), multipliers=False,
                                            direct=plan.reversed_flow)
        est_p = classical_rotational_estimate(periodic.size, n_steps, case.sizes.n_dof, case.sizes.n_quad,
                                              min(chunk, max(periodic.size, 1)), direct=plan.reversed_flow)
        est["work"] += est_p["work"]
        check_resources("method", method, **dict(est, what=est["what"] + " (classical-exact gives the same "
                                                  "variance, to the schemes' error, without the runs from rest)"))
        if done.size:
            y_tf, cycles, err, ok = _run_chunks(case, plan, chunk, done, n_azimuth=n_azimuth, steps_per_azimuth=spa,
                                                from_rest=True, tol=tol, max_cycles=max_cycles,
                                                direct=plan.reversed_flow)
            # the prediction is ln tol / ln |rho|, not a bound: a pair not settled by
            # max_cycles takes its periodic solution too (counted; its from-rest run dropped)
            ok = np.asarray(ok, bool)
            y[done[ok]] = y_tf[ok]
            periodic = np.union1d(periodic, done[~ok])
            cycles, err = np.asarray(cycles)[ok], np.asarray(err)[ok]
        if periodic.size:
            y[periodic] = _run_chunks(case, plan, chunk, periodic, **exact)[0]
        info.update(settle_tol=tol, cycles_to_settle_max=int(np.max(cycles)) if cycles.size else 0,
                    settle_error_estimate_max=float(np.max(err)) if err.size else 0.0)
    v = variance_from_responses(jnp.asarray(_component_responses(plan, y) if plan.n_pairs else
                                            np.zeros((plan.field.n_components, n_azimuth, 4), complex)),
                                jnp.asarray(plan.field_weights))
    mw, mp = jitted(classical_mean_response, n_azimuth=n_azimuth, steps_per_azimuth=spa)(case, parts)
    unstable = np.flatnonzero(~(rho < 1.0))
    rinfo = _info(case, plan, rate, chunk)
    rinfo.update(pairs_unstable_realization=int(unstable.size),
                 unstable_realization_input_fraction=_input_fraction(plan, unstable),
                 unstable_realization_max_frequency_rad_s=float(np.max(np.abs(np.asarray(
                     _pair_omega(case, plan.k1[unstable], plan.harmonic[unstable]))))) if unstable.size else 0.0)
    rinfo["pair_multiplier_max_modulus"] = float(np.max(rho)) if rho.size else 0.0
    if from_rest:
        rinfo["pairs_periodic_solution"] = int(periodic.size)
    info.update(steps_per_cycle=n_steps, azimuth="sample instants t_k = k T / n (psi = 2 k / n, in pi)",
                rotational=rinfo)
    return variance_result(method, v, sample_grid_over_pi(n_azimuth), mean_w=mw, mean_phi=mp, info=info)


def _info(case, plan, rate, chunk) -> dict:
    """info["rotational"]: the field and its truncations (module docstring)."""
    f, rot = plan.field, case.rotor
    sw2, gv = f.sigma_w2, f.grid_variance
    tau_mem = math.log(MEMORY_DECAY) / abs(rate) if rate < 0 and math.isfinite(rate) else 0.0
    R_tip = float(tip_radius(case))
    V = float(rot.forward_speed(R_tip))
    s_mem = 2.0 * R_tip + V * tau_mem
    if sw2 > 0:
        grid = field_grid(float(rot.sigma_w), float(rot.length_scale), rot.field_spectrum,
                          max_separation=f.max_separation, shells=f.shells)
        corr = correlation_error(grid, float(rot.sigma_w), float(rot.length_scale), s_mem)
    else:
        corr = 0.0
    frac = (lambda x: float(x) / gv) if gv > 0 else (lambda x: 0.0)
    return dict(
        field="rotationally sampled (blade-fixed) von Karman / Dryden field over the disk, at the classical "
              "quadrature stations, split into its frequencies (component, harmonic)",
        spectrum=f.spectrum, components=f.n_components, harmonics=f.n_harmonics,
        max_separation_m=f.max_separation, memory_time_s=tau_mem, memory_separation_m=s_mem,
        correlation_error_memory=corr, sigma_w2_m2_per_s2=sw2, grid_variance_m2_per_s2=gv,
        field_dropped_m2_per_s2=sw2 - gv, field_dropped_fraction=(sw2 - gv) / sw2 if sw2 > 0 else 0.0,
        harmonic_dropped_fraction_max=max((frac(d) for d in f.dropped), default=0.0),
        harmonic_dropped_fraction=[frac(d) for d in f.dropped],
        station_radii_m=[float(r) for r in f.radii],
        pairs_total=plan.pairs_total, pairs=plan.n_pairs, pair_tol=plan.pair_tol, chunk=chunk,
        pair_system="evaluated at every step time (a quadrature station meets reversed flow: r < mu_R R_tip)"
        if plan.reversed_flow else "interpolated in psi from 2 TRIG_DEGREE + 1 azimuths (no station meets "
        "reversed flow)",
        input_dropped_fraction_max=max((frac(d) for d in plan.input_dropped), default=0.0),
        input_dropped_fraction=[frac(d) for d in plan.input_dropped],
        max_input_frequency_rad_s=plan.omega_max)
