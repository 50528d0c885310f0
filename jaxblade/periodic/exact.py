"""Exact periodic steady-state variance (docs/model.md section 9): the classical model's
(Eq. 16, per gust bin) and the ONERA model's (Eq. 17), the latter in continuous time
and in the discrete time of the Monte Carlo solver's discretization.

For a gust bin omega_i and alpha_G = Re[e^{i omega_i t}], the state is
x = Re[p(t) e^{i omega_i t}] with p the T-periodic solution of
pdot = (A(t) - i omega_i) p + B(t), from the monodromy matrix
(:func:`jaxblade.periodic.steady.periodic_steady_state_stages`: one period of integration, one
linear solve). The tip response y = c p e^{i omega t} is H_c + i H_s, so Eqs. 27-29
(:func:`jaxblade.periodic.responses.variance_from_responses`) give the variance with no
transient and no sampling error. For Shinozuka's representation of alpha_G on the same
bins this is exactly the ensemble variance the Monte Carlo converges to (the
response to sum_i A_i cos(omega_i t + Phi_i) has variance sum_i A_i^2/2 |y_i|^2 over
the phases).

The classical model's bins are frequency-matched systems (C at the bin's frequency):
where one's period map is not a contraction (the low bins of a wing of one's own) the
bin is solved by harmonic balance instead (:func:`classical_hill_responses`), and the
blade's stability is the p-k model's (:func:`classical_blade_verdict`), not the bins'
multipliers (docs/model.md section 9.3, "classical-exact's verdict").

Accuracy: the step maps are fourth order (RK4 or Magnus-4); the defaults
(RK4, 200 steps a period) give the classical variances to about 1e-8 relative
(checked against 1600 steps RK4 and Magnus-4, which agree to 4e-10; the tests check
step doubling). Magnus-4 (one expm a step) was less accurate per cost here.

Everything here is differentiable in every physical leaf (the stability check is a
separate host-side step); see :mod:`jaxblade.analysis.sensitivity`.
"""

from __future__ import annotations

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np

from ..compiled import by_value, jitted
from ..systems.build import check_rotor, flight, frozen_stream_verdict, rotor_case
from ..aero.stream import pulsating_stream
from ..checks import choice, concrete_values
from ..analysis.flutter import pk_stability
from ..errors import InputError, UnstableSystemError
from ..integrate.discretize import (MAGNUS_SUBSTEPS, check_finite_map, discretize_periodic, magnus_substeps,
                                   steps_per_cycle)
from ..integrate.timegrid import highest_frequency_hz
from ..limits import check_resources, step_map_estimate
from ..integrate.maps import METHODS
from ..systems.classical import bin_table, mean_system
from ..systems.onera import StateLayout
from ..systems.build import bin_aero, check_classical_rotor, classical_parts, onera_mean_input, onera_parts
from .floquet import (check_stable, confirmed_stable, floquet_multipliers, growth_rate, maps_monodromy, monodromy,
                      monodromy_of_maps, monodromy_stages, periodic_start)
from .responses import (
    DEFAULT_STEPS_PER_PERIOD,
    bin_weights,
    resolve_steps_per_azimuth,
    sample_grid_over_pi,
    variance_from_responses,
    variance_result,
)
from .steady import periodic_steady_state_stages, stage_times
from .stepcount import periodic_grid, steps_per_period
from .unstable_mode import ONERA_CAUSE, onera_q_index, unstable_modes, with_unstable_modes

__all__ = [
    "classical_multipliers",
    "classical_floquet",
    "classical_exact_responses",
    "classical_mean_response",
    "classical_variance_curves",
    "classical_exact_variance",
    "onera_exact_responses",
    "onera_multipliers",
    "onera_monodromy",
    "classical_monodromies",
    "classical_named_instability",
    "onera_named_instability",
    "onera_mean_response",
    "onera_variance_curves",
    "onera_exact_variance",
    "onera_discrete_maps",
    "onera_discrete_variance_curves",
    "discrete_stride",
    "discrete_substeps",
    "traced_discrete_substeps",
    "DEFAULT_METHOD",
    "DEFAULT_STEPS_PER_AZIMUTH",
]

DEFAULT_METHOD = "rk4"
#: Bins integrated together (vectorized); the groups in turn (``lax.map``): a group's
#: working set stays in cache, where all bins at once (40 in the paper's case) did not.
BIN_BATCH = 8
#: Bins integrated together where A(t) is the same for every bin (ONERA): their columns
#: side by side in one real product with A (``periodic.steady._rk4_products``), groups
#: of this many in turn, so the recorded states stay bounded whatever the bin count.
SHARED_BIN_BATCH = 40
DEFAULT_STEPS_PER_AZIMUTH = None


def check_periodic(case, method_name, instead):
    if case.gust.u_eta_rms_ratio != 0:
        raise InputError("u_eta_rms_ratio", case.gust.u_eta_rms_ratio,
                         f"0 for {method_name} (random coefficients are not periodic; use {instead})")


# ---------------------------------------------------------------- classical (Eq. 16)


def classical_multipliers(case, parts=None, *, n_steps: int = DEFAULT_STEPS_PER_PERIOD, method: str = DEFAULT_METHOD):
    """Floquet multipliers (n_bins, 2N) of every gust bin's homogeneous system (with C
    at the bin's frequency the homogeneous system differs from bin to bin). parts: the
    case's ``systems.build.classical_parts`` where already assembled (else assembled
    here; the same values). Pure."""
    mono, bins = _classical_bin_monodromy(case, n_steps, method, parts)
    return jax.lax.map(lambda bi: floquet_multipliers(mono(bi)), bins, batch_size=BIN_BATCH)


def classical_monodromies(case, parts=None, *, n_steps: int = DEFAULT_STEPS_PER_PERIOD,
                          method: str = DEFAULT_METHOD):
    """The monodromy matrices (n_bins, 2N, 2N) of every gust bin's homogeneous system
    (state [q, qd], q = [W, Phi]), the matrices whose eigenvalues
    :func:`classical_multipliers` gives (parts as there). Pure."""
    mono, bins = _classical_bin_monodromy(case, n_steps, method, parts)
    return jax.lax.map(mono, bins, batch_size=BIN_BATCH)


