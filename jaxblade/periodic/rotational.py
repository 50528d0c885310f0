"""Exact periodic variance of the ONERA blade in forward flight driven by the
rotationally sampled (blade-fixed) turbulence field (docs/model.md, "Forward flight:
rotationally sampled turbulence, exact"): method 'onera-exact' on a rotor case with
Rotor.turbulence = "rotational".

The field is the spectral representation of :mod:`jaxblade.turbulence.rotational`
(a :class:`~jaxblade.turbulence.rotational.FieldGrid` of n components, wavenumbers
k_m, variances G_m), and each element j of the ONERA span (radius r_j,
``aero.rotor.element_radii``) samples

    w_j(t) = sum_m Re[sqrt(2 G_m) e^{i Phi_m} u_mj(t)],
    u_mj(t) = e^{i omega0_m t} h_mj(t),  h_mj(t) = sum_{|n|<=N} H[m, n, j] e^{i n Omega_R t},

omega0_m = -k1_m V (``turbulence.rotational.element_harmonics``). The blade's state obeys
qdot = A(t) q + B_e(t) w(t), with A and B_e the forward-flight system's (``B_e`` the NN
upwash columns FF_UPWASH.. of ``OneraSystem.input_matrix``), both T = 2 pi / Omega_R
periodic. For one component the input is e^{i omega0_m t} times a T-periodic vector, so
the steady response is z_m(t) = e^{i omega0_m t} p_m(t), p_m T-periodic: in the frame of
z, zdot = A z + B_e(t) h_m(t) e^{i omega0_m t}, with the Floquet condition
z_m(T) = e^{i omega0_m T} z_m(0). From one period of the homogeneous fundamental matrix
Phi(t) (common to every component: the monodromy is computed once) and one particular
solution z_p from rest per component,

    z_m(0) = (e^{i omega0_m T} I - Phi(T))^{-1} z_p(T),   z_m(t_k) = Phi(t_k) z_m(0) + z_p(t_k).

Both are the same RK4 map on the same step grid (so the periodic condition holds for the
discrete solution exactly); the tip outputs are y_m = c z_m and, the phases being
independent, the variance is sum_m G_m |y_m(t)|^2 (covariances sum_m G_m Re[y y'^*]),
:func:`jaxblade.periodic.responses.variance_from_responses` with the weights G_m.

Truncations (each reported in the result's info["rotational"]):
- the field grid: its variance sum_m G_m = sigma_w^2 F(kappa_max) leaves out
  sigma_w^2 - grid.variance() above kappa_max (``tail_tol``), and it reproduces the
  correlation up to the separation it was built for (max_separation, default the disk
  diameter 2 R_tip, ``grid_for_rotor``'s). In forward flight the response at t also
  depends on the inputs over the memory tau_mem = ln(1e3) / |Floquet growth rate| before
  it, i.e. on the correlation at separations up to s_mem = 2 R_tip + V tau_mem: the
  grid's own correlation error there, max |sum_m G_m cos(k_m . s) - g(s)| / sigma_w^2
  over s <= s_mem in four directions, is reported (``correlation_error_memory``; 0.037
  for the paper's rotating blade at s_mem = 53 m, from the coarse low-wavenumber shells;
  a grid built for 53 m, 20 times the components, changed its variances by 1e-5 relative);
- the harmonics |n| <= N (``turbulence.rotational.harmonic_order``): by Neumann's
  identity element j loses exactly sum_m G_m (1 - sum_{|n|<=N} J_n^2(kappa_m r_j)) of
  its input variance (``dropped``), kept below harmonic_tol of the grid's variance;
- time steps: the period's steps are at least those of the body-fixed route and enough
  that the fastest input frequency omega_max = max|omega0_m| + N Omega_R has
  omega_max h <= MAX_PHASE_STEP (RK4 resolves the input's oscillation).

Differentiable (:func:`rotational_variance_curves`) in every leaf of the case:
Rotor.sigma_w and length_scale through the weights G_m (the grid's geometry fixed),
Rotor.speed and advance_ratio through omega0_m = -k1_m V, Omega_R and the system, and
Blade.R and Rotor.hub_radius also through the field sampling's radii: the Bessel table H
is built on the host at the concrete radii, with its radial derivative dH (from
J_n' = (J_{n-1} - J_{n+1}) / 2), and enters as H + dH (r - r0), exact in value and in
first derivatives (second derivatives in the radii are not).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from .. import limits
from ..compiled import fingerprint, jitted
from ..aero.rotor import element_radii, tip_radius
from ..aero.stream import pulsating_stream
from ..checks import integer, number
from ..errors import InputError
from ..integrate.maps import per_stage
from ..integrate.rk4 import rk4_step
from ..systems.build import check_rotor, onera_parts, rotor_case
from ..systems.onera import FF_UPWASH
from ..turbulence.rotational import (element_harmonics, field_grid, grid_correlation, harmonic_order, radial_cdf,
                                     transverse_correlation, wavenumber_shells)
from .exact import check_periodic, onera_mean_response, onera_multipliers
from .floquet import confirmed_stable, floquet_multipliers, growth_rate, periodic_start
from .responses import check_grid, sample_grid_over_pi, variance_from_responses, variance_result
from .stepcount import steps_per_period

__all__ = ["RotationalPlan", "rotational_plan", "rotational_responses", "rotational_variance_curves", "onera_rotational_variance",
           "check_rotational_resources",
           "MAX_PHASE_STEP", "DEFAULT_HARMONIC_TOL", "MEMORY_DECAY"]

#: The largest omega_max h of the step grid (rad): RK4's phase error for a harmonic input
#: is then about (omega h)^4 / 120 ~ 5e-4 of the fastest (and weakest) harmonic's response.
MAX_PHASE_STEP = 0.5
#: The harmonic truncation's default: each element's dropped variance <= this fraction of the grid's.
DEFAULT_HARMONIC_TOL = 1e-3
#: The response's memory tau_mem: the time its transient takes to decay by this factor.
MEMORY_DECAY = 1e3
#: Components a batch (vmapped; the batches in a lax.map): bounds the memory to about
#: batch * (2 steps + 1) * (n + NN) complex numbers.
DEFAULT_BATCH = 64


class RotationalPlan:
    """The host-side part of the method (concrete, not traced; hashable by its values, so
    a static argument of ``jitted``): the field grid's geometry (shells: edges (rad/m),
    n_theta; per component k1 (rad/m), shell index), the harmonic order N, the element
    radii r_j (m) H was built at, and the truncation figures (dropped (NN,) (m/s)^2,
    grid variance (m/s)^2, sigma_w^2 (m/s)^2). ``H`` (n, 2N + 1, NN) complex is passed
    to :func:`rotational_variance_curves` as an argument (too large for a constant)."""

    def __init__(self, *, shells, k1, shell_index, spectrum, max_separation, n_harmonics, radii, H, dropped,
                 grid_variance, sigma_w2, omega_max, memory_separation, correlation_error_memory,
                 harmonic_tol=DEFAULT_HARMONIC_TOL, dH=None):
        self.shells, self.k1, self.shell_index = shells, k1, shell_index
        self.spectrum, self.max_separation = spectrum, max_separation
        self.n_harmonics, self.radii, self.H, self.dH = n_harmonics, radii, H, dH
        self.dropped, self.grid_variance, self.sigma_w2 = dropped, grid_variance, sigma_w2
        self.omega_max = omega_max
        self.memory_separation, self.correlation_error_memory = memory_separation, correlation_error_memory
        self.harmonic_tol = harmonic_tol

    @property
    def n_components(self) -> int:
        return int(self.k1.size)

    def _fingerprint(self) -> bytes:
        if "_digest" not in self.__dict__:  # the plan is immutable once built
            self.__dict__["_digest"] = fingerprint(vars(self))
        return self.__dict__["_digest"]

    # Equal by value, so that a plan built again for the same case (every call of
    # the method builds one) finds the program compiled for the first.
    def __eq__(self, other):
        return type(other) is type(self) and other._fingerprint() == self._fingerprint()

    def __hash__(self):
        return hash(self._fingerprint())


def rotational_plan(case, *, max_separation=None, harmonic_tol: float = DEFAULT_HARMONIC_TOL,
                    memory_time_s: float = 0.0, shells=None, radii=None, **shell_kw) -> RotationalPlan:
    """The :class:`RotationalPlan` of a concrete rotor case: the field grid of
    Rotor.sigma_w, length_scale, field_spectrum (``turbulence.rotational.wavenumber_shells``,
    shell_kw its tolerances) resolving separations up to max_separation (m; default
    2 R_tip), the harmonic order for harmonic_tol, and H at the element radii (or at
    ``radii``, m: the classical model's quadrature stations,
    ``periodic.classical_rotational``); and the grid's correlation error up to
    s_mem = 2 R_tip + V memory_time_s (m). shells: a ``wavenumber_shells``-like dict
    (edges, kappa, n_theta, kappa_max) to use instead (e.g. a few components for a
    check). Host side."""
    rot = case.rotor
    R_tip = float(tip_radius(case))
    Om = float(rot.speed)
    V = float(rot.forward_speed(R_tip))
    tol = number("harmonic_tol", harmonic_tol, lo=0.0, lo_open=True, hi=0.5, allowed="a fraction in (0, 0.5]")
    s_max = 2.0 * R_tip if max_separation is None else number(
        "max_separation", max_separation, lo=0.0, lo_open=True, allowed="a separation > 0 (m)")
    L = float(rot.length_scale)
    if shells is None:
        shells = wavenumber_shells(L, s_max, rot.field_spectrum, **shell_kw)
    grid = field_grid(float(rot.sigma_w), L, rot.field_spectrum, max_separation=s_max, shells=shells)
    radii = np.asarray(element_radii(case) if radii is None else radii, dtype=float)
    N = harmonic_order(grid, radii, tol) if float(rot.sigma_w) > 0 else 0
    limits.check_resources(*limits.blame(_sizes(case, grid.n, s_max / (2.0 * R_tip), tol)),
                           **limits.rotational_table_estimate(grid.n, N, radii.size))
    eh = element_harmonics(grid, radii, Om, V, N)
    k1 = np.asarray(grid.k1)
    s_mem = 2.0 * R_tip + V * float(memory_time_s)
    corr_err = correlation_error(grid, float(rot.sigma_w), L, s_mem) if float(rot.sigma_w) > 0 else 0.0
    return RotationalPlan(shells=shells, k1=k1, shell_index=np.repeat(np.arange(shells["kappa"].size),
                                                                     shells["n_theta"]),
                          spectrum=rot.field_spectrum, max_separation=s_max, n_harmonics=N, radii=radii,
                          H=np.asarray(eh["H"]), dH=np.asarray(eh["dH_dr"]), dropped=np.asarray(eh["dropped"]),
                          grid_variance=float(grid.variance()), sigma_w2=float(rot.sigma_w) ** 2,
                          omega_max=float(np.max(np.abs(k1))) * V + N * Om, memory_separation=s_mem,
                          correlation_error_memory=corr_err, harmonic_tol=tol)


#: The default grid's component count for the paper's rotating blade (examples/rotor_rotational.toml):
#: the scale a refusal's blame measures the field's size against.
TYPICAL_COMPONENTS = 1232


def _sizes(case, n_components, separation_ratio, harmonic_tol, **more):
    """The sizes a resource refusal may blame (``limits.blame``): name -> (value, value / typical)."""
    rot = case.rotor
    return {"Rotor.length_scale": (float(rot.length_scale), n_components / TYPICAL_COMPONENTS),
            "max_separation": (separation_ratio * 2.0 * float(tip_radius(case)), separation_ratio),
            "harmonic_tol": (harmonic_tol, DEFAULT_HARMONIC_TOL / harmonic_tol),
            "Sizes.n_elements": (case.sizes.n_elements, case.sizes.n_elements / 4.0), **more}


def check_rotational_resources(case, plan, n_azimuth, steps_per_azimuth, batch, *, reverse=False):
    """InputError (``limits.check_resources``) naming the size furthest above its typical
    value when the exact route on ``plan`` would exceed the memory or work limits
    (``limits.rotational_exact_estimate``), before anything is compiled."""
    sizes = _sizes(case, plan.n_components, plan.max_separation / (2.0 * float(tip_radius(case))),
                   plan.harmonic_tol, n_azimuth=(n_azimuth, n_azimuth / 100.0),
                   steps_per_azimuth=(steps_per_azimuth, steps_per_azimuth / 8.0))
    limits.check_resources(*limits.blame(sizes), **limits.rotational_exact_estimate(
        plan.n_components, plan.n_harmonics, case.sizes.n_elements, case.sizes.n_state,
        n_azimuth * steps_per_azimuth, n_azimuth, batch, reverse=reverse))


def correlation_error(grid, sigma_w, L, s_max, n_s=121, directions=(0.0, 0.3, 0.9, 1.4)):
    """max |grid_correlation - g| / sigma_w^2 over s in [0, s_max] (m) in a few directions."""
    s = np.linspace(0.0, s_max, n_s)
    g = np.asarray(transverse_correlation(s, sigma_w, L, grid.spectrum))
    err = 0.0
    for a in directions:
        c = np.asarray(grid_correlation(grid, s * math.cos(a), s * math.sin(a)))
        err = max(err, float(np.max(np.abs(c - g))))
    return err / sigma_w**2


def field_weights(rotor, plan):
    """G_m (m/s)^2 of the plan's grid as JAX functions of Rotor.sigma_w and length_scale
    (``turbulence.rotational.field_grid``'s formula on the fixed shells)."""
    e, nth = plan.shells["edges"], plan.shells["n_theta"]
    cdf = radial_cdf(jnp.asarray(e), rotor.length_scale, plan.spectrum)
    w_shell = rotor.sigma_w**2 * (cdf[1:] - cdf[:-1]) / jnp.asarray(nth, dtype=jnp.float64)
    return w_shell[plan.shell_index]


def _rows_step(z, A, g, h):
    """One RK4 step (``integrate.rk4.rk4_step``) of zdot = A(t) z + g(t) for row states
    z (B, n): A (3, n, n) and g (3, B, n) (or None: 0) at t, t + h/2, t + h."""
    if g is None:
        return rk4_step(lambda y, i: y @ A[i].T, z, 0, h, 1, 2)
    return rk4_step(lambda y, i: y @ A[i].T + g[i], z, 0, h, 1, 2)


def _stages(x):
    """(2S + 1, ...) values at the half steps -> (S, 3, ...) stage triples of each step."""
    return jnp.stack(per_stage(x), axis=1)


def rotational_variance_curves(case, H, dH=None, system=None, *, plan: RotationalPlan, n_azimuth: int = 100,
                               steps_per_azimuth: int = 8, batch: int = DEFAULT_BATCH):
    """The variance curves (dict of (n_azimuth,) arrays as
    :func:`jaxblade.periodic.responses.variance_from_responses`, plus 'multipliers' (n,))
    at t_k = k T / n_azimuth of the rotationally sampled field of ``plan`` (H: plan.H;
    dH: plan.dH, or None to hold the field sampling's radii; system: the case's
    ``systems.build.onera_parts`` where already assembled). Pure, jit-able and
    differentiable (module docstring); no stability check."""
    y, G, mult = rotational_responses(case, H, dH, system, plan=plan, n_azimuth=n_azimuth,
                                      steps_per_azimuth=steps_per_azimuth, batch=batch)
    v = variance_from_responses(y, G)
    v["multipliers"] = mult
    return v


def rotational_responses(case, H, dH=None, system=None, *, plan: RotationalPlan, n_azimuth: int = 100,
                         steps_per_azimuth: int = 8, batch: int = DEFAULT_BATCH):
    """Per component m the steady tip responses y_m(t_k) = c z_m(t_k) (n, n_azimuth, 4)
    complex (rows w_tip m, phi_tip rad, their rates; per m/s of the component's
    amplitude), at t_k = k T / n_azimuth of the first period (in period c:
    y_m(t_k + c T) = e^{i omega0_m c T} y_m(t_k)), the weights G_m (n,) (m/s)^2 and the
    multipliers (n,). The response to the field with phases Phi_m is
    sum_m Re[sqrt(2 G_m) e^{i Phi_m} y_m(t)].

    dH (plan.dH, d H / d r_j): the table's first derivative in the element radii, so that the
    radii of the field sampling move with Blade.R and Rotor.hub_radius to first order: H is
    used as H + dH (r - r0), r the case's element radii and r0 = r with its derivative
    stopped (the value is H's; first derivatives exact, second ones not). None: the radii
    held at those H was built at. system: as :func:`rotational_variance_curves`."""
    system = onera_parts(case) if system is None else system
    case = rotor_case(case)
    if dH is not None:
        r = element_radii(case)
        H = H + dH * (r - jax.lax.stop_gradient(r))[None, None, :]
    rot = case.rotor
    NN = case.sizes.n_elements
    Om = case.flow.omega
    T = 2.0 * jnp.pi / Om
    S = n_azimuth * steps_per_azimuth
    h = T / S
    tq = 0.5 * h * jnp.arange(2 * S + 1)  # the step grid's half steps
    U, Ud = pulsating_stream(case.flow, tq)

    def mats(uu):
        A, _, Be = system.AB_inputs(uu[0], uu[1])
        return A, Be[:, FF_UPWASH: FF_UPWASH + NN]

    # one small solve a half step, in a loop: batched LAPACK solves (a vmap) were seen to
    # deadlock XLA's 2-thread CPU pool here
    Aq, Bq = jax.lax.map(mats, (U, Ud))  # (2S+1, n, n), (2S+1, n, NN)
    A3 = _stages(Aq)
    n = Aq.shape[-1]
    c = system.outputs

    # the homogeneous fundamental matrix Phi(t_k) (rows of Phi^T evolve as the states), once
    def hom_inner(Z, A):
        return _rows_step(Z, A, None, h), None

    def hom_outer(Z, As):
        Z1, _ = jax.lax.scan(hom_inner, Z, As)
        return Z1, Z

    A_out = A3.reshape((n_azimuth, steps_per_azimuth) + A3.shape[1:])
    PhiT_T, PhiT_k = jax.lax.scan(hom_outer, jnp.eye(n), A_out)  # (n, n), (n_az, n, n): Phi^T
    cPhi = jnp.einsum("ij,kmj->kim", c, PhiT_k)  # c Phi(t_k): (n_az, 4, n)
    Phi_T = PhiT_T.T

    V = rot.advance_ratio * Om * tip_radius(case)
    G = field_weights(rot, plan)
    omega0 = -jnp.asarray(plan.k1) * V
    nh = jnp.arange(-plan.n_harmonics, plan.n_harmonics + 1)
    Eq = jnp.exp(1j * Om * tq[:, None] * nh[None, :])  # (2S+1, 2N+1)

    ncomp = plan.n_components
    B = max(1, min(int(batch), ncomp))
    n_chunks = -(-ncomp // B)
    pad = n_chunks * B - ncomp
    Hp = jnp.concatenate([jnp.asarray(H), jnp.zeros((pad,) + H.shape[1:], complex)]).reshape(
        (n_chunks, B) + H.shape[1:])
    w0p = jnp.concatenate([omega0, jnp.zeros(pad)]).reshape(n_chunks, B)

    def chunk(args):
        Hb, w0 = args  # (B, 2N+1, NN), (B,)
        hq = jnp.einsum("qn,bnj->bqj", Eq, Hb)  # h_m at the half steps
        gq = jnp.einsum("qij,bqj->qbi", Bq, hq) * jnp.exp(1j * tq[:, None] * w0[None, :])[:, :, None]
        g3 = _stages(gq).reshape((n_azimuth, steps_per_azimuth, 3, B, n))

        def inner(z, xs):
            return _rows_step(z, xs[0], xs[1], h), None

        def outer(z, xs):
            z1, _ = jax.lax.scan(inner, z, xs)
            return z1, z

        zT, zk = jax.lax.scan(outer, jnp.zeros((B, n), complex), (A_out, g3))  # (B, n), (n_az, B, n)
        return zT, jnp.einsum("ij,kbj->bki", c.astype(complex), zk)

    # the particular solutions chunk by chunk; the periodic condition's solves after the
    # loop, in one batch (a batched LAPACK call inside a loop can deadlock XLA's CPU pool)
    zT, cz = jax.lax.map(chunk, (Hp, w0p))
    zT = zT.reshape((n_chunks * B, n))[:ncomp]
    cz = cz.reshape((n_chunks * B, n_azimuth, 4))[:ncomp]
    z0 = periodic_start(Phi_T, zT, jnp.exp(1j * omega0 * T))  # (ncomp, n)
    y = jnp.einsum("kij,bj->bki", cPhi, z0) + cz
    return y, G, floquet_multipliers(Phi_T)


def _curves(case, H, dH, system, **kw):  # positional for jitted (the plan static)
    return rotational_variance_curves(case, H, dH, system, **kw)


def onera_rotational_variance(case, *, n_azimuth: int | None = None, steps_per_azimuth: int | None = None,
                              method: str = "rk4", discrete_dt: float | None = None,
                              harmonic_tol: float = DEFAULT_HARMONIC_TOL, max_separation: float | None = None,
                              batch: int = DEFAULT_BATCH, **shell_kw):
    """'onera-exact' of a rotor case with Rotor.turbulence = "rotational": the exact
    periodic variance of the blade driven by the rotationally sampled field (module
    docstring), at n_azimuth (default 100) instants t_k = k T / n. The Floquet check
    first (UnstableSystemError), then the plan (:func:`rotational_plan`: max_separation
    from the response's memory), the curves, and the deterministic mean (pitch, inflow:
    ``periodic.exact.onera_mean_response``). steps_per_azimuth: default the fewest that
    satisfy both the body-fixed route's rule and MAX_PHASE_STEP. info["rotational"] holds
    the truncations. Only RK4 (method), no discrete_dt (InputError naming them)."""
    if discrete_dt is not None:
        raise InputError("discrete_dt", discrete_dt, "None for the rotationally sampled field (the Monte Carlo's "
                         "discretization is not built for it; Rotor.turbulence = 'body-fixed' takes it)")
    if method != "rk4":
        raise InputError("integrator", method, "'rk4' for the rotationally sampled field")
    check_rotor(case, rotational=True)
    case = rotor_case(case)
    check_periodic(case, "onera-exact", "onera-mc")
    n_azimuth = 100 if n_azimuth is None else n_azimuth
    check_grid(n_azimuth, steps_per_azimuth)
    integer("batch", batch, lo=1, hi=100_000)
    T = 2 * math.pi / float(case.flow.omega)
    # the Floquet check first, on the body-fixed route's grid
    n0 = n_azimuth * -(-steps_per_period(case) // n_azimuth)
    system = onera_parts(case)  # one assembly for every program below
    mult = lambda n: jitted(onera_multipliers, n_steps=n)(case, system)  # noqa: E731
    rho_max, n_chk = confirmed_stable(mult(n0), T, "the ONERA forward-flight system", n0, mult)
    rate = growth_rate(rho_max, T)
    tau_mem = math.log(MEMORY_DECAY) / abs(rate) if rate < 0 else 0.0
    plan = rotational_plan(case, max_separation=max_separation, harmonic_tol=harmonic_tol, memory_time_s=tau_mem,
                           **shell_kw)
    if steps_per_azimuth is None:
        need = max(n_chk, math.ceil(T * plan.omega_max / MAX_PHASE_STEP))
        steps_per_azimuth = -(-need // n_azimuth)
    check_rotational_resources(case, plan, n_azimuth, steps_per_azimuth, batch)
    v = jitted(_curves, plan=plan, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth, batch=batch)(
        case, jnp.asarray(plan.H), jnp.asarray(plan.dH), system)
    v.pop("multipliers")
    n_steps = n_azimuth * steps_per_azimuth
    mw, mp = jitted(onera_mean_response, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth)(case, system)
    sw2 = plan.sigma_w2
    rel = (lambda x: float(x) / sw2) if sw2 > 0 else (lambda x: 0.0)
    info = dict(integrator=method, steps_per_cycle=n_steps, floquet_max_modulus=float(rho_max),
                floquet_growth_rate_per_s=rate, azimuth="sample instants t_k = k T / n (psi = 2 k / n, in pi)",
                rotational=dict(
                    field="rotationally sampled (blade-fixed) von Karman / Dryden field over the disk",
                    spectrum=plan.spectrum, components=plan.n_components, harmonics=plan.n_harmonics,
                    max_separation_m=plan.max_separation, memory_time_s=tau_mem,
                    memory_separation_m=plan.memory_separation,
                    correlation_error_memory=plan.correlation_error_memory,
                    sigma_w2_m2_per_s2=sw2, grid_variance_m2_per_s2=plan.grid_variance,
                    field_dropped_m2_per_s2=sw2 - plan.grid_variance,
                    field_dropped_fraction=rel(sw2 - plan.grid_variance),
                    harmonic_dropped_fraction_max=(float(np.max(plan.dropped)) / plan.grid_variance
                                                   if plan.grid_variance > 0 else 0.0),
                    harmonic_dropped_fraction=[(float(d) / plan.grid_variance if plan.grid_variance > 0 else 0.0)
                                               for d in plan.dropped],
                    element_radii_m=[float(r) for r in plan.radii],
                    max_input_frequency_rad_s=plan.omega_max))
    return variance_result("onera-exact", v, sample_grid_over_pi(n_azimuth), mean_w=mw, mean_phi=mp, info=info)
