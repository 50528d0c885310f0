"""Single-record statistics: the variance the paper's direct time-domain method
estimates from ONE record, for many records at once (docs/model.md, "The paper's
numbers").

For alpha_G = sum_i A_i cos(omega_i t + Phi_i) (Shinozuka, A_i = sqrt(2 G_i df)) the
periodic steady state of the ONERA system is y(t) = sum_i A_i Re[Y_i(t) e^{i Phi_i}],
with Y_i the bin's complex tip response (:func:`jaxblade.periodic.exact.onera_exact_responses`,
at t_k = k T / n). Since Y_i(t + c T) = Y_i(t) e^{i omega_i c T}, a record of C whole
cycles is, at sample k of cycle c,

    y_r(t_k + c T) = Re sum_i A_i e^{i Phi_ri} e^{i omega_i c T} Y_i(t_k),

and its single-record variance (the paper's: over the cycles of one record) is
var_rk = mean_c y^2 - (mean_c y)^2. Over the phases its mean is
sum_i (A_i^2/2) |Y_i(t_k)|^2 (1 - |mean_c e^{i omega_i c T}|^2), the exact variance up to
the bins whose frequency is a multiple of Omega/C; but one record is not its mean:
pairs of bins with f_i +- f_j a multiple of Omega/2pi lock to the cycle (the record
repeats every 1/df) and their cross terms do not average out over cycles.

The records are in the periodic steady state (the transient of a record from rest is
left out) and use realization r's phases of the Monte Carlo
(``turbulence.synthesis.realization_phases``), so a record here is realization r of
``onera-mc`` after its transient, to the discretization error.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..compiled import jitted
from ..checks import integer, number, seed as check_seed
from ..errors import InputError
from ..systems.build import onera_parts
from ..turbulence.spectra import bins_from_gust
from ..turbulence.synthesis import STREAM_ALPHA_G, realization_phases
from .exact import onera_exact_responses
from .floquet import check_stable

__all__ = ["single_record_variances", "single_record_statistics"]


def single_record_variances(y, amplitudes, phases, omegas, T, n_cycles: int):
    """Single-record variances (R, n_t, n_out) of the records with ``phases`` (R, n_bins).

    y: (n_bins, n_t, n_out) complex bin responses at t_k (one cycle); amplitudes:
    (n_bins,) Shinozuka amplitudes (rad); omegas: (n_bins,) bin frequencies (rad/s);
    T: the period (s); n_cycles: C, the whole cycles of one record (static). Units:
    those of y squared (m^2, rad^2). Pure; memory R C n_t n_out.
    """
    c = jnp.arange(n_cycles)
    rot = jnp.exp(1j * omegas[:, None] * T * c[None, :])  # (n_bins, C)
    a = amplitudes[None, :] * jnp.exp(1j * phases)  # (R, n_bins)
    coef = a[:, :, None] * rot[None]  # (R, n_bins, C)
    nb, nt, no = y.shape
    rec = jnp.real(jnp.einsum("ric,ij->rcj", coef, y.reshape(nb, nt * no))).reshape(-1, n_cycles, nt, no)
    m = jnp.mean(rec, axis=1)
    return jnp.mean(rec**2, axis=1) - m**2


def _chunk(y, amplitudes, omegas, T, key, r0, *, n_chunk, n_bins, n_cycles):
    r = r0 + jnp.arange(n_chunk)
    phases = jax.vmap(lambda ri: realization_phases(key, ri, n_bins, STREAM_ALPHA_G))(r)
    return single_record_variances(y, amplitudes, phases, omegas, T, n_cycles)


def single_record_statistics(case, *, records: int = 1000, duration: float = 15.0, seed: int = 0,
                             n_azimuth: int = 100, chunk: int = 250) -> dict:
    """Single-record ONERA variances of ``records`` records of ``duration`` s (whole
    cycles of it), with the exact variance they estimate, for the case's gust bins.

    Returns dict: psi_over_pi (n_azimuth,) (t_k = k T/n); var_exact (n_azimuth, 2) of
    (w_tip m^2, phi_tip rad^2); var_single (records, n_azimuth, 2); n_cycles.
    Host side: checks the inputs and the ONERA system's stability (UnstableSystemError).
    """
    integer("records", records, lo=1, hi=10_000_000)
    number("duration", duration, lo=0.0, lo_open=True, allowed="a record length > 0 (s)")
    integer("n_azimuth", n_azimuth, lo=4, hi=100_000)
    integer("chunk", chunk, lo=1)
    s = check_seed(seed, "seed")
    T = 2 * np.pi / float(case.flow.omega)
    n_cycles = int(np.floor(duration / T + 1e-9))
    if n_cycles < 2:
        raise InputError("duration", duration, f"a record of at least 2 cycles (T = {T:g} s)")
    y, mult = jitted(onera_exact_responses, n_azimuth=n_azimuth)(case, onera_parts(case))
    check_stable(np.asarray(mult[0]), T, "the ONERA system (Eq. 17)")
    y = y[:, :, :2]  # w_tip, phi_tip
    bins, _ = bins_from_gust(case.gust)
    amp = bins.amplitudes()
    omegas = 2 * jnp.pi * jnp.asarray(bins.f_hz)
    var_exact = np.asarray(jnp.einsum("i,ikj->kj", amp**2 / 2, jnp.abs(y) ** 2))
    key = jax.random.PRNGKey(s)
    n_chunk = min(chunk, records)
    fn = jitted(_chunk, n_chunk=n_chunk, n_bins=case.gust.n_bins, n_cycles=n_cycles)
    out = [np.asarray(fn(y, amp, omegas, T, key, r0)) for r0 in range(0, records, n_chunk)]
    var_single = np.concatenate(out, axis=0)[:records]
    return dict(psi_over_pi=2.0 * np.arange(n_azimuth) / n_azimuth, var_exact=var_exact, var_single=var_single,
                n_cycles=n_cycles)