def _classical_bin_monodromy(case, n_steps, method, parts):
    # (bin -> its monodromy, the bins) of the classical system of a case
    sys, bins = classical_parts(case) if parts is None else parts
    table = bin_table(sys, bins, stage_times(0.0, sys.T, n_steps, method))
    return (lambda bi: monodromy_stages(table(bi)[0], sys.T, method)), bins


def _classical_structure(case):
    # the structural matrices of the classical system (for naming its modes)
    sys = classical_parts(case)[0]
    return sys.Ms, sys.Ks


def classical_named_instability(exc, case, n_steps: int, method: str = DEFAULT_METHOD):
    """``exc`` (an UnstableSystemError of the classical system's bins) with the unstable
    modes of its worst bin named (:func:`jaxblade.periodic.unstable_mode.unstable_modes`;
    the bin's frequency-matched system, whose homogeneous solutions are not motions of the
    blade: docs/model.md section 9) from the monodromies at the verdict's step count.
    Host side."""
    n = exc.n_steps or n_steps
    mono = np.asarray(jitted(classical_monodromies, n_steps=n, method=method)(case, classical_parts(case)))
    if not np.all(np.isfinite(mono)):
        return exc
    rho = np.array([np.max(np.abs(np.linalg.eigvals(m))) for m in mono])
    i = int(np.argmax(rho))
    Ms, Ks = (np.asarray(a) for a in jitted(_classical_structure)(case))
    T = 2 * np.pi / float(rotor_case(case).flow.omega)
    modes = unstable_modes(mono[i], T, Ms, Ks, case.sizes.n_flap, np.arange(case.sizes.n_dof))
    f = bin_centres_hz(rotor_case(case).gust)[i]
    for m in modes:
        m["bin_hz"] = float(f)
    named = with_unstable_modes(exc, modes)
    return UnstableSystemError(str(named).replace("; the growing Floquet mode is", f"; at the bin f = {f:.4g} Hz the "
                                                  "growing Floquet mode is", 1),
                               multiplier=named.multiplier, growth_rate=named.growth_rate, modes=modes,
                               n_steps=named.n_steps)


def classical_floquet(case, *, n_steps: int = DEFAULT_STEPS_PER_PERIOD, method: str = DEFAULT_METHOD):
    """:func:`classical_multipliers` (jitted) and the period T (s), host side."""
    case = rotor_case(case)
    rho = jitted(classical_multipliers, n_steps=n_steps, method=method)(case, classical_parts(case))
    return rho, 2 * np.pi / float(case.flow.omega)


def classical_exact_responses(case, parts=None, *, n_azimuth: int = 100,
                              steps_per_azimuth: int = DEFAULT_STEPS_PER_AZIMUTH, method: str = DEFAULT_METHOD,
                              f_hz=None):
    """Per-bin tip responses y = H_c + i H_s (n_bins, n_azimuth, 4) of the periodic
    steady state at psi_k = 2 pi k / n (the one azimuth grid, :func:`sample_grid_over_pi`),
    and the multipliers (n_bins, 2N); at the bins f_hz (Hz, > 0) instead of the case's
    gust bins where given. parts as :func:`classical_multipliers`. Traceable (no checks
    on values)."""
    sys, bins = classical_parts(case) if parts is None else parts
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    steps_per_azimuth = resolve_steps_per_azimuth(n_azimuth, steps_per_azimuth)
    T = sys.T
    t0 = 0.0  # the one azimuth grid: t_k = k T / n (docs/model.md, section 9)
    bins = bins if f_hz is None else bin_aero(case, f_hz)
    # each bin's A(t), b(t) at every stage time at once, out of the sequential loop
    table = bin_table(sys, bins, stage_times(t0, T, n_azimuth * steps_per_azimuth, method))

    def one(bi):
        ss = periodic_steady_state_stages(*table(bi), bi.omega, T, n_out=n_azimuth, method=method)
        ts = t0 + T * jnp.arange(n_azimuth) / n_azimuth
        y = (ss.p @ sys.outputs.T.astype(ss.p.dtype)) * jnp.exp(1j * bi.omega * ts)[:, None]
        return y, ss.multipliers

    return jax.lax.map(one, bins, batch_size=BIN_BATCH)


#: Harmonics +-K of the harmonic-balance (Hill) solve of a bin whose frequency-matched
#: system the period map cannot take (:func:`classical_hill_responses`).
HILL_HARMONICS = 12
#: Samples of A(t), b(t) a period for their Fourier coefficients, per harmonic kept
#: (A's harmonics decay geometrically in mu: 8 K samples leave no aliasing at 1e-16).
HILL_SAMPLES_PER_HARMONIC = 8
#: Largest 2-norm condition number of the Hill matrix accepted: the solve's relative
#: rounding error is about cond * 2.2e-16, so 1e8 keeps it below 2e-8, the periodic
#: methods' integration accuracy (module docstring); above it the bin is at (or next
#: to) a resonance of its frequency-matched system, where the response is unbounded.
HILL_COND_MAX = 1e8
#: Largest share of the outermost harmonics +-K in the response (relative to the
#: largest harmonic) accepted: the truncation's error bound.
HILL_TAIL_MAX = 1e-10


