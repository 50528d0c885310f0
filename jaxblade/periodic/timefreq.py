"""The paper's time-frequency method (section III.A, Eqs. 18-29) on the classical
model (Eq. 16, :mod:`jaxblade.systems.classical`).

For each gust bin omega_i, H_c and H_s are the tip responses to alpha_G = cos omega_i t
and sin omega_i t. They are computed together as z = x_c + i x_s, the response to
e^{i omega_i t}, integrated from rest (RK4, real time) until the transient has died
(the settling is judged, see :func:`jaxblade.periodic.steady.response_from_rest`);
Eqs. 27-29 (:mod:`jaxblade.periodic.responses`) then give the variances. vmapped over
bins.

Random parametric excitation (u_eta != 0): the coefficients then depend on a
realization of u_eta (Shinozuka, 0-80 Hz, :func:`classical_system.u_eta_components`);
the method is applied per realization, from rest, with the variance taken over the
cycles after settling and folded onto the azimuth grid, and averaged over
realizations (vmapped) with its standard error.

Differentiation: :func:`classical_tf_curves` is pure, but the from-rest integration
stops when it has settled (a ``lax.while_loop``), so it has forward-mode derivatives
only (``jax.jvp``, ``jax.jacfwd``); ``jax.grad`` raises. The exact periodic steady state
(:func:`jaxblade.periodic.exact.classical_variance_curves`) is the same variance to the
settling tolerance and has both.
"""

from __future__ import annotations

import math
from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np

from ..compiled import jitted
from ..checks import integer, number, optional_integer, seed as check_seed
from ..errors import InputError, UnstableSystemError
from ..integrate.rk4 import harmonic_rk4_cycle
from ..systems.build import check_classical_rotor, classical_parts, rotor_case
from ..systems.classical import bin_table, u_eta_components
from .exact import (BIN_BATCH, classical_cause, bin_centres_hz, classical_blade_verdict, classical_floquet,
                    classical_mean_response, classical_multipliers)
from .floquet import confirmed_stable, growth_rate
from .responses import (
    bin_moments,
    bin_weights,
    resolve_steps_per_azimuth,
    sample_grid_over_pi,
    variance_from_responses,
    variance_result,
    variances_from_moments,
)
from .steady import response_from_rest, stage_times
from .stepcount import periodic_grid

__all__ = [
    "classical_tf_responses",
    "classical_tf_curves",
    "classical_tf_variance",
    "classical_tf_u_eta",
    "MAX_REALIZATIONS",
    "contraction_cycles",
]

#: The most u_eta realizations of one call: they are integrated together (vmapped, in
#: one compiled call), so memory grows with the count; 64 gives the standard error to
#: 1/8 of one realization's spread (the CLI's bound before).
MAX_REALIZATIONS = 64


def check_settling(tol, max_cycles):
    number("tol", tol, lo=0.0, lo_open=True, hi=1.0, allowed="a settling tolerance in (0, 1] (relative)")
    integer("max_cycles", max_cycles, lo=1, hi=1_000_000)


def classical_tf_responses(case, parts=None, *, n_azimuth: int = 100, steps_per_azimuth: int | None = None,
                           tol: float = 1e-8, max_cycles: int = 2000, u_eta=None):
    """Per-bin tip responses y = H_c + i H_s (n_bins, n_azimuth, 4) on the last settled
    cycle, from rest (the paper's way), at psi_k of :func:`sample_grid_over_pi`.

    Returns (y, info) with info = dict(cycles (n_bins,), error_estimate (n_bins,),
    settled (n_bins,)). RK4 in real time, n_azimuth * steps_per_azimuth steps a period;
    u_eta: a :class:`jaxblade.systems.classical.UEta` realization or None; parts: the
    case's ``systems.build.classical_parts`` where already assembled. Pure (traceable;
    forward-mode differentiable only, see the module docstring).
    """
    sys, bins = classical_parts(case) if parts is None else parts
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    steps_per_azimuth = resolve_steps_per_azimuth(n_azimuth, steps_per_azimuth)
    T = sys.T
    t0 = 0.0  # the one azimuth grid: t_k = k T / n (docs/model.md, section 9)
    out = sys.outputs
    n_steps = n_azimuth * steps_per_azimuth
    # periodic coefficients (u_eta = 0): each bin's A(t), b(t) once, read every cycle
    table = bin_table(sys, bins, stage_times(t0, T, n_steps)) if u_eta is None else None

    def one(bi):
        A_fn = lambda t: sys.A(t, bi.C, bi.omega, u_eta)  # noqa: E731
        b_fn = lambda t: sys.b_gust(t, bi, u_eta)  # noqa: E731
        r = response_from_rest(A_fn, b_fn, bi.omega, T, n_steps, n_out=n_azimuth,
                               t0=t0, tol=tol, max_cycles=max_cycles,
                               observe=lambda z: jnp.abs(z @ out.T.astype(z.dtype)) ** 2,
                               tables=None if table is None else table(bi))
        # back to real time: z = p e^{i omega t} is H_c + i H_s itself
        ts = t0 + T * jnp.arange(n_azimuth) / n_azimuth
        z = r["p"] * jnp.exp(1j * bi.omega * ts)[:, None]
        return z @ out.T.astype(z.dtype), r["cycles"], r["error_estimate"], r["settled"]

    # groups of bins in turn (periodic.exact.BIN_BATCH), each group until its own bins settle
    y, cyc, err, ok = jax.lax.map(one, bins, batch_size=BIN_BATCH)
    return y, dict(cycles=cyc, error_estimate=err, settled=ok)


