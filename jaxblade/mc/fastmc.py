"""Plan-based Monte Carlo estimates for the periodic ONERA system (u_eta = 0): the
lifted-block run (the solver's kernel, ``integrate.lifted_cycles``, driven by a
reusable ``LiftedPlan``, with per-chunk sums over a global device mesh) and the
superposition estimate below.

The direct time-domain method of MODEL.md section 9 (the paper's Eq. 17 integrated
with Shinozuka realizations of alpha_G), arranged for throughput:

- the exact per-step maps of one cycle (:func:`jaxblade.integrate.discretize.discretize_periodic`,
  u linear between samples) are lifted to blocks of K steps
  (:func:`jaxblade.integrate.lifted.lifted_blocks`): one (4K + n) x (n + K + 1) matrix
  gives the K tip outputs [w, phi, wdot, phidot] and the state after the block from
  the state before it and the K + 1 input samples. One matrix-matrix product per
  K steps for a whole chunk of realizations (realizations in the columns, so the
  product is a GEMM with a long N dimension) replaces K matrix-vector products per
  realization and computes nothing the statistics do not use;
- the gust table: with df dt rational the record is periodic in p samples
  (p = 1600 for the paper's 0.5..39.5 Hz bins at 1/800 s), so each realization's
  alpha_G is tabulated once on its period by one GEMM [A cos Phi, A sin Phi] x
  [cos, -sin](2 pi f_i t_n), not summed at every step;
- the statistics sit in the scan's carry: per realization and per step of the
  cycle (azimuth psi_k = 2 pi k / P), the sums over the cycles after the transient
  of y and y^2; a chunk returns only sums over its realizations, so memory does not
  grow with the number of steps and chunks combine by addition
  (:mod:`jaxblade.mc.sharding` spreads the chunks over devices).

Phases are :func:`jaxblade.turbulence.synthesis.realization_phases` (key, r,
STREAM_ALPHA_G): realization r is the same record whatever chunk or device it is
computed on, and the same record the other solvers draw for (key, r).

The estimate at azimuth k, from R realizations of Nc cycles each (y any output):

    mean_k = S1_k / (R Nc),  var_k = S2_k / (R Nc) - mean_k^2,

and its standard error from the spread of the per-realization moments
m1 = s1/Nc, m2 = s2/Nc across the independent realizations (delta method on
var = E m2 - (E m1)^2): se^2 = Var(m2 - 2 mean m1) / R.
"""

from __future__ import annotations

import math
from fractions import Fraction
from functools import partial
import jax
import jax.numpy as jnp
import numpy as np

from ..errors import InputError
from ..integrate.lifted import lifted_cycles
from ..params import Case, pytree_dataclass, _static
from ..turbulence.synthesis import STREAM_ALPHA_G, realization_phases

__all__ = ["LiftedPlan", "plan_lifted", "chunk_sums", "combine_sums", "variance_from_sums",
           "fast_variance", "superposed_variance", "record_period", "SUM_KEYS"]

#: The additive per-chunk sums (each (P, 4): azimuth step x output).
SUM_KEYS = ("s1", "s2", "m1m1", "m2m2", "m1m2", "count")


def record_period(f_hz, dt_s: float, max_period: int = 1 << 16):
    """Samples p after which sum_i A_i cos(2 pi f_i n dt + Phi_i) repeats, for every
    phase set (the lcm of the denominators of f_i dt), or None if above max_period.
    Host side (static frequencies in Hz, dt in s)."""
    p = 1
    for f in np.asarray(f_hz, dtype=float):
        fr = Fraction(float(f) * dt_s).limit_denominator(max_period)
        if abs(fr.numerator / fr.denominator - f * dt_s) > 1e-12 * max(f * dt_s, 1e-300):
            return None
        p = p * fr.denominator // math.gcd(p, fr.denominator)
        if p > max_period:
            return None
    return p