def classical_hill_responses(case, parts=None, *, n_azimuth: int = 100, n_harmonics: int = HILL_HARMONICS,
                             f_hz=None):
    """Per-bin tip responses y (n_bins, n_azimuth, 4) of the periodic steady state at
    psi_k = 2 pi k / n, as :func:`classical_exact_responses`, by harmonic balance
    instead of the period map: p(t) = sum_{|k| <= K} P_k e^{i k Omega t} solves
    pdot = (A(t) - i omega) p + b(t) when

        i (omega + k Omega) P_k - sum_l A_{k-l} P_l = b_k,   |k| <= K

    (A_k, b_k the Fourier coefficients of A(t), b(t) over the period, from 8 K samples).
    Nothing integrates the homogeneous system, so a frequency-matched system with
    Floquet multipliers far outside the unit circle (the low bins' of the classical
    model) costs nothing and loses no digits; the solution is unique unless the Hill
    matrix is singular (omega + k Omega at an eigenvalue: resonance). At mu = 0 it is
    the frequency response (i omega - A)^{-1} b exactly. Returns (y, cond (n_bins,),
    the Hill matrix's 2-norm condition number, tail (n_bins,), max |P_{+-K}| / max
    |P_k|). Traceable; at the bins f_hz (Hz) where given; parts as
    :func:`classical_multipliers`."""
    sys, bins = classical_parts(case) if parts is None else parts
    case = rotor_case(case)
    bins = bins if f_hz is None else bin_aero(case, f_hz)
    T = sys.T
    K = int(n_harmonics)
    m = HILL_SAMPLES_PER_HARMONIC * K + 1
    table = bin_table(sys, bins, T * jnp.arange(m) / m)
    ks = jnp.arange(-K, K + 1)
    Om = 2.0 * jnp.pi / T
    ts = T * jnp.arange(n_azimuth) / n_azimuth

    def one(bi):
        A_t, b_t = table(bi)
        n = b_t.shape[-1]
        Ah, bh = jnp.fft.fft(A_t, axis=0) / m, jnp.fft.fft(b_t, axis=0) / m
        L = ks.shape[0]
        H = -Ah[(ks[:, None] - ks[None, :]) % m]  # (L, L, n, n): block (k, l) = -A_{k-l}
        H = H + (1j * (bi.omega + ks * Om))[:, None, None, None] * (jnp.eye(L)[:, :, None, None] * jnp.eye(n))
        H = jnp.transpose(H, (0, 2, 1, 3)).reshape(L * n, L * n)
        P = jnp.linalg.solve(H, bh[ks % m].reshape(-1)).reshape(L, n)
        p = jnp.exp(1j * Om * ts[:, None] * ks[None, :]) @ P
        y = (p @ sys.outputs.T.astype(p.dtype)) * jnp.exp(1j * bi.omega * ts)[:, None]
        size = jnp.linalg.norm(P, axis=1)
        tail = jnp.maximum(size[0], size[-1]) / jnp.maximum(jnp.max(size), 1e-300)
        return y, equilibrated_cond(jax.lax.stop_gradient(H)), jax.lax.stop_gradient(tail)

    return jax.lax.map(one, bins, batch_size=BIN_BATCH)


def equilibrated_cond(H):
    """2-norm condition number of H (n, n) after scaling its rows, then its columns, to
    unit largest modulus: the first-order form's rows differ by the squared natural
    frequencies, which the plain condition number counts as ill-conditioning although
    the pivoted solve does not lose digits to it; the scaled one measures the distance
    to a singular matrix (a resonance). Traceable."""
    H = H / jnp.max(jnp.abs(H), axis=1, keepdims=True)
    H = H / jnp.max(jnp.abs(H), axis=0, keepdims=True)
    return jnp.linalg.cond(H)


def classical_mean_response(case, parts=None, *, n_azimuth: int = 100,
                            steps_per_azimuth: int = DEFAULT_STEPS_PER_AZIMUTH, method: str = DEFAULT_METHOD):
    """The periodic mean response to theta0 (w_tip in m, phi_tip in rad, each
    (n_azimuth,)) at psi_k = 2 pi k / n, with Theodorsen's C on the motion taken
    at k_Omega (the forcing's fundamental). Zero when theta0 = 0 (linear model). A rotor
    case: the response to its pitch, pitch rates and inflow
    (``systems.classical.ClassicalSystem.b_mean``). parts as :func:`classical_multipliers`. Pure."""
    sys = (classical_parts(case) if parts is None else parts)[0]
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    steps_per_azimuth = resolve_steps_per_azimuth(n_azimuth, steps_per_azimuth)
    T = sys.T
    t0 = 0.0  # the one azimuth grid: t_k = k T / n (docs/model.md, section 9)
    A_tab, b_tab = jax.vmap(lambda t: mean_system(sys, t))(stage_times(t0, T, n_azimuth * steps_per_azimuth, method))
    ss = periodic_steady_state_stages(A_tab, b_tab, 0.0, T, n_out=n_azimuth, method=method, multipliers=False)
    y = jnp.real(ss.p @ sys.outputs.T)
    return y[:, 0], y[:, 1]


def classical_variance_curves(case, parts=None, *, n_azimuth: int = 100,
                              steps_per_azimuth: int = DEFAULT_STEPS_PER_AZIMUTH, method: str = DEFAULT_METHOD,
                              hill_bins: tuple = (), n_harmonics: int = HILL_HARMONICS):
    """Exact classical variances against azimuth (dict of (n_azimuth,) jnp arrays, see
    :func:`jaxblade.periodic.responses.variance_from_responses`) plus 'multipliers'
    (n_bins, 2N). hill_bins (static): the bins (indices) solved by harmonic balance
    with n_harmonics (:func:`classical_hill_responses`) instead of the period map, the
    choice :func:`classical_bin_plan` makes; parts as :func:`classical_multipliers`. Pure
    and differentiable (jax.grad, jax.jacfwd); no stability check."""
    parts = classical_parts(case) if parts is None else parts
    y, mult = classical_exact_responses(case, parts, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth,
                                        method=method)
    if hill_bins:
        idx = jnp.asarray(hill_bins)
        f_hz = (case.gust.f_lo_hz + (idx + 0.5) * case.gust.bin_width_hz  # as bin_centres_hz, traceable
                if case.gust.bin_edges_hz is None else jnp.asarray(case.gust.bin_centres_hz())[idx])
        yh = classical_hill_responses(case, parts, n_azimuth=n_azimuth, n_harmonics=n_harmonics, f_hz=f_hz)[0]
        y = y.at[idx].set(yh)
    v = variance_from_responses(y, bin_weights(case))
    v["multipliers"] = mult
    return v