#: A lower bound of the cycles a response from rest takes to settle (for the work estimate).
MIN_SETTLE_CYCLES = 10


def contraction_cycles(rho, tol):
    """The cycles (float array; inf where rho >= 1) a transient that contracts by rho per
    cycle (a largest Floquet multiplier modulus) takes to fall to tol: ceil(ln tol / ln rho).
    The one prediction of the settling time (here and in ``classical_rotational.settle_cycles``)."""
    rho = np.asarray(rho, float)
    with np.errstate(divide="ignore"):
        return np.where(rho < 1.0, np.ceil(math.log(tol) / np.log(np.clip(rho, 1e-300, None))), np.inf)


def _tf_grid(case, n_azimuth, steps_per_azimuth, what, *, n_systems=None, cycles=MIN_SETTLE_CYCLES):
    """(steps_per_azimuth, largest |rho|, T) of a response from rest: the grid checked and
    chosen from the system (:func:`jaxblade.periodic.stepcount.periodic_grid`), and the
    stability verdict, confirmed by step doubling (the count raised where it was too
    coarse). Host side."""
    steps_per_azimuth = periodic_grid(case, n_azimuth, steps_per_azimuth, state_size=2 * case.sizes.n_dof,
                                      n_systems=n_systems, keep_steps=False, cycles=cycles)
    n = n_azimuth * steps_per_azimuth
    mult, T = classical_floquet(case, n_steps=n)
    rho_max, n = confirmed_stable(mult, T, what, n, lambda k: classical_floquet(case, n_steps=k)[0],
                                  bins_hz=bin_centres_hz(case.gust), cause=classical_cause(case))
    return n // n_azimuth, rho_max, T


def _settled_curves(case, parts, *, n_azimuth, steps_per_azimuth, tol, max_cycles):
    """Eqs. 27-29 of the responses from rest, and the settling info. Pure."""
    y, info = classical_tf_responses(case, parts, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth, tol=tol,
                                     max_cycles=max_cycles)
    return variance_from_responses(y, bin_weights(case)), info


def classical_tf_curves(case, parts=None, *, n_azimuth: int = 100, steps_per_azimuth: int | None = None,
                        tol: float = 1e-8, max_cycles: int = 2000):
    """The time-frequency variances against azimuth (u_eta = 0): the dict of
    :func:`jaxblade.periodic.exact.classical_variance_curves` ((n_azimuth,) arrays at the
    azimuth bin centres, 'multipliers' (n_bins, 2N)) plus 'settled' (n_bins,) bool,
    whether every bin's response settled to ``tol`` within ``max_cycles``; parts as
    :func:`classical_tf_responses`.

    Pure, no checks (neither stability nor settling: the caller reads 'multipliers'
    and 'settled'). Differentiable in forward mode only (``jax.jacfwd``, ``jax.jvp``):
    the settling loop is a ``lax.while_loop``, which reverse mode cannot pass.
    """
    parts = classical_parts(case) if parts is None else parts
    v, info = _settled_curves(case, parts, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth, tol=tol,
                              max_cycles=max_cycles)
    v["multipliers"] = classical_multipliers(case, parts)
    v["settled"] = info["settled"]
    return v