@pytree_dataclass
class LiftedPlan:
    """Constant data of a lifted-block run (a pytree; leaves differentiable).

    G: (P/K, 4K + n, n + K + 1) lifted block maps (outputs in m, rad, m/s, rad/s);
    basis: (2 M, L) rows [cos(2 pi f_i t_n); -sin(2 pi f_i t_n)] on the table's
    samples n = 0..L-1 (L = table period + K + 1); amp: (M,) Shinozuka amplitudes
    sqrt(2 G df) (rad); theta0 (rad). Static: K (steps per block), P (steps per
    cycle), n_cycles (cycles integrated), skip (transient cycles not counted),
    period (table period in samples), n (state size), dt (s).
    """

    G: jax.Array
    basis: jax.Array
    amp: jax.Array
    theta0: jax.Array
    K: int = _static(20)
    P: int = _static(100)
    n_cycles: int = _static(120)
    skip: int = _static(20)
    period: int = _static(1600)
    n: int = _static(14)
    dt: float = _static(1.0 / 800.0)

    @property
    def n_steps(self) -> int:
        return self.n_cycles * self.P


def _pick_block(P: int, block):
    if block is None:
        # near the flop minimum K ~ sqrt(n(n+1)/4) but large enough for an efficient GEMM
        for K in (20, 25, 10, 5, 4, 2, 1):
            if P % K == 0:
                return K
    if isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1 or P % block:
        raise InputError("block", block, f"a number of steps >= 1 dividing the {P} steps of a cycle")
    return int(block)


def plan_lifted(case: Case, *, dt: float = 1.0 / 800.0, duration_s: float = 15.0, transient_cycles: int = 20,
                block: int | None = None, check: bool = True) -> LiftedPlan:
    """Build the constant data of a lifted-block run of ``case`` (u_eta must be 0).

    dt (s) must divide the period 2 pi / Omega; duration_s (s) is floored to whole
    cycles; transient_cycles (cycles from rest not counted) must leave at least one.
    With ``check`` the periodic system's Floquet multipliers are checked first
    (UnstableSystemError if one is on or outside the unit circle). Host side.
    """
    from ..integrate.discretize import discretize_periodic, steps_per_cycle
    from ..periodic.floquet import check_stable, multipliers_of_maps
    from ..integrate.lifted import lifted_blocks
    from ..systems.onera import onera_system
    from ..turbulence.spectra import bins_from_gust

    if float(case.gust.u_eta_rms_ratio) != 0.0:
        raise InputError("u_eta_rms_ratio", float(case.gust.u_eta_rms_ratio),
                         "0 for the lifted-block kernel (random coefficients are not periodic)")
    P = steps_per_cycle(case.flow, dt)
    if not (isinstance(duration_s, (int, float, np.floating)) and math.isfinite(duration_s) and duration_s > 0):
        raise InputError("duration", duration_s, "a duration > 0 (s)")
    T = 2 * math.pi / float(case.flow.omega)
    n_cycles = int(math.floor(duration_s / T * (1 + 1e-12)))
    if isinstance(transient_cycles, bool) or not isinstance(transient_cycles, (int, np.integer)) \
            or not 0 <= transient_cycles < n_cycles:
        raise InputError("transient_cycles", transient_cycles,
                         f"an integer in [0, {n_cycles - 1}] (the run has {n_cycles} cycles of {T:.6g} s)")
    K = _pick_block(P, block)
    system = onera_system(case)
    pm = jax.jit(discretize_periodic, static_argnums=(2, 3))(system, case.flow, dt, P)
    if check:
        check_stable(multipliers_of_maps(pm.Phi), P * dt, "lifted Monte Carlo: the periodic ONERA system")
    G = jax.jit(lifted_blocks, static_argnums=2)(pm, system.outputs, K)
    alpha, _ = bins_from_gust(case.gust)
    f = np.asarray(alpha.f_hz)
    p = record_period(f, dt)
    if p is None or p > n_cycles * P + 1:
        p = n_cycles * P + 1  # no usable period: tabulate the whole record
    tn = np.arange(p + K + 1) * dt
    arg = 2 * np.pi * f[:, None] * tn[None, :]
    basis = jnp.asarray(np.concatenate([np.cos(arg), -np.sin(arg)], axis=0))
    return LiftedPlan(G=G, basis=basis, amp=alpha.amplitudes(), theta0=jnp.asarray(case.flow.theta0, jnp.float64),
                      K=K, P=P, n_cycles=n_cycles, skip=int(transient_cycles), period=int(p),
                      n=system.layout.n, dt=float(dt))