def classical_exact_variance(case, *, n_azimuth: int = 100, steps_per_azimuth: int = DEFAULT_STEPS_PER_AZIMUTH,
                             method: str = DEFAULT_METHOD):
    """Exact periodic steady-state variance of the classical model (VarianceResult,
    method 'classical-exact'). u_eta must be 0 (the system is then periodic). A rotor
    case with Rotor.turbulence = "rotational" is refused (InputError): its method is
    :func:`jaxblade.periodic.classical_rotational.classical_rotational_variance`.

    Each bin's system is frequency-matched (C at the bin's frequency): it describes
    the blade at that forcing frequency only, and its homogeneous solutions are not
    motions of the blade (docs/model.md section 9, "classical-exact's verdict"). So:
    the response at a bin is the period map's periodic solve where that map is a
    contraction (every Floquet multiplier |rho| < 1, the paper's cases), else the
    harmonic-balance solve (:func:`classical_hill_responses`), which needs no decay;
    UnstableSystemError only where that solve is at a resonance (the scaled Hill
    matrix's condition number above HILL_COND_MAX). The blade's stability is the p-k
    model's at the stream's speeds (:func:`jaxblade.analysis.flutter.pk_stability`):
    UnstableSystemError (its mode and growth rate) where it is unstable, else its
    verdict in ``info['stability']``. A rotor case keeps the Floquet check of every
    bin (no p-k model of the rotating blade): UnstableSystemError naming the bin."""
    choice("method", method, METHODS)
    check_classical_rotor(case)
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    check_periodic(case, "classical-exact", "classical-tf")
    steps_per_azimuth = periodic_grid(case, n_azimuth, steps_per_azimuth, state_size=2 * case.sizes.n_dof)
    T = 2 * np.pi / float(case.flow.omega)
    info = dict(n_bins=case.gust.n_bins, bin_width_hz=case.gust.bin_width_hz, integrator=method)
    stability = classical_blade_verdict(case)
    parts = classical_parts(case)  # one assembly for every program below
    if stability is None:  # the rotating blade: every bin's Floquet check
        def curves(spa):
            return jitted(classical_variance_curves, n_azimuth=n_azimuth, steps_per_azimuth=spa,
                          method=method)(case, parts)

        try:
            v, rho_max, steps_per_azimuth = _confirmed_curves(
                curves, lambda n: jitted(classical_multipliers, n_steps=n, method=method)(case, parts),
                T, "the classical system (Eq. 16)", n_azimuth, steps_per_azimuth,
                bins_hz=bin_centres_hz(case.gust), cause=classical_cause(case))
        except UnstableSystemError as exc:
            raise classical_named_instability(exc, case, n_azimuth * steps_per_azimuth, method) from None
        info.update(floquet_max_modulus=float(rho_max), floquet_growth_rate_per_s=growth_rate(rho_max, T))
    else:
        v, bins_info = _classical_bin_curves(case, parts, n_azimuth, steps_per_azimuth, method, T)
        info.update(bins_info, stability=stability)
    mw, mp = jitted(classical_mean_response, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth)(case, parts)
    info.update(steps_per_cycle=n_azimuth * steps_per_azimuth)
    return variance_result("classical-exact", v, sample_grid_over_pi(n_azimuth), mean_w=mw, mean_phi=mp, info=info)


def _hill_at(case, parts, f_hz, *, n_azimuth, n_harmonics):
    # positional f_hz for jitted (its program cache takes positional arguments)
    return classical_hill_responses(case, parts, n_azimuth=n_azimuth, n_harmonics=n_harmonics, f_hz=f_hz)


#: the p-k verdict once per case value: a warm call would otherwise sweep the p-k grid again
_pk_stability = by_value(pk_stability)


def classical_blade_verdict(case) -> dict | None:
    """The classical blade's stability (host side): the p-k verdict at the stream's
    speeds (:func:`jaxblade.analysis.flutter.pk_stability`) of a nonrotating blade,
    UnstableSystemError (the branch, its growth rate and frequency) where it is
    unstable; None for a rotor case (no p-k model of the rotating blade: the caller
    keeps every bin's Floquet check)."""
    stability = frozen_stream_verdict(case, _pk_stability)
    if stability is not None and stability["verdict"] == "unstable":
        p = complex(stability["growth_rate_per_s"], 2 * np.pi * stability["frequency_hz"])
        lo, hi = stability["u_range_m_s"]
        T = 2 * np.pi / float(case.flow.omega)
        rho = complex(np.exp(p * T))  # the p-k root's growth over the period, as a multiplier
        raise UnstableSystemError(
            f"the blade is unstable in the classical model: the p-k branch {stability['mode']} has Re p = "
            f"{p.real:.6g} 1/s (growth rate; {stability['frequency_hz']:.4g} Hz) at u = {stability['u_m_s']:.6g} "
            f"m/s, within the stream's u0 (1 +- mu) = {lo:.6g}-{hi:.6g} m/s (over the period T = {T:.4g} s, "
            f"multiplier |e^(p T)| = {abs(rho):.6g}); no stationary variance exists "
            "(`jaxblade flutter --model classical` gives the flutter speed)",
            multiplier=rho, growth_rate=p.real)
    return stability


def _growing_bins(rho):
    """(per-bin largest |multiplier| (inf where not finite), the bins whose period map is
    not a contraction) from the multipliers (n_bins, 2N), host side."""
    rho = np.asarray(rho)
    rho_bin = np.where(np.all(np.isfinite(rho), axis=1), np.max(np.abs(np.nan_to_num(rho)), axis=1), np.inf)
    return rho_bin, np.flatnonzero(~(rho_bin < 1.0 - 1e-12))


def _hill_converged(case, parts, f_hz, n_azimuth):
    """The harmonic-balance responses at the bins f_hz (Hz) with the harmonics doubled
    from HILL_HARMONICS until the truncation is below HILL_TAIL_MAX (at most 8 times
    as many): (y, cond, tail, K), host side."""
    K = HILL_HARMONICS
    while True:
        yh, cond, tail = (np.asarray(a) for a in jitted(_hill_at, n_azimuth=n_azimuth, n_harmonics=K)(
            case, parts, jnp.asarray(f_hz)))
        if np.all(tail <= HILL_TAIL_MAX) or K >= 8 * HILL_HARMONICS:
            return yh, cond, tail, K
        K *= 2