def classical_tf_variance(case, *, n_azimuth: int = 100, steps_per_azimuth: int | None = None, tol: float = 1e-8,
                          max_cycles: int = 2000, n_realizations: int = 16, seed: int = 0):
    """The paper's time-frequency variance (Eqs. 27-29) of the classical model: the one
    entry of the method (VarianceResult, method 'classical-tf').

    u_eta = 0: checks stability first (Floquet multipliers of every bin's system,
    raising UnstableSystemError), then integrates from rest to ``tol`` (relative, at
    most ``max_cycles`` cycles; UnstableSystemError if it does not settle); info holds
    the cycles to settle and the settling estimate. u_eta != 0: the realization
    average of :func:`classical_tf_u_eta` with ``n_realizations`` (an integer in
    [2, MAX_REALIZATIONS]) and ``seed`` (used only then). InputError on bad input. A
    rotor case with Rotor.turbulence = "rotational" is refused (InputError): its method is
    :func:`jaxblade.periodic.classical_rotational.classical_rotational_variance`.
    """
    check_classical_rotor(case)
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    check_settling(tol, max_cycles)
    if case.gust.u_eta_rms_ratio != 0:
        return classical_tf_u_eta(case, n_realizations=n_realizations, seed=seed, n_azimuth=n_azimuth,
                                  steps_per_azimuth=steps_per_azimuth, tol=tol, max_cycles=max_cycles)
    stability = classical_blade_verdict(case)  # the blade's own stability first (p-k; None: a rotor)
    try:
        steps_per_azimuth, rho_max, T = _tf_grid(case, n_azimuth, steps_per_azimuth, "the classical system (Eq. 16)")
    except UnstableSystemError as exc:
        if stability is None:
            raise
        # the blade is stable: growing frequency-matched systems are this method's limit, not an instability
        raise InputError("method", "classical-tf", "a method that can take this case: classical-tf integrates "
                         "each bin's frequency-matched system from rest and needs it to decay, while the blade "
                         f"is stable (p-k: {stability['mode']} Re p = {stability['growth_rate_per_s']:.4g} 1/s); "
                         f"{exc}. classical-exact solves such bins by harmonic balance") from None
    parts = classical_parts(case)  # one assembly for the curves and the mean response
    v, info = jitted(_settled_curves, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth, tol=tol,
                     max_cycles=max_cycles)(case, parts)
    if not bool(np.all(np.asarray(info["settled"]))):
        raise UnstableSystemError(f"the response from rest did not settle to {tol:g} in {max_cycles} cycles "
                                  f"(largest Floquet multiplier modulus {rho_max:.6g})")
    mw, mp = jitted(classical_mean_response, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth)(case, parts)
    return variance_result(
        "classical-tf", v, sample_grid_over_pi(n_azimuth), mean_w=mw, mean_phi=mp,
        info=dict(n_bins=case.gust.n_bins, bin_width_hz=case.gust.bin_width_hz,
                  steps_per_cycle=n_azimuth * steps_per_azimuth, integrator="rk4 from rest",
                  settle_tol=tol, cycles_to_settle_max=int(np.max(np.asarray(info["cycles"]))),
                  settle_error_estimate_max=float(np.max(np.asarray(info["error_estimate"]))),
                  floquet_max_modulus=float(rho_max), floquet_growth_rate_per_s=growth_rate(rho_max, T),
                  **({} if stability is None else dict(stability=stability))))