def _table(plan: LiftedPlan, key, r):
    """u = theta0 + alpha_G on the table's samples, (L, C) for realizations r (C,)."""
    M = plan.amp.shape[0]
    ph = jax.vmap(lambda ri: realization_phases(key, ri, M, STREAM_ALPHA_G))(r)  # (C, M)
    coef = jnp.concatenate([plan.amp * jnp.cos(ph), plan.amp * jnp.sin(ph)], axis=1)  # (C, 2M)
    return plan.theta0 + plan.basis.T @ coef.T  # (L, C)


def chunk_sums(plan: LiftedPlan, key, r, weight=None):
    """The additive sums of one chunk of realizations r (int array (C,)), each
    realization weighted by ``weight`` (C,) (1 to count it, 0 for padding; default 1).

    Returns a dict of (P, 4) arrays (rows: step of the cycle; columns: w_tip (m),
    phi_tip (rad), wdot_tip (m/s), phidot_tip (rad/s)): s1 = sum_r sum_c y,
    s2 = sum_r sum_c y^2, m1m1 / m2m2 / m1m2 = sum_r of the products of the
    per-realization cycle means m1 = s1_r/Nc, m2 = s2_r/Nc, and count (= C).
    Pure; jit/vmap/grad-able.
    """
    P = plan.P
    C = r.shape[0]
    u = _table(plan, key, r)
    nc = plan.n_cycles - plan.skip
    x0 = jnp.zeros((plan.n, C), u.dtype)
    _, s1, s2 = lifted_cycles(plan.G, u, x0, plan.n_cycles, plan.skip, 4)
    s1, s2 = s1.reshape(P, 4, C), s2.reshape(P, 4, C)
    m1, m2 = s1 / nc, s2 / nc
    w = jnp.ones(C, u.dtype) if weight is None else jnp.asarray(weight, u.dtype)
    return dict(s1=(s1 * w).sum(-1), s2=(s2 * w).sum(-1), m1m1=(m1 * m1 * w).sum(-1),
                m2m2=(m2 * m2 * w).sum(-1), m1m2=(m1 * m2 * w).sum(-1),
                count=jnp.broadcast_to(w.sum(), (P, 4)))


def combine_sums(parts):
    """Add per-chunk sums (a dict of arrays with a leading chunk axis) in chunk order,
    one after the other, so that the total does not depend on how the chunks were
    spread over devices."""
    def body(acc, x):
        return jax.tree_util.tree_map(jnp.add, acc, x), None

    first = jax.tree_util.tree_map(lambda a: a[0], parts)
    rest = jax.tree_util.tree_map(lambda a: a[1:], parts)
    tot, _ = jax.lax.scan(body, first, rest)
    return tot


def variance_from_sums(tot, n_cycles_counted: int):
    """(mean, var, stderr_var), each (P, 4), from the combined sums (see the module
    docstring); units those of y and y^2."""
    R = tot["count"]
    N = R * n_cycles_counted
    mean = tot["s1"] / N
    var = tot["s2"] / N - mean**2
    Em1, Em2 = tot["s1"] / N, tot["s2"] / N
    v11 = tot["m1m1"] / R - Em1**2
    v22 = tot["m2m2"] / R - Em2**2
    v12 = tot["m1m2"] / R - Em1 * Em2
    vd = v22 - 4 * mean * v12 + 4 * mean**2 * v11
    se = jnp.sqrt(jnp.maximum(vd, 0.0) * R / jnp.maximum(R - 1, 1) / R)
    return mean, var, se


def _chunk_fn(args, r, w):
    plan, key = args
    return chunk_sums(plan, key, r, w)


