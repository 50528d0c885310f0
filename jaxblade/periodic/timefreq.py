"""The paper's time-frequency method (section III.A, Eqs. 18-29) on the classical
model (Eq. 16, :mod:`jaxblade.systems.classical`).

For each gust bin omega_i, H_c and H_s are the tip responses to alpha_G = cos omega_i t
and sin omega_i t. They are computed together as z = x_c + i x_s, the response to
e^{i omega_i t}, integrated from rest until the transient has died (the settling is
judged, see :func:`jaxblade.periodic.steady.response_from_rest`). Then, with the one-sided
PSD G(f_i) of alpha_G (rad^2/Hz) and the bin width df (Hz),

    sigma_y^2(t)     = sum_i (H_c^2 + H_s^2) G(f_i) df                  (Eq. 27)
    sigma_ydot^2(t)  = sum_i (Hd_c^2 + Hd_s^2) G(f_i) df                (Eq. 28)
    c_{y ydot}(t)    = sum_i (H_c Hd_c + H_s Hd_s) G(f_i) df            (Eq. 29)

(G df is the paper's 2 sigma_alpha_i^2; y = w_tip, phi_tip, and cross terms between
modes count because H is of the tip output, not of each mode.) vmapped over bins.

Random parametric excitation (u_eta != 0): the coefficients then depend on a
realization of u_eta (Shinozuka, 0-80 Hz, :func:`classical_system.u_eta_components`);
the method is applied per realization, from rest, with the variance taken over the
cycles after settling and folded onto the azimuth grid, and averaged over
realizations (vmapped) with its standard error.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import jitted
from ..errors import InputError
from .responses import azimuth_grid, bin_weights, check_grid, resolve_steps_per_azimuth, variance_from_responses

__all__ = [
    "variance_from_responses",
    "classical_tf_responses",
    "classical_tf_variance",
    "classical_tf_u_eta",
    "variance_from_cli",
    "azimuth_grid",
]


def classical_tf_responses(case, *, n_azimuth: int = 100, steps_per_azimuth: int | None = None, tol: float = 1e-8,
                           max_cycles: int = 2000, u_eta=None):
    """Per-bin tip responses y = H_c + i H_s (n_bins, n_azimuth, 4) on the last settled
    cycle, from rest (the paper's way), at psi_k of :func:`azimuth_grid`.

    Returns (y, info) with info = dict(cycles (n_bins,), error_estimate (n_bins,),
    settled (n_bins,)). RK4 in real time, n_azimuth * steps_per_azimuth steps a period.
    """

    steps_per_azimuth = resolve_steps_per_azimuth(n_azimuth, steps_per_azimuth)
    check_grid(n_azimuth, steps_per_azimuth)
    y, cyc, err, ok = jitted(_tf_responses, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth, tol=tol,
                             max_cycles=max_cycles)(case, u_eta)
    return y, dict(cycles=cyc, error_estimate=err, settled=ok)


def _tf_responses(case, u_eta, *, n_azimuth, steps_per_azimuth, tol, max_cycles):
    from ..systems.classical import bin_aero, classical_system
    from .steady import response_from_rest

    sys = classical_system(case)
    ba = bin_aero(case)
    T = sys.T
    t0 = 0.5 * T / n_azimuth
    out = sys.outputs

    def one(bi):
        A_fn = lambda t: sys.A(t, bi.C, bi.omega, u_eta)  # noqa: E731
        b_fn = lambda t: sys.b_gust(t, bi, u_eta)  # noqa: E731
        r = response_from_rest(A_fn, b_fn, bi.omega, T, n_azimuth * steps_per_azimuth, n_out=n_azimuth,
                               t0=t0, tol=tol, max_cycles=max_cycles,
                               observe=lambda z: jnp.abs(z @ out.T.astype(z.dtype)) ** 2)
        # back to real time: z = p e^{i omega t} is H_c + i H_s itself
        ts = t0 + T * jnp.arange(n_azimuth) / n_azimuth
        z = r["p"] * jnp.exp(1j * bi.omega * ts)[:, None]
        return z @ out.T.astype(z.dtype), r["cycles"], r["error_estimate"], r["settled"]

    return jax.vmap(one)(ba)


def classical_tf_variance(case, *, n_azimuth: int = 100, steps_per_azimuth: int | None = None, tol: float = 1e-8,
                          max_cycles: int = 2000):
    """The paper's time-frequency variance (Eqs. 27-29) of the classical model, u_eta = 0.

    Checks stability first (Floquet multipliers of every bin's system, raising
    UnstableSystemError), then integrates from rest. Returns a VarianceResult
    (method 'classical-tf'); info holds the cycles to settle and the settling estimate.
    """
    from .exact import classical_floquet, classical_mean_response
    from .floquet import check_stable
    from ..results import VarianceResult

    if case.gust.u_eta_rms_ratio != 0:
        return classical_tf_u_eta(case, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth, tol=tol,
                                  max_cycles=max_cycles)
    mult, T = classical_floquet(case)
    rho_max = check_stable(mult, T, "the classical system (Eq. 16)")
    y, info = classical_tf_responses(case, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth,
                                     tol=tol, max_cycles=max_cycles)
    if not bool(np.all(np.asarray(info["settled"]))):
        from ..errors import UnstableSystemError

        raise UnstableSystemError(f"the response from rest did not settle to {tol:g} in {max_cycles} cycles "
                                  f"(largest Floquet multiplier modulus {rho_max:.6g})")
    v = variance_from_responses(y, bin_weights(case))
    mw, mp = jitted(classical_mean_response, n_azimuth=n_azimuth)(case)
    v = {k: np.asarray(x) for k, x in v.items()}
    return VarianceResult(
        method="classical-tf", psi_over_pi=azimuth_grid(n_azimuth) / np.pi,
        var_w=v["var_w"], var_phi=v["var_phi"], stderr_var_w=np.zeros(n_azimuth),
        stderr_var_phi=np.zeros(n_azimuth), var_wdot=v["var_wdot"], var_phidot=v["var_phidot"],
        cov_w_wdot=v["cov_w_wdot"], mean_w=np.asarray(mw), mean_phi=np.asarray(mp),
        info=dict(n_bins=case.gust.n_bins, bin_width_hz=case.gust.bin_width_hz,
                  steps_per_period=n_azimuth * resolve_steps_per_azimuth(n_azimuth, steps_per_azimuth), integrator="rk4 from rest",
                  settle_tol=tol, cycles_to_settle_max=int(np.max(np.asarray(info["cycles"]))),
                  settle_error_estimate_max=float(np.max(np.asarray(info["error_estimate"]))),
                  floquet_rho_max=float(rho_max), cov_phi_phidot=v["cov_phi_phidot"].tolist()))


def classical_tf_u_eta(case, *, n_realizations: int = 16, key=None, n_azimuth: int = 100,
                       steps_per_azimuth: int | None = None, tol: float = 1e-8, max_cycles: int = 2000,
                       settle_cycles: int | None = None, record_cycles: int = 20, seed: int = 0):
    """Time-frequency variance with random parametric excitation (u_eta != 0; the
    paper's Figs. 11-13): per Shinozuka realization of u_eta the gust-bin responses
    are integrated from rest (RK4, real time) for settle_cycles (default: from the
    u_eta = 0 system's slowest Floquet decay, to tol) and then record_cycles, over
    which sum_i |y_i|^2 G df is folded onto the azimuth grid; the realizations are
    vmapped and averaged. Returns a VarianceResult (method 'classical-tf') with the
    standard error over realizations.
    """
    from dataclasses import replace

    from ..systems.classical import bin_aero, classical_system, u_eta_components
    from .exact import classical_floquet, classical_mean_response
    from .floquet import check_stable
    from ..integrate.rk4 import harmonic_rk4_cycle
    from ..results import VarianceResult


    steps_per_azimuth = resolve_steps_per_azimuth(n_azimuth, steps_per_azimuth)
    check_grid(n_azimuth, steps_per_azimuth)
    if isinstance(n_realizations, bool) or not isinstance(n_realizations, int) or n_realizations < 2:
        raise InputError("n_realizations", n_realizations, "an integer >= 2 (a standard error needs two)")
    case0 = replace(case, gust=replace(case.gust, u_eta_rms_ratio=0.0))
    mult, T = classical_floquet(case0)
    rho_max = check_stable(mult, T, "the classical system (Eq. 16) without u_eta")
    if settle_cycles is None:
        settle_cycles = int(min(max_cycles, math.ceil(math.log(tol) / math.log(rho_max)) + 2))
    key = jax.random.PRNGKey(seed) if key is None else key
    sys = classical_system(case)
    ba = bin_aero(case)
    T = sys.T
    n_steps = n_azimuth * steps_per_azimuth
    t0 = 0.5 * T / n_azimuth
    out = sys.outputs
    w = bin_weights(case)

    def per_bin(bi, ue):
        cycle = harmonic_rk4_cycle(lambda t: sys.A(t, bi.C, bi.omega, ue), lambda t: sys.b_gust(t, bi, ue),
                                   bi.omega, T, n_steps, steps_per_azimuth, t0)

        z = jax.lax.fori_loop(0, settle_cycles, lambda c, z: cycle(z, c)[0], jnp.zeros(2 * sys.n_dof, complex))
        _, zs = jax.lax.scan(cycle, z, settle_cycles + jnp.arange(record_cycles))
        y = zs @ out.T.astype(zs.dtype)  # (record_cycles, n_az, 4)
        return jnp.mean(jnp.abs(y) ** 2, axis=0), jnp.mean(jnp.real(y[..., 0] * jnp.conj(y[..., 2])), axis=0)

    def per_realization(r):
        ue = u_eta_components(case, key, r)
        p2, cw = jax.vmap(per_bin, in_axes=(0, None))(ba, ue)
        return jnp.einsum("i,itk->tk", w, p2), jnp.einsum("i,it->t", w, cw)

    p2, cw = jax.jit(jax.vmap(per_realization))(jnp.arange(n_realizations))
    p2, cw = np.asarray(p2), np.asarray(cw)
    m, se = p2.mean(0), p2.std(0, ddof=1) / math.sqrt(n_realizations)
    mw, mp = classical_mean_response(case0, n_azimuth=n_azimuth)
    return VarianceResult(
        method="classical-tf", psi_over_pi=azimuth_grid(n_azimuth) / np.pi,
        var_w=m[:, 0], var_phi=m[:, 1], stderr_var_w=se[:, 0], stderr_var_phi=se[:, 1],
        var_wdot=m[:, 2], var_phidot=m[:, 3], cov_w_wdot=cw.mean(0), mean_w=np.asarray(mw),
        mean_phi=np.asarray(mp),
        info=dict(n_bins=case.gust.n_bins, bin_width_hz=case.gust.bin_width_hz, u_eta=True,
                  n_realizations=n_realizations, seed=seed, settle_cycles=settle_cycles,
                  record_cycles=record_cycles, steps_per_period=n_steps, integrator="rk4 from rest",
                  floquet_rho_max_without_u_eta=float(rho_max),
                  note="mean response shown for u_eta = 0 (the periodic part)"))


def variance_from_cli(case, args):
    """Adapter for ``jaxblade variance --method classical-tf``."""
    n_az = int(getattr(args, "azimuth_bins", 100))
    if case.gust.u_eta_rms_ratio != 0:
        return classical_tf_u_eta(case, n_realizations=max(2, min(int(getattr(args, "realizations", 16)), 64)),
                                  n_azimuth=n_az, seed=int(getattr(args, "seed", 0)))
    return classical_tf_variance(case, n_azimuth=n_az)
