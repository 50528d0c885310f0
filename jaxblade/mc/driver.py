"""Direct time-domain Monte Carlo variance of the ONERA blade (the paper's section
III.B and Eq. 17; MODEL.md section 9).

Each realization r integrates the ONERA system from rest with its own Shinozuka
phases (``turbulence.synthesis.realization_phases(key, r, ...)``: the stream
STREAM_ALPHA_G for alpha_G, STREAM_U_ETA for u_eta), and contributes, per
sample-in-cycle, the averages over its cycles after the transient of y and y^2 for
y = w_tip (m), phi_tip (rad), wdot_tip (m/s), phidot_tip (rad/s). The ensemble mean,
variance and the variance's standard error across realizations follow
(``stats.Accumulator``).

- u_eta = 0: the coefficients are periodic; the exact per-step maps
  (``discretize``) lifted into blocks of K steps run as one matmul per block over
  the (n, LANES) batch.
- u_eta != 0 (random parametric excitation): every realization has its own
  U(t) = u0 (1 + mu sin Omega t) + u_eta(t); RK4 (order 4) with the per-realization
  right-hand side, the dof mass inverted in closed form (``MassResolvent``).

Realizations run in lane batches of LANES = 128 (r = q LANES .. q LANES + 127; the
last padded with weight 0), each by the same compiled program, spread over every
local device (``sharding``); each batch returns its sums, which the host adds in
realization order. So a result does not depend, bit for bit, on the chunk (how many
realizations a call takes between checkpoints), the device count or a resume.

The alpha_G bins f_i = f_lo + (i - 1/2) df make alpha_G periodic over 2/df (2 s:
1600 steps at 1/800 s); each realization's samples over that period are one inverse
real FFT per lane batch. Stability is checked first (Floquet multipliers of the periodic
system): an unstable case raises UnstableSystemError. The transient is discarded for
``settle_time`` = ln(1/SETTLE_TOL) / (2 sigma), sigma the slowest Floquet decay rate
(the initial-condition part of the covariance decays like exp(-2 sigma t)), rounded
up to whole cycles.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os

import jax
import jax.numpy as jnp
import numpy as np

from ..integrate.discretize import discretize_periodic, steps_per_cycle
from ..integrate.lifted import lifted_blocks
from ..periodic.floquet import check_stable, growth_rate, multipliers_of_maps
from ..errors import InputError, UnstableSystemError
from ..integrate.lifted import lifted_cycles, periodic_table
from ..integrate.rk4 import rk4_cycles
from ..params import Case, as_dict
from ..results import VarianceResult
from .sharding import gather, sharded_chunk_sums
from ..systems.onera import onera_system, with_mass_resolvent
from .sums import Accumulator, bin_samples
from ..turbulence.synthesis import STREAM_ALPHA_G, STREAM_U_ETA, realization_phases

__all__ = ["onera_mc_variance", "variance_from_cli", "settle_cycles", "SETTLE_TOL", "DEFAULT_CHUNK"]

#: Relative size of the initial-condition part of the covariance left at the start
#: of the statistics.
SETTLE_TOL = 1e-3
DEFAULT_CHUNK = 1024
#: Realizations per lane batch, the kernels' fixed width: chunks are padded to a
#: multiple of it, so every realization is computed by the same
#: program on the same shapes (bit-identical results whatever the chunk or the
#: devices). 128-256 measured fastest on 2 cores (the batch's states and sums stay
#: in cache); 128 wastes less on small runs.
LANES = 128
#: Growth of the state norm (a factor) between the first statistics cycle and the
#: end that counts as divergence in a u_eta != 0 run.
GROWTH_FACTOR = 1e4
_VERSION = 2  # 2: lifted sums grouped by lane batch (checkpoints of 1 are refused)


_system_j = jax.jit(onera_system)
_disc_j = jax.jit(discretize_periodic, static_argnums=(2, 3))
_lift_j = jax.jit(lifted_blocks, static_argnums=(2,))


def settle_cycles(growth_rate: float, T: float, tol: float = SETTLE_TOL) -> int:
    """Cycles to discard: ceil(ln(1/tol) / (2 sigma) / T), sigma = -growth_rate (1/s)."""
    sigma = -growth_rate
    return int(math.ceil(math.log(1.0 / tol) / (2.0 * sigma) / T))


def _block_length(P: int) -> int:
    """The largest divisor of P that is <= 10 (fewest flops per step, see
    ``discretize.lifted_blocks``)."""
    return max(k for k in range(1, 11) if P % k == 0)


def _periodic_grid(f_hz: np.ndarray, dt: float, what: str):
    """Frequency indices k_i with f_i = k_i / T_p and N = T_p/dt samples per period
    T_p, for an inverse FFT, or InputError naming dt."""
    df = np.min(np.diff(f_hz)) if f_hz.size > 1 else f_hz[0] * 2
    Tp = 2.0 / df
    k = f_hz * Tp
    N = Tp / dt
    ok = np.all(np.abs(k - np.round(k)) < 1e-6) and abs(N - round(N)) < 1e-6 * N
    if not ok or np.max(np.round(k)) >= round(N) / 2:
        raise InputError("dt", dt, f"a step that divides the {what} period {Tp:.6g} s into an integer number "
                         f"of samples with all {what} bins below the Nyquist frequency")
    return tuple(int(v) for v in np.round(k)), int(round(N))


def _fft_table(k_idx, N: int, amps, phases, deriv: bool = False, f_hz=None):
    """sum_i A_i cos(2 pi f_i t_n + Phi_i) (or its time derivative) at t_n = n T_p/N,
    n = 0..N-1, by one inverse real FFT per realization. phases (B, nb) -> (B, N)."""
    c = amps * jnp.exp(1j * phases) * (N / 2.0)
    if deriv:
        c = c * (1j * 2.0 * jnp.pi * jnp.asarray(f_hz))
    X = jnp.zeros(phases.shape[:-1] + (N // 2 + 1,), dtype=jnp.complex128)
    X = X.at[..., jnp.asarray(k_idx)].set(c)
    return jnp.fft.irfft(X, n=N, axis=-1)


def _lane_sums(S1, S2, w):
    """A lane batch's sums over its realizations (weights w: 1, or 0 for padding) of
    the cycle sums S1 = sum_c y, S2 = sum_c y^2 and of S1^2, S2^2, S2 S1, each
    (P n_out,) (keys m, z, mm, zz, zm: divided by the cycle count on the host, they
    are the sums of ``stats.Accumulator``). The division is left to the host: XLA
    was seen to turn x / n into x * (1/n) in one compile and not in another, which
    changed the bits with the device count."""
    return dict(m=S1 @ w, z=S2 @ w, mm=(S1 * S1) @ w, zz=(S2 * S2) @ w, zm=(S2 * S1) @ w)


@functools.lru_cache(maxsize=32)
def _lane_kernel(k_idx, N: int, K: int, n: int, n_cycles: int, n_out: int):
    """The lifted kernel (u_eta = 0) of one lane batch (LANES realizations), as the
    function fn(args, r, w) that ``sharding.sharded_chunk_sums`` maps over the lane
    batches of a chunk on every device: args = (G, amps, theta0, key, c_settle); r
    (LANES,) realization indices; w (LANES,) 1 for a realization, 0 for padding.
    Returns ``_lane_sums``. Cached on the static sizes (one compiled program)."""

    def fn(args, r, w):
        G, amps, theta0, key, c_settle = args
        ph = jax.vmap(lambda i: realization_phases(key, i, amps.shape[0], STREAM_ALPHA_G))(r)
        tab = periodic_table(_fft_table(k_idx, N, amps, ph).T + theta0, N + K + 1)  # (N + K + 1, LANES)
        _, S1, S2 = lifted_cycles(G, tab, jnp.zeros((n, r.shape[0]), tab.dtype), n_cycles, c_settle, n_out)
        return _lane_sums(S1, S2, w)

    return fn


@functools.lru_cache(maxsize=32)
def _rk4_lane_kernel(k_idx, N: int, ku_idx, Nu: int, P: int, n_cycles: int, dt: float):
    """The u_eta != 0 kernel of one lane batch: RK4 with each realization's own stream
    U = u0 (1 + mu sin Omega t) + u_eta(t); args = (system, flow, amps, amps_u, f_u,
    key, c_settle). Returns ``_lane_sums`` and dln, the largest growth of the log
    state norm from the first statistics cycle to the end over the batch's
    realizations (for ``_check_growth``)."""

    def fn(args, r, w):
        system, flow, amps, amps_u, fu, key, c_settle = args
        ph = jax.vmap(lambda i: realization_phases(key, i, amps.shape[0], STREAM_ALPHA_G))(r)
        phu = jax.vmap(lambda i: realization_phases(key, i, amps_u.shape[0], STREAM_U_ETA))(r)
        # half-step tables: alpha_G at j dt/2 (period N half-steps), u_eta and its rate
        tab = _fft_table(k_idx, N, amps, ph).T + flow.theta0  # (N, LANES)
        ue = _fft_table(ku_idx, Nu, amps_u, phu).T
        ued = _fft_table(ku_idx, Nu, amps_u, phu, deriv=True, f_hz=fu).T

        def stream_half(j):
            wt = flow.omega * (j * (0.5 * dt))
            U = flow.u0 * (1.0 + flow.mu * jnp.sin(wt)) + ue[j % Nu]
            Ud = flow.u0 * flow.mu * flow.omega * jnp.cos(wt) + ued[j % Nu]
            return U, Ud

        x0 = jnp.zeros((r.shape[0], system.layout.n))
        x, S1, S2, ln0 = rk4_cycles(system, stream_half, lambda j: tab[j % N], x0, dt, P, n_cycles, c_settle)
        ln1 = jnp.log(jnp.linalg.norm(x, axis=1) + 1e-300)
        out = _lane_sums(S1, S2, w)
        out["dln"] = jnp.max(jnp.where(w > 0, ln1 - ln0, -jnp.inf))
        return out

    return fn


def _sums_by_lane(fn, args, start: int, count: int, n_stat: int, devices):
    """Run ``fn`` over the lane batches of realizations start..start+count-1 (start a
    multiple of LANES) spread over ``devices``; returns, in realization order, one
    (sums scaled for ``stats.Accumulator``, realizations, extras) per lane batch.
    Every lane batch runs the same program on the same shapes, so the sums are the
    same bit for bit whatever the chunk, the devices or a resume."""
    out = jax.tree_util.tree_map(np.asarray, gather(sharded_chunk_sums(fn, args, count, LANES, devices=devices,
                                                                         start=start)))
    scale = dict(m=n_stat, z=n_stat, mm=n_stat**2, zz=n_stat**2, zm=n_stat**2)
    n_lane = out["m"].shape[0]
    return [({f: out[f][q] / scale[f] for f in scale}, min(LANES, count - q * LANES),
             {f: out[f][q] for f in out if f not in scale}) for q in range(n_lane)]


def _fingerprint(case, **opts) -> str:
    d = dict(case=as_dict(case), opts=opts, version=_VERSION)
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()


def _save_checkpoint(path, acc: Accumulator, fp: str):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "wb") as f:
        np.savez(f, fingerprint=np.array(fp), **acc.state())
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _load_checkpoint(path, fp: str):
    with np.load(path, allow_pickle=False) as st:
        if str(st["fingerprint"]) != fp:
            raise InputError("--resume", path, "a checkpoint written by the same case and options "
                             "(this one is from a different run)")
        return Accumulator.from_state({k: st[k] for k in st.files})


def _check_int(name, v, lo, hi=None):
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or (hi is not None and v > hi):
        raise InputError(name, v, f"an integer >= {lo}" + ("" if hi is None else f" and <= {hi}"))


def onera_mc_variance(case: Case, *, realizations: int = 256, seed: int = 0, dt: float = 1.0 / 800.0,
                      duration: float = 15.0, azimuth_bins: int | None = None, chunk: int | None = None,
                      single_record: bool = False, settle_time: float | None = None,
                      checkpoint: str | None = None, resume: bool = False, progress=None,
                      stop_after_chunks: int | None = None, devices=None) -> VarianceResult:
    """Monte Carlo (or single-record) cyclostationary variance of the tip outputs.

    case: the Case (blade, flow, onera, gust, sizes); realizations: ensemble size
    (ignored with ``single_record``: realization 0 only, the paper's way: the
    variance over the cycles of one record); seed: PRNG seed (realization r uses
    fold_in(PRNGKey(seed), r)); dt (s): must divide the period 2 pi/Omega; duration
    (s) of each record; azimuth_bins: must divide the steps per cycle (default: one
    bin per step); chunk: realizations per call between checkpoints and progress
    reports, rounded up to whole lane batches of LANES (the result does not depend on
    it, bit for bit); settle_time (s): transient discarded (default from the
    slowest Floquet rate); checkpoint/resume: a file written atomically after every
    chunk and a continuation from it (identical final result); progress(done, total)
    is called after each chunk; stop_after_chunks: stop early, leaving the
    checkpoint (for tests of resume); devices: where the lane batches of a chunk run:
    None for every local device (``jax.local_devices()``; on a CPU,
    ``JAX_NUM_CPU_DEVICES=2`` makes one device per core), "first", or a list of
    devices — the result is the same bit for bit.

    Returns a VarianceResult: variances in m^2 / rad^2 (and the rates'), their
    standard errors across realizations, the periodic mean, per azimuth bin.
    Raises InputError (bad input, before compiling) and UnstableSystemError.
    """
    _check_int("realizations", realizations, 1, 10_000_000)
    _check_int("seed", seed, 0, 2**32 - 1)
    if chunk is not None:
        _check_int("chunk", chunk, 1, 1_000_000)
    devs = _resolve_devices(devices)
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise InputError("duration", duration, "a record length > 0 (s)")
    from ..integrate.timegrid import case_time_grid

    case_time_grid(case, dt)  # dt within the Nyquist limits of the gust band and the model
    flow, gust = case.flow, case.gust
    P = steps_per_cycle(flow, dt)
    T = P * dt
    n_cycles = int(math.floor(duration / T + 1e-9))
    if n_cycles < 2:
        raise InputError("duration", duration, f"at least two cycles of T = {T:.6g} s")
    nbins = P if azimuth_bins is None else azimuth_bins
    _check_int("azimuth_bins", nbins, 1)
    if P % nbins:
        raise InputError("azimuth_bins", nbins, f"a divisor of the {P} steps per cycle")
    if single_record:
        realizations = 1
    if checkpoint is None and resume:
        raise InputError("--resume", True, "a --checkpoint FILE to resume from")

    u_eta = float(gust.u_eta_rms_ratio) > 0.0
    f_a = gust.bin_centres_hz()
    k_idx, N = _periodic_grid(f_a, dt if not u_eta else dt / 2, "alpha_G")

    system = _system_j(case)
    pm = _disc_j(system, flow, float(dt), P)
    mult = multipliers_of_maps(pm.Phi)
    rho = check_stable(mult, T, "onera-mc: the periodic ONERA system")
    rate = growth_rate(rho, T)
    if settle_time is None:
        c_settle = settle_cycles(rate, T)
    else:
        if not (math.isfinite(settle_time) and settle_time >= 0):
            raise InputError("settle_time", settle_time, "a time >= 0 (s)")
        c_settle = int(math.ceil(settle_time / T - 1e-9))
    n_stat = n_cycles - c_settle
    if n_stat < 1:
        raise InputError("duration", duration, f"a record longer than the transient, {c_settle * T:.3g} s "
                         f"(slowest Floquet decay rate {-rate:.4g} 1/s), by at least one cycle")

    n_out = 4
    amps = jnp.full(f_a.shape, jnp.sqrt(2.0 * gust.alpha_psd * gust.bin_width_hz))
    key = jax.random.PRNGKey(seed)
    B = -(-min(chunk or DEFAULT_CHUNK, realizations) // LANES) * LANES  # whole lane batches
    if u_eta:
        f_u = (np.arange(gust.u_eta_bins) + 0.5) * (gust.u_eta_band_hz / gust.u_eta_bins)
        ku_idx, Nu = _periodic_grid(f_u, dt / 2, "u_eta")
        df_u = gust.u_eta_band_hz / gust.u_eta_bins
        G_u = (gust.u_eta_rms_ratio * flow.u0) ** 2 / gust.u_eta_f_hi_hz
        amps_u = jnp.where(jnp.asarray(f_u) <= gust.u_eta_f_hi_hz, jnp.sqrt(2.0 * G_u * df_u), 0.0)
        system_u = with_mass_resolvent(system)  # closed-form dof mass: no solve per RK4 stage
        fn = _rk4_lane_kernel(k_idx, N, ku_idx, Nu, P, n_cycles, float(dt))
        args = (system_u, flow, amps, amps_u, jnp.asarray(f_u), key, jnp.asarray(c_settle, jnp.int32))
        method = "onera-mc (RK4, u_eta)"
    else:
        K = _block_length(P)
        G = _lift_j(pm, system.outputs, K)
        fn = _lane_kernel(k_idx, N, K, system.layout.n, n_cycles, n_out)
        args = (G, amps, jnp.asarray(flow.theta0, jnp.float64), key, jnp.asarray(c_settle, jnp.int32))
        method = "onera-mc"

    def run_sums(start, count):
        parts = _sums_by_lane(fn, args, start, count, n_stat, devs)
        finite = all(np.all(np.isfinite(a)) for p, _, _ in parts for a in p.values())
        if u_eta:
            dln = np.array([e["dln"] for _, _, e in parts])
            _check_growth(finite, dln, (n_cycles - 1 - c_settle) * T)
        elif not finite:
            raise UnstableSystemError("onera-mc: the time-domain run produced non-finite states",
                                      multiplier=complex(mult[0]), growth_rate=rate)
        shp = (P, n_out)
        return [({f: a.reshape(shp) for f, a in p.items()}, c) for p, c, _ in parts]

    fp = _fingerprint(case, realizations=realizations, seed=seed, dt=dt, duration=duration,
                      single_record=single_record, c_settle=c_settle)
    acc = None
    if resume and os.path.exists(checkpoint):
        acc = _load_checkpoint(checkpoint, fp)
    if acc is None:
        acc = Accumulator((P, n_out))
    done_chunks = 0
    while acc.count < realizations:
        start = acc.count
        valid = min(B, realizations - start)
        for sums, count in run_sums(start, valid):  # lane batches, in realization order
            acc.add_sums(sums, count)
        if checkpoint is not None:
            _save_checkpoint(checkpoint, acc, fp)
        if progress is not None:
            progress(acc.count, realizations)
        done_chunks += 1
        if stop_after_chunks is not None and done_chunks >= stop_after_chunks and acc.count < realizations:
            return None

    mean, var, se = acc.finalize()
    if single_record:
        se = None  # cycles of one record are correlated: no honest error from them
    mean, var = bin_samples(mean, nbins), bin_samples(var, nbins)
    if se is not None:
        # mean of the per-sample errors: an upper bound on the error of the bin mean
        se = bin_samples(se, nbins)
    m_per = P // nbins
    psi = (np.arange(nbins) * m_per + 0.5 * (m_per - 1)) * 2.0 / P
    info = dict(realizations=acc.count, seed=seed, dt_s=dt, duration_s=duration, steps_per_cycle=P,
                cycles=n_cycles, settle_cycles=c_settle, settle_time_s=c_settle * T, stat_cycles=n_stat,
                floquet_max_modulus=rho, slowest_decay_rate_per_s=-rate, single_record=bool(single_record),
                integrator="RK4 (order 4)" if u_eta else "exact periodic discretization (Magnus 4, FOH input)")
    g = lambda j, a=var: np.maximum(a[:, j], 0.0)  # noqa: E731 - rounding can give -1e-30
    sv = (lambda j: None) if se is None else (lambda j: se[:, j])
    return VarianceResult(method=method, psi_over_pi=psi, var_w=g(0), var_phi=g(1),
                          stderr_var_w=sv(0), stderr_var_phi=sv(1), var_wdot=g(2), var_phidot=g(3),
                          mean_w=mean[:, 0], mean_phi=mean[:, 1], info=info)


def _resolve_devices(devices):
    if devices is None:
        return jax.local_devices()
    if isinstance(devices, str) and devices == "first":
        return jax.local_devices()[:1]
    if isinstance(devices, (list, tuple)) and devices and all(isinstance(d, jax.Device) for d in devices):
        return list(devices)
    raise InputError("devices", devices, "None (every local device), 'first' or a non-empty list of jax devices")


def _check_growth(finite: bool, dln, dt_span):
    if not finite or not np.all(np.isfinite(dln)):
        raise UnstableSystemError("onera-mc: the u_eta run diverged (non-finite states)", growth_rate=math.inf)
    worst = float(np.max(dln))
    if worst > math.log(GROWTH_FACTOR):
        rate = worst / max(dt_span, 1e-12)
        raise UnstableSystemError(f"onera-mc: the u_eta run grows: state norm x{math.exp(worst):.3g} after the "
                                  f"transient, growth rate {rate:.4g} 1/s", growth_rate=rate)


def variance_from_cli(case: Case, args) -> VarianceResult:
    """Adapter for ``jaxblade variance --method onera-mc``."""
    import sys

    prog = None
    bar = None
    if not getattr(args, "no_progress", False) and sys.stderr.isatty():
        from ..cli.progress import Progress

        bar = Progress("onera-mc", total=1 if args.single_record else args.realizations)
        prog = bar.update
    try:
        res = onera_mc_variance(case, realizations=args.realizations, seed=args.seed, dt=args.dt,
                                duration=args.duration, azimuth_bins=args.azimuth_bins, chunk=args.chunk,
                                single_record=args.single_record, checkpoint=args.checkpoint,
                                resume=args.resume, progress=prog)
    finally:
        if bar is not None:
            bar.close()
    return res