def fast_variance(case: Case, n_realizations: int, seed: int = 0, *, dt: float = 1.0 / 800.0,
                  duration_s: float = 15.0, transient_cycles: int = 20, block: int | None = None,
                  chunk: int = 256, devices=None, plan: LiftedPlan | None = None):
    """Ensemble variance of the tip outputs against azimuth by the lifted kernel.

    n_realizations: realizations 0..n-1, in chunks of min(chunk, n) (the last chunk
    padded with realizations of weight 0);
    seed (int) gives jax.random.PRNGKey(seed). devices: None for one device, or a
    list of devices (or "all") to spread the chunks over with
    :func:`jaxblade.mc.sharding.sharded_chunk_sums` (identical results).
    Returns a :class:`jaxblade.results.VarianceResult` (method 'onera-mc-lifted';
    azimuth at the steps psi_k = 2 pi k / P).
    """
    from ..results import VarianceResult

    if isinstance(n_realizations, bool) or not isinstance(n_realizations, (int, np.integer)) or n_realizations < 1:
        raise InputError("n_realizations", n_realizations, "an integer >= 1")
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise InputError("chunk", chunk, "an integer >= 1 (realizations per chunk)")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**31:
        raise InputError("seed", seed, "an integer in [0, 2^31 - 1]")
    plan = plan or plan_lifted(case, dt=dt, duration_s=duration_s, transient_cycles=transient_cycles, block=block)
    key = jax.random.PRNGKey(seed)
    chunk = int(min(chunk, n_realizations))
    from .sharding import gather, sharded_chunk_sums

    parts = sharded_chunk_sums(_chunk_fn, (plan, key), n_realizations, chunk, devices=devices)
    tot = jax.jit(combine_sums)(gather(parts))
    mean, var, se = (np.asarray(a) for a in variance_from_sums(tot, plan.n_cycles - plan.skip))
    P = plan.P
    return VarianceResult(
        method="onera-mc-lifted", psi_over_pi=2.0 * np.arange(P) / P, var_w=var[:, 0], var_phi=var[:, 1],
        stderr_var_w=se[:, 0], stderr_var_phi=se[:, 1], var_wdot=var[:, 2], var_phidot=var[:, 3],
        mean_w=mean[:, 0], mean_phi=mean[:, 1],
        info=dict(n_realizations=int(n_realizations), seed=int(seed), dt=plan.dt, cycles=plan.n_cycles,
                  transient_cycles=plan.skip, block=plan.K, chunk=chunk, table_period=plan.period))


# ---------------------------------------------------------------------------
# Superposition: the same estimate from 2M + 1 deterministic runs (u_eta = 0).
#
# From rest, the lifted maps are linear in the input samples, and every record is
# u_r(t_n) = theta0 + basis(t_n) . a_r with a_r = [A cos Phi, A sin Phi] (2M,). So
# the outputs of realization r are exactly y_{r,c,k} = H_{c,k} [a_r; 1], H the
# responses to the 2M basis records and to theta0 (cycle c, step k of the cycle),
# and the sums the Monte Carlo estimate is made of are
#
#   sum_r sum_c y   = (sum_c H_{c,k}) (sum_r [a_r; 1])
#   sum_r sum_c y^2 = < Q_k, S >,  Q_k = sum_c H_{c,k}^T H_{c,k},  S = sum_r [a_r;1][a_r;1]^T
#
# (per output row). The cost is 2M + 1 runs plus O((2M+1)^2) per realization,
# independent of the number of steps; the variance is the time-stepped ensemble's
# (same realizations, same maps) to rounding. The standard error comes from
# batch means over ``groups`` equal groups of realizations (independent), not from
# per-realization moments (those need every y_{r,c,k}, i.e. the time stepping).


def _responses(plan: LiftedPlan):
    """H (n_cycles - skip, P, 4, 2M + 1): outputs at every counted step for the 2M
    basis records and for theta0 (last column)."""
    K, P, n, p = plan.K, plan.P, plan.n, plan.period
    nb = P // K
    u = jnp.concatenate([plan.basis, jnp.broadcast_to(plan.theta0, (1, plan.basis.shape[1]))], axis=0).T  # (L, 2M+1)
    C = u.shape[1]

    def block(x, jb):
        b, j0 = jb
        ub = jax.lax.dynamic_slice_in_dim(u, j0, K + 1, axis=0)
        z = plan.G[b] @ jnp.concatenate([x, ub], axis=0)
        return z[4 * K:], z[: 4 * K]

    def cycle(x, c):
        j0 = jnp.mod(c * P + jnp.arange(nb) * K, p)
        x, y = jax.lax.scan(block, x, (jnp.arange(nb), j0))
        return x, y.reshape(P, 4, C)

    x0 = jnp.zeros((n, C), u.dtype)
    x, _ = jax.lax.scan(lambda x, c: (cycle(x, c)[0], None), x0, jnp.arange(plan.skip))
    _, H = jax.lax.scan(cycle, x, jnp.arange(plan.skip, plan.n_cycles))
    return H