def _u_eta_curves(case, key, parts, *, n_realizations, n_azimuth, steps_per_azimuth, settle_cycles,
                  record_cycles):
    """Eqs. 27-29 per u_eta realization r = 0..n_realizations-1 (dict of
    (n_realizations, n_azimuth) arrays), each from rest: settle_cycles cycles, then the
    moments averaged over record_cycles cycles; parts: the case's
    ``systems.build.classical_parts``. Pure."""
    sys, ba = parts
    T = sys.T
    n_steps = n_azimuth * steps_per_azimuth
    t0 = 0.0  # the one azimuth grid: t_k = k T / n (docs/model.md, section 9)
    out = sys.outputs
    w = bin_weights(case)

    def per_bin(bi, ue):
        cycle = harmonic_rk4_cycle(lambda t: sys.A(t, bi.C, bi.omega, ue), lambda t: sys.b_gust(t, bi, ue),
                                   bi.omega, T, n_steps, steps_per_azimuth, t0)
        z = jax.lax.fori_loop(0, settle_cycles, lambda c, z: cycle(z, c)[0], jnp.zeros(2 * sys.n_dof, complex))
        _, zs = jax.lax.scan(cycle, z, settle_cycles + jnp.arange(record_cycles))
        y = zs @ out.T.astype(zs.dtype)  # (record_cycles, n_az, 4)
        return tuple(jnp.mean(m, axis=0) for m in bin_moments(y))

    def per_realization(r):
        ue = u_eta_components(case, key, r)
        return variances_from_moments(w, *jax.vmap(per_bin, in_axes=(0, None))(ba, ue))

    return jax.vmap(per_realization)(jnp.arange(n_realizations))


def classical_tf_u_eta(case, *, n_realizations: int = 16, key=None, n_azimuth: int = 100,
                       steps_per_azimuth: int | None = None, tol: float = 1e-8, max_cycles: int = 2000,
                       settle_cycles: int | None = None, record_cycles: int = 20, seed: int = 0):
    """Time-frequency variance with random parametric excitation (u_eta != 0; the
    paper's Figs. 11-13): per Shinozuka realization of u_eta the gust-bin responses
    are integrated from rest (RK4, real time) for settle_cycles (default: from the
    u_eta = 0 system's slowest Floquet decay, to tol, at most max_cycles) and then
    record_cycles, over which sum_i |y_i|^2 G df is folded onto the azimuth grid; the
    realizations (an integer in [2, MAX_REALIZATIONS]: a standard error needs two) are
    vmapped and averaged. key: a jax.random key, default PRNGKey(seed). Returns a
    VarianceResult (method 'classical-tf') with the standard error over realizations.
    """
    check_settling(tol, max_cycles)
    integer("n_realizations", n_realizations, lo=2, hi=MAX_REALIZATIONS,
            allowed=f"an integer in [2, {MAX_REALIZATIONS}] (a standard error needs two; all are run at once)")
    check_seed(seed, "seed")
    integer("record_cycles", record_cycles, lo=1, hi=100_000)
    optional_integer("settle_cycles", settle_cycles, lo=0, hi=1_000_000)
    case0 = replace(case, gust=replace(case.gust, u_eta_rms_ratio=0.0))
    steps_per_azimuth, rho_max, T = _tf_grid(case0, n_azimuth, steps_per_azimuth,
                                             "the classical system (Eq. 16) without u_eta",
                                             n_systems=case.gust.n_bins * n_realizations,
                                             cycles=record_cycles + (settle_cycles or 0))
    if settle_cycles is None:
        settle_cycles = int(min(max_cycles, contraction_cycles(rho_max, tol) + 2))
    key = jax.random.PRNGKey(seed) if key is None else key
    parts = classical_parts(case)  # u_eta is not in the assembly: the mean's too
    v = jitted(_u_eta_curves, n_realizations=n_realizations, n_azimuth=n_azimuth,
               steps_per_azimuth=steps_per_azimuth, settle_cycles=settle_cycles,
               record_cycles=record_cycles)(case, key, parts)
    v = {k: np.asarray(x) for k, x in v.items()}
    se = tuple(v[k].std(0, ddof=1) / math.sqrt(n_realizations) for k in ("var_w", "var_phi"))
    mw, mp = jitted(classical_mean_response, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth)(case0, parts)
    return variance_result(
        "classical-tf", {k: x.mean(0) for k, x in v.items()}, sample_grid_over_pi(n_azimuth),
        mean_w=mw, mean_phi=mp, stderr=se,
        info=dict(n_bins=case.gust.n_bins, bin_width_hz=case.gust.bin_width_hz, u_eta=True,
                  realizations=n_realizations, seed=seed, settle_cycles=settle_cycles,
                  record_cycles=record_cycles, steps_per_cycle=n_azimuth * steps_per_azimuth,
                  integrator="rk4 from rest", floquet_max_modulus=float(rho_max),
                  floquet_growth_rate_per_s=growth_rate(rho_max, T), floquet_of="the system without u_eta",
                  note="mean response shown for u_eta = 0 (the periodic part)"))