def classical_bin_plan(case, *, n_azimuth: int = 100, steps_per_azimuth: int = DEFAULT_STEPS_PER_AZIMUTH,
                       method: str = DEFAULT_METHOD) -> dict:
    """The choice the concrete classical-exact makes per bin, for a traced call: from the
    values the trace carries (jax.grad, jacfwd over concrete inputs), the bins whose
    period map is not a contraction and the harmonics that converge there, as
    keywords of :func:`classical_variance_curves` (hill_bins, n_harmonics; static).
    Under jit or vmap (no values) every bin keeps the period map (hill_bins empty) and
    'planned' is False. Host side."""
    case = rotor_case(case)
    values = concrete_values(case)
    if values is None:
        return dict(hill_bins=(), n_harmonics=HILL_HARMONICS, planned=False)
    spa = resolve_steps_per_azimuth(n_azimuth, steps_per_azimuth)
    parts = classical_parts(values)
    rho = jitted(classical_multipliers, n_steps=n_azimuth * spa, method=method)(values, parts)
    matched = _growing_bins(rho)[1]
    if not matched.size:
        return dict(hill_bins=(), n_harmonics=HILL_HARMONICS, planned=True)
    K = _hill_converged(values, parts, bin_centres_hz(values.gust)[matched], n_azimuth)[3]
    return dict(hill_bins=tuple(int(i) for i in matched), n_harmonics=K, planned=True)


def _classical_bin_curves(case, parts, n_azimuth, steps_per_azimuth, method, T):
    """The classical variance curves of every bin (dict of (n_azimuth,) arrays) and their
    info: the period map's solve where its multipliers are inside the unit circle
    (the paper's cases: the bits of :func:`classical_variance_curves`), the
    harmonic-balance solve at the other bins (harmonics doubled until the truncation
    is below HILL_TAIL_MAX); UnstableSystemError at a resonance, InputError naming
    Flow.mu where the harmonics do not converge. Host side. The responses and their
    variances are two programs, so that the bins' period maps are solved once whether
    or not some bins then take the harmonic balance."""
    y, mult = jitted(classical_exact_responses, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth,
                     method=method)(case, parts)
    rho_bin, matched = _growing_bins(mult)
    f = bin_centres_hz(case.gust)
    info = dict(period_map_bins=int(f.size - matched.size), harmonic_balance_bins=int(matched.size))
    if not matched.size:
        rho_max = float(rho_bin.max())
        v = jitted(variance_from_responses)(y, bin_weights(case))
        return v, dict(info, floquet_max_modulus=rho_max, floquet_growth_rate_per_s=growth_rate(rho_max, T))
    yh, cond, tail, K = _hill_converged(case, parts, f[matched], n_azimuth)
    bad = np.flatnonzero(~(cond <= HILL_COND_MAX))
    if bad.size:
        i = int(bad[np.argmax(np.nan_to_num(cond[bad], nan=np.inf))])
        raise UnstableSystemError(
            f"the classical system (Eq. 16) is at a resonance at the gust bin f = {f[matched][i]:.4g} Hz: its "
            f"frequency-matched harmonic-balance matrix has condition number {cond[i]:.3g} (scaled; above "
            f"{HILL_COND_MAX:.0e}, where the solve's rounding error would exceed 2e-8), so the response there is "
            f"unbounded or not computable ({bad.size} of {f.size} bins); a band without that frequency (--band-hz) "
            "or the ONERA model (--method onera-exact) avoids it", multiplier=None, growth_rate=0.0)
    if not np.all(tail <= HILL_TAIL_MAX):
        raise InputError("Flow.mu", float(case.flow.mu), f"a pulsation whose harmonic-balance response converges "
                         f"in {K} harmonics (largest share of the outermost {float(np.max(tail)):.3g} > "
                         f"{HILL_TAIL_MAX:g}) at the bins the period map cannot take ({matched.size} of {f.size}, "
                         f"{f[matched].min():.4g}-{f[matched].max():.4g} Hz)")
    y = np.asarray(y).copy()
    y[matched] = yh
    v = jitted(variance_from_responses)(jnp.asarray(y), bin_weights(case))
    return v, dict(info, harmonic_balance_harmonics=K, harmonic_balance_max_cond=float(np.max(cond)),
                   harmonic_balance_bins_hz=[float(f[matched].min()), float(f[matched].max())])


# ---------------------------------------------------------------- ONERA (Eq. 17)
#
# Azimuth grid: the ONERA functions evaluate at t_k = k T / n_azimuth (psi_k = 2 pi k / n),
# the sample instants of the Monte Carlo solver (its default one azimuth bin per step).


def _onera_AB_fn(case, system):

    def AB(t):
        U, Ud = pulsating_stream(case.flow, t)
        return system.AB(U, Ud)

    return system, AB


def onera_exact_responses(case, system=None, *, n_azimuth: int = 100,
                          steps_per_azimuth: int | None = DEFAULT_STEPS_PER_AZIMUTH, method: str = DEFAULT_METHOD,
                          f_hz=None):
    """Continuous-time periodic steady state of the ONERA system for alpha_G =
    Re[e^{i omega_i t}] at each gust bin (alpha_G enters undifferentiated, as in the
    paper): tip responses y (n_bins, n_azimuth, 4) complex at t_k = k T/n_azimuth, and
    the multipliers (n_bins, n) (the same for every bin). system: the case's
    ``systems.build.onera_parts`` where already assembled (else assembled here; the same
    values). Traceable."""
    system = onera_parts(case) if system is None else system
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    steps_per_azimuth = resolve_steps_per_azimuth(n_azimuth, steps_per_azimuth)
    system, AB = _onera_AB_fn(case, system)
    T = 2.0 * jnp.pi / case.flow.omega
    f_hz = case.gust.bin_centres_hz() if f_hz is None else f_hz
    omegas = 2.0 * jnp.pi * jnp.asarray(f_hz)
    ts = T * jnp.arange(n_azimuth) / n_azimuth
    # A(t), B(t) at every stage time once (the same for every bin: only the shift -i omega differs)
    A_st, B_st = jax.vmap(AB)(stage_times(0.0, T, n_azimuth * steps_per_azimuth, method))

    def group(om):  # bins together: A and B are shared, the bins' columns side by side
        ss = periodic_steady_state_stages(A_st, B_st.astype(complex), om, T, n_out=n_azimuth, method=method)
        y = (ss.p @ system.outputs.T.astype(ss.p.dtype)) * jnp.exp(1j * om[:, None] * ts)[:, :, None]
        return y, ss.multipliers

    return _in_groups(group, omegas, SHARED_BIN_BATCH)