@partial(jax.jit, static_argnames=("n_realizations", "groups"))
def _superposed(plan: LiftedPlan, key, n_realizations: int, groups: int):
    H = _responses(plan)  # (Nc, P, 4, D)
    Nc = H.shape[0]
    Hsum = H.sum(0)  # (P, 4, D)
    Ht = jnp.transpose(H, (1, 2, 0, 3))  # (P, 4, Nc, D): a batch of (Nc, D) matrices
    Q = jnp.matmul(jnp.swapaxes(Ht, -1, -2), Ht)  # (P, 4, D, D)
    M = plan.amp.shape[0]
    r = jnp.arange(n_realizations, dtype=jnp.uint32)
    ph = jax.vmap(lambda ri: realization_phases(key, ri, M, STREAM_ALPHA_G))(r)
    a = jnp.concatenate([plan.amp * jnp.cos(ph), plan.amp * jnp.sin(ph), jnp.ones((n_realizations, 1))], axis=1)
    ag = a.reshape(groups, n_realizations // groups, a.shape[1])
    S_g = jnp.einsum("gri,grj->gij", ag, ag)  # (G, D, D)
    s1_g = jnp.einsum("poi,gi->gpo", Hsum, ag.sum(1))  # (G, P, 4)
    D = Q.shape[-1]
    s2_g = (Q.reshape(-1, D * D) @ S_g.reshape(groups, D * D).T).T.reshape(groups, *Q.shape[:2])
    return s1_g, s2_g, Nc


def superposed_variance(case: Case, n_realizations: int, seed: int = 0, *, dt: float = 1.0 / 800.0,
                        duration_s: float = 15.0, transient_cycles: int = 20, groups: int | None = None,
                        plan: LiftedPlan | None = None):
    """The Monte Carlo estimate of :func:`fast_variance` (same realizations, same
    exact maps, the variance equal to rounding) by superposition of 2M + 1
    deterministic runs (see above). groups: equal groups for the batch-means
    standard error (default: the largest divisor of n_realizations <= 64; at least 2
    for an error). Returns a VarianceResult (method 'onera-mc-superposed')."""
    from ..results import VarianceResult

    if isinstance(n_realizations, bool) or not isinstance(n_realizations, (int, np.integer)) or n_realizations < 1:
        raise InputError("n_realizations", n_realizations, "an integer >= 1")
    if groups is None:
        groups = max(g for g in range(1, 65) if n_realizations % g == 0)
    if isinstance(groups, bool) or not isinstance(groups, (int, np.integer)) or groups < 1 \
            or n_realizations % groups:
        raise InputError("groups", groups, f"a divisor of n_realizations = {n_realizations}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**31:
        raise InputError("seed", seed, "an integer in [0, 2^31 - 1]")
    plan = plan or plan_lifted(case, dt=dt, duration_s=duration_s, transient_cycles=transient_cycles)
    s1_g, s2_g, Nc = _superposed(plan, jax.random.PRNGKey(seed), int(n_realizations), int(groups))
    s1_g, s2_g = np.asarray(s1_g), np.asarray(s2_g)
    N = n_realizations * Nc
    mean = s1_g.sum(0) / N
    var = s2_g.sum(0) / N - mean**2
    if groups >= 2:
        ng = n_realizations // groups
        m1, m2 = s1_g / (ng * Nc), s2_g / (ng * Nc)
        d = m2 - 2 * mean * m1
        se = np.std(d, axis=0, ddof=1) / np.sqrt(groups)
    else:
        se = None
    P = plan.P
    col = (lambda j: None) if se is None else (lambda j: se[:, j])
    return VarianceResult(
        method="onera-mc-superposed", psi_over_pi=2.0 * np.arange(P) / P, var_w=var[:, 0], var_phi=var[:, 1],
        stderr_var_w=col(0), stderr_var_phi=col(1), var_wdot=var[:, 2], var_phidot=var[:, 3],
        mean_w=mean[:, 0], mean_phi=mean[:, 1],
        info=dict(n_realizations=int(n_realizations), seed=int(seed), dt=plan.dt, cycles=plan.n_cycles,
                  transient_cycles=plan.skip, groups=int(groups), deterministic_runs=int(plan.basis.shape[0] + 1)))