def _in_groups(fn, x, size: int):
    """fn over x (k, ...) in groups of at most ``size`` rows, the groups in turn
    (``lax.map``; the last one padded with x's last row): the working set of one
    group, whatever k. fn takes and returns arrays with a leading axis of the group."""
    k = x.shape[0]
    if k <= size:
        return fn(x)
    n_groups = -(-k // size)
    xp = jnp.concatenate([x, jnp.repeat(x[-1:], n_groups * size - k, axis=0)]).reshape((n_groups, size) + x.shape[1:])
    out = jax.lax.map(fn, xp)
    return jax.tree_util.tree_map(lambda y: y.reshape((n_groups * size,) + y.shape[2:])[:k], out)


def onera_multipliers(case, system=None, *, n_steps: int = DEFAULT_STEPS_PER_PERIOD, method: str = DEFAULT_METHOD):
    """Floquet multipliers (n,) of the homogeneous ONERA system over one period, by
    ``n_steps`` steps of ``method`` (largest modulus first); system as
    :func:`onera_exact_responses`. Pure."""
    return floquet_multipliers(onera_monodromy(case, system, n_steps=n_steps, method=method))


def onera_monodromy(case, system=None, *, n_steps: int = DEFAULT_STEPS_PER_PERIOD, method: str = DEFAULT_METHOD):
    """The monodromy matrix (n, n) of the homogeneous ONERA system over one period, by
    ``n_steps`` steps of ``method``; system as :func:`onera_exact_responses`. Pure."""
    system = onera_parts(case) if system is None else system
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    _, AB = _onera_AB_fn(case, system)
    return monodromy(lambda t: AB(t)[0], 2.0 * jnp.pi / case.flow.omega, n_steps, method)


def _onera_structure(case):
    # the structural matrices of the ONERA system (for naming its modes)
    system = onera_parts(case)
    return system.M, system.K


def onera_named_instability(exc, case, n_steps: int, method: str = DEFAULT_METHOD):
    """``exc`` (an UnstableSystemError of the ONERA system) with its unstable modes named
    (:func:`jaxblade.periodic.unstable_mode.unstable_modes`) from the monodromy at the
    verdict's step count (its ``n_steps``, else ``n_steps``). Host side."""
    n = exc.n_steps or n_steps
    mono = np.asarray(jitted(onera_monodromy, n_steps=n, method=method)(case, onera_parts(case)))
    M, K = (np.asarray(a) for a in jitted(_onera_structure)(case))
    T = 2 * np.pi / float(rotor_case(case).flow.omega)
    return with_unstable_modes(exc, unstable_modes(mono, T, M, K, case.sizes.n_flap, _q_index(case)))


def _q_index(case) -> np.ndarray:
    # the [W, Phi] entries of the ONERA state (the naming of a mode)
    return onera_q_index(StateLayout(case.sizes.n_flap, case.sizes.n_torsion, case.sizes.n_elements))


def onera_mean_response(case, system=None, *, n_azimuth: int = 100,
                        steps_per_azimuth: int | None = DEFAULT_STEPS_PER_AZIMUTH, method: str = DEFAULT_METHOD):
    """Periodic mean response to theta0 of the ONERA system: (w_tip m, phi_tip rad), each
    (n_azimuth,) at t_k = k T / n_azimuth; system as :func:`onera_exact_responses`. Pure."""
    system = onera_parts(case) if system is None else system
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    steps_per_azimuth = resolve_steps_per_azimuth(n_azimuth, steps_per_azimuth)
    T = 2.0 * jnp.pi / case.flow.omega
    Ab = onera_mean_input(case, system)  # theta0, or a rotor's pitch and inflow
    A_tab, b_tab = jax.vmap(Ab)(stage_times(0.0, T, n_azimuth * steps_per_azimuth, method))
    ss = periodic_steady_state_stages(A_tab, b_tab, 0.0, T, n_out=n_azimuth, method=method, multipliers=False)
    y = jnp.real(ss.p @ system.outputs.T)
    return y[:, 0], y[:, 1]


def onera_variance_curves(case, system=None, *, n_azimuth: int = 100,
                          steps_per_azimuth: int | None = DEFAULT_STEPS_PER_AZIMUTH, method: str = DEFAULT_METHOD):
    """Exact continuous-time ONERA variances against azimuth (dict of (n_azimuth,)
    arrays as :func:`jaxblade.periodic.responses.variance_from_responses`, plus 'multipliers').
    Pure and differentiable in every leaf (blade, flow, onera, gust.alpha_psd), by
    jax.grad and jax.jacfwd alike; system as :func:`onera_exact_responses`."""
    y, mult = onera_exact_responses(case, system, n_azimuth=n_azimuth, steps_per_azimuth=steps_per_azimuth,
                                    method=method)
    v = variance_from_responses(y, bin_weights(case))
    v["multipliers"] = mult[0]
    return v


def onera_discrete_maps(case, system=None, *, dt, P, substeps: int = MAGNUS_SUBSTEPS):
    """The Monte Carlo solver's per-step maps of one cycle (P = T/dt steps of dt s):
    :func:`jaxblade.integrate.discretize.discretize_periodic` of the ONERA system; system
    as :func:`onera_exact_responses`. Pure."""
    system = onera_parts(case) if system is None else system
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    return discretize_periodic(system, case.flow, dt, P, substeps)


def onera_discrete_variance_curves(case, dt: float = 1.0 / 800.0, *, P: int | None = None,
                                   substeps: int | None = None, pm=None, system=None):
    """The exact variance of the Monte Carlo solver's discrete-time system: the
    per-step maps of :func:`jaxblade.integrate.discretize.discretize_periodic` (Magnus-4, alpha_G
    sampled and held first-order between samples, x_{k+1} = Phi_k x_k + G0_k u_k +
    G1_k u_{k+1}) driven by u_k = Re[e^{i omega t_k}]. With x_k = Re[p_k e^{i omega t_k}],
    p_{k+1} = e^{-i omega dt} (Phi_k p_k + G0_k) + G1_k, periodic over the P = T/dt
    steps of a cycle: one product of affine maps and one solve per bin.

    Returns the dict of :func:`onera_variance_curves` at the P sample instants
    t_k = k dt (and 'multipliers'). dt must divide T (host-side check; under jit pass
    P = T/dt, static). pm: the step maps if already computed (:func:`onera_discrete_maps`);
    system as :func:`onera_exact_responses`.
    """
    system = onera_parts(case) if system is None else system
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    P = steps_per_cycle(case.flow, dt) if P is None else P
    if pm is None:
        pm = discretize_periodic(system, case.flow, dt, P, substeps or MAGNUS_SUBSTEPS)
    n = pm.Phi.shape[-1]
    omegas = 2.0 * jnp.pi * jnp.asarray(case.gust.bin_centres_hz())
    ts = dt * jnp.arange(P)

    def one(om):
        # the affine step maps as (n + 1)-square matrices [[ph Phi_k, ph G0_k + G1_k], [0, 1]],
        # and their cumulative products Y_k (every step's state is needed, not only the period's)
        ph = jnp.exp(-1j * om * dt)
        top = jnp.concatenate([ph * pm.Phi, (ph * pm.G0 + pm.G1)[:, :, None]], axis=2)
        aug = jnp.concatenate([top, jnp.zeros((P, 1, n + 1), top.dtype).at[:, 0, n].set(1.0)], axis=1)

        def body(Y, Mk):
            Y1 = Mk @ Y
            return Y1, Y1

        eye = jnp.eye(n + 1, dtype=complex)
        _, Ys = jax.lax.scan(body, eye, aug)
        Ys = jnp.concatenate([eye[None], Ys], axis=0)  # Y_k, k = 0..P
        p0 = periodic_start(Ys[-1, :n, :n], Ys[-1, :n, n])
        p = jnp.einsum("kij,j->ki", Ys[:-1, :n, :n], p0) + Ys[:-1, :n, n]
        return (p @ system.outputs.T.astype(p.dtype)) * jnp.exp(1j * om * ts)[:, None]

    y = jax.vmap(one)(omegas)
    v = variance_from_responses(y, bin_weights(case))
    v["multipliers"] = floquet_multipliers(maps_monodromy(pm.Phi))
    return v


def discrete_stride(P: int, n_azimuth: int | None) -> int:
    """The steps between the ``n_azimuth`` sample instants t_k = k T / n_azimuth of the
    discrete method's P = T/dt steps a cycle (None: every step, P instants). InputError
    naming n_azimuth unless it divides P: the discrete system has states at its steps only."""
    if n_azimuth is None:
        return 1
    if int(n_azimuth) < 1 or P % int(n_azimuth):
        raise InputError("n_azimuth", n_azimuth, f"a divisor of the P = T/dt = {P} steps of a cycle with "
                         "discrete_dt (the discrete system has states at its steps only)")
    return P // int(n_azimuth)


def onera_exact_variance(case, *, n_azimuth: int | None = None,
                         steps_per_azimuth: int | None = DEFAULT_STEPS_PER_AZIMUTH,
                         method: str = DEFAULT_METHOD, discrete_dt: float | None = None):
    """Exact periodic steady-state variance of the ONERA model (VarianceResult, method
    'onera-exact') at n_azimuth (default 100) azimuths: the variance the Monte Carlo
    converges to. With ``discrete_dt`` (s), that of the Monte Carlo's discretization at
    that step instead (method 'onera-exact-discrete'), at n_azimuth instants among the
    P = T/dt steps of a cycle (n_azimuth must divide P; default P; steps_per_azimuth
    and method are then unused). u_eta must be 0. Raises UnstableSystemError if a
    Floquet multiplier is on or outside the unit circle. A rotor case with
    Rotor.turbulence = "rotational" is refused (InputError): its method is
    :func:`jaxblade.periodic.rotational.onera_rotational_variance`."""
    check_rotor(case)
    case = rotor_case(case)  # a rotor case: the rotor's period and reference stream
    check_periodic(case, "onera-exact", "onera-mc")
    T = 2 * np.pi / float(case.flow.omega)
    system = onera_parts(case)  # one assembly for every program below
    if discrete_dt is not None:
        P = steps_per_cycle(case.flow, discrete_dt)
        stride = discrete_stride(P, n_azimuth)
        # the step maps by the MC solver's own (jitted) route, then the periodic solve
        sub, setting = discrete_substeps(case, discrete_dt, P)
        pm = jitted(onera_discrete_maps, dt=discrete_dt, P=P, substeps=sub)(case, system)
        check_finite_map(pm, what=f"onera-exact --discrete's Magnus-4 step map (dt = {discrete_dt:g} s, {sub} "
                         "substeps)", name=setting[0], value=setting[1],
                         remedy="a smaller discrete_dt, or onera-exact without discrete_dt (RK4 at its own step count)")
        v = jitted(_discrete_curves, dt=discrete_dt, P=P)(case, pm, system)
        n_az, name, integ = P // stride, "onera-exact-discrete", (f"discrete maps of the MC solver, dt = "
                                                                  f"{discrete_dt:g} s, {sub} Magnus substeps")
        try:
            rho_max = check_stable(v.pop("multipliers"), T, "the ONERA system (Eq. 17)", cause=ONERA_CAUSE)
        except UnstableSystemError as exc:
            M, K = (np.asarray(a) for a in jitted(_onera_structure)(case))
            modes = unstable_modes(monodromy_of_maps(pm.Phi), T, M, K, case.sizes.n_flap, _q_index(case))
            raise with_unstable_modes(exc, modes) from None
        v = {k: x[::stride] for k, x in v.items()}
        mean_opts = dict(steps_per_azimuth=-(-steps_per_period(case) // n_az))
    else:
        n_azimuth = 100 if n_azimuth is None else n_azimuth
        choice("method", method, METHODS)
        steps_per_azimuth = periodic_grid(case, n_azimuth, steps_per_azimuth)

        def curves(spa):
            return jitted(onera_variance_curves, n_azimuth=n_azimuth, steps_per_azimuth=spa,
                          method=method)(case, system)

        try:
            v, rho_max, steps_per_azimuth = _confirmed_curves(
                curves, lambda n: jitted(onera_multipliers, n_steps=n, method=method)(case, system),
                T, "the ONERA system (Eq. 17)", n_azimuth, steps_per_azimuth, cause=ONERA_CAUSE)
        except UnstableSystemError as exc:
            raise onera_named_instability(exc, case, n_azimuth * steps_per_azimuth, method) from None
        n_az, name, integ = n_azimuth, "onera-exact", method
        mean_opts = dict(steps_per_azimuth=steps_per_azimuth)
    mw, mp = jitted(onera_mean_response, n_azimuth=n_az, **mean_opts)(case, system)
    return variance_result(name, v, sample_grid_over_pi(n_az), mean_w=mw, mean_phi=mp,
                           info=dict(n_bins=case.gust.n_bins, bin_width_hz=case.gust.bin_width_hz,
                                     integrator=integ, floquet_max_modulus=float(rho_max),
                                     steps_per_cycle=n_az * mean_opts["steps_per_azimuth"],
                                     floquet_growth_rate_per_s=growth_rate(rho_max, T),
                                     azimuth="sample instants t_k = k T / n (psi = 2 k / n, in pi)"))


def discrete_substeps(case, dt, P):
    """(substeps, (name, value)): the Magnus-4 substeps of a step of dt s for the rotor
    case's fastest rate (:func:`jaxblade.integrate.discretize.magnus_substeps`), and the
    setting that sets that rate (Onera.lam when the ONERA lag is the fastest, else
    discrete_dt), refused (InputError naming it) where the maps of the P steps exceed
    the resource limits. Host side."""
    f_hz, what = highest_frequency_hz(case)
    sub = magnus_substeps(dt, 2.0 * np.pi * f_hz)
    setting = ("Onera.lam", float(case.onera.lam)) if what.startswith("the ONERA lag") else ("discrete_dt", dt)
    est = step_map_estimate(P, sub, case.sizes.n_state + 3)
    check_resources(*setting, **dict(est, what=est["what"] + f", for {what}, {f_hz:.4g} Hz"))
    return sub, setting


def traced_discrete_substeps(case, dt, P) -> int:
    """:func:`discrete_substeps` of a traced case, the same count (it is static) from the
    values its trace carries (jax.grad, jacfwd over concrete inputs); InputError naming
    discrete_dt where the parameters that set it (blade, sizes, onera, flow, rotor) are
    traced under jit or vmap and so have no value to choose it from."""
    parts = concrete_values((case.blade, case.onera, case.flow, case.rotor))
    if parts is None:
        raise InputError("discrete_dt", dt, "None when the blade, onera or flow parameters are traced under jit or "
                         "vmap: the Magnus substeps of a step (static) follow the model's fastest rate, known only "
                         "from their values; call jaxblade.variance outside jit (grad and jacfwd pass), or use "
                         "onera-exact without discrete_dt")
    blade, onera, flow, rot = parts
    return discrete_substeps(replace(case, blade=blade, onera=onera, flow=flow, rotor=rot), dt, P)[0]


def _discrete_curves(case, pm, system, *, dt, P):
    # positional pm and system for jitted (arguments; dt and P static)
    return onera_discrete_variance_curves(case, dt, P=P, pm=pm, system=system)


def classical_cause(case) -> str:
    """What changes an unstable verdict, in the message (issue 29): the classical model's
    systems are frequency-matched (C(k) at each bin's own frequency, docs/model.md), and
    at low bins such a system can be unstable while the blade itself is stable. The
    blade's own verdict: the p-k flutter search, or for a rotating blade (which p-k does
    not take) the ONERA model's stability sweep over the rotation speed."""
    own = flight(case).own_stability
    return ("the classical model takes Theodorsen's C(k) at each bin's own frequency, and such a "
            f"frequency-matched system at a low bin can be unstable while the blade is not (compare {own}): a band "
            "that starts above the unstable bins (--band-hz) avoids it, and the ONERA model (--method onera-exact) "
            "has no frequency-matched systems")


def bin_centres_hz(gust) -> np.ndarray:
    """The centres (Hz) of a Gust's bins, host side: the frequencies an unstable-bin
    message names."""
    if gust.bin_edges_hz is not None:
        return gust.bin_centres_hz()
    return float(gust.f_lo_hz) + (np.arange(gust.n_bins) + 0.5) * float(gust.bin_width_hz)


def _confirmed_curves(curves, multipliers_at, T, label, n_azimuth, steps_per_azimuth, **where):
    """The variance curves at a step count whose stability verdict is confirmed
    (:func:`confirmed_stable`; ``where``: bins_hz and cause for its message): when the
    first count was too coarse, the curves again at the confirmed one. Returns (curves,
    rho_max, steps_per_azimuth)."""
    v = curves(steps_per_azimuth)
    rho_max, n = confirmed_stable(v.pop("multipliers"), T, label, n_azimuth * steps_per_azimuth, multipliers_at,
                                  **where)
    if n != n_azimuth * steps_per_azimuth:
        steps_per_azimuth = n // n_azimuth
        v = curves(steps_per_azimuth)
        v.pop("multipliers")
    return v, rho_max, steps_per_azimuth
