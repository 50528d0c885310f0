"""Generic tools for linear systems with T-periodic coefficients (docs/model.md section 9).

The systems are

    xdot = A(t) x + Re[b(t) e^{i omega t}]            (harmonic input at omega, rad/s)

with A real, T-periodic, and b complex, T-periodic. Writing x = Re[p(t) e^{i omega t}]
(equivalently p e^{i omega t} = x_c + i x_s, the responses to the cos and sin inputs),
the periodic steady state is the T-periodic solution of

    pdot = (A(t) - i omega) p + b(t),

found from one period of integration of the augmented homogeneous system
Y' = [[A - i omega, b], [0, 0]] Y, Y(t0) = I, and one linear solve with the
monodromy matrix: p(t0) = (I - Phi)^{-1} p_part(T) (Floquet). The homogeneous
system's Floquet multipliers (the eigenvalues of Phi_A(T) = e^{i omega T} Phi) decide
whether that steady state exists (all |rho| < 1).

The one-step maps are those of :func:`jaxblade.integrate.maps.step_map` -- classical
RK4 or the fourth-order Magnus expansion with two Gauss points ('magnus4', an expm
per step) -- applied in order by a ``lax.scan``. Both are fourth order; the tests
measure the rate and check the steady state by step halving.

The paper's way is :func:`response_from_rest`: integrate z = x_c + i x_s from rest
in real time, cycle by cycle, until the change over a cycle, extrapolated by the
observed per-cycle contraction (Aitken), is below a tolerance.

All functions are pure and jit/vmap-able; :func:`periodic_steady_state` is
differentiable in both modes, :func:`response_from_rest` (a ``lax.while_loop``) in
forward mode only. The host-side stability check is
:func:`jaxblade.periodic.floquet.check_stable`.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..errors import InputError
from ..integrate.maps import STAGES, per_stage, stage_map, step_map
from ..integrate.rk4 import harmonic_rk4_cycle, rk4_step
from ..params import pytree_dataclass
from .floquet import floquet_multipliers, periodic_start

__all__ = [
    "propagate",
    "propagate_stages",
    "stage_times",
    "per_stage",
    "PeriodicSteadyState",
    "periodic_steady_state",
    "periodic_steady_state_stages",
    "response_from_rest",
]


def _augmented(A_fn, b_fn, omega):
    """t -> [[A(t) - i omega I, b(t)], [0, 0]], (n + 1, n + 1) complex."""

    def gen(t):
        A = A_fn(t)
        b = b_fn(t)
        n = A.shape[-1]
        top = jnp.concatenate([A - 1j * omega * jnp.eye(n), b[:, None]], axis=1)
        return jnp.concatenate([top, jnp.zeros((1, n + 1), top.dtype)], axis=0)

    return gen


def propagate(A_fn, b_fn, omega, t0, T, n_steps: int, method: str = "rk4"):
    """Fundamental matrix Phi(t_k) (n, n) and particular solution p_part(t_k) (n,) from
    p_part(t0) = 0 of pdot = (A - i omega) p + b, at t_k = t0 + k T/n_steps, k = 0..n_steps.

    Returns (Phi [n_steps+1, n, n], p_part [n_steps+1, n]), complex. The step maps are
    applied in a ``lax.scan`` (sequential in time; batch over bins with vmap).
    """
    one = step_map(method)
    gen = _augmented(A_fn, b_fn, omega)
    h = T / n_steps
    m = b_fn(t0).shape[-1] + 1

    def body(Y, k):
        Y1 = one(gen, t0 + k * h, h) @ Y
        return Y1, Y1

    return _products(body, m, jnp.arange(n_steps))


def _products(body, m, xs):
    """(Phi, p_part) of :func:`propagate` from the scan ``body`` (Y, x) -> (Y1, Y1) over
    ``xs``, from Y = I (m, m)."""
    eye = jnp.eye(m, dtype=complex)
    _, Ys = jax.lax.scan(body, eye, xs)
    Y = jnp.concatenate([eye[None], Ys], axis=0)
    return Y[:, :-1, :-1], Y[:, :-1, -1]


def stage_times(t0, T, n_steps: int, method: str = "rk4"):
    """The times (s) where ``method``'s n_steps steps of h = T/n_steps from t0 evaluate
    the system (``integrate.maps.STAGES``), each once: for RK4 the half-step grid
    t0 + j h/2, j = 0..2 n_steps (a step's end is the next one's start), for Magnus-4
    the two Gauss points of every step in turn. Tables of A(t), b(t) evaluated there
    beforehand (vectorized) feed :func:`propagate_stages`."""
    if method == "rk4":
        return t0 + jnp.arange(2 * n_steps + 1) * (0.5 * T / n_steps)
    h = T / n_steps
    return (t0 + jnp.arange(n_steps)[:, None] * h + jnp.asarray(STAGES[method])[None, :] * h).reshape(-1)


def propagate_stages(A_tab, b_tab, omega, T, method: str = "rk4"):
    """:func:`propagate` from A and b evaluated beforehand at :func:`stage_times`
    (A_tab (n_t, n, n) real or complex, b_tab (n_t, n) complex). RK4: the steps applied
    to the fundamental matrix directly (:func:`_rk4_products`, the stage matrices read
    from the tables); Magnus-4: the step maps built vectorized (``integrate.maps.stage_map``)
    and multiplied in turn. Returns (Phi [n_steps+1, n, n], p_part [n_steps+1, n]),
    complex, at t_k = t0 + k T/n_steps."""
    if method == "rk4":
        Ys = _rk4_products(A_tab, b_tab, omega, T, per_stage(b_tab)[0].shape[0])
        return Ys[:, :, :-1], Ys[:, :, -1]
    n = b_tab.shape[-1]
    As, bs = per_stage(A_tab, method), per_stage(b_tab, method)
    h = T / bs[0].shape[0]
    A_st, b_st = jnp.stack(As, axis=1), jnp.stack(bs, axis=1)  # (n_steps, n_stages, ...)
    top = jnp.concatenate([A_st - 1j * omega * jnp.eye(n), b_st[..., None]], axis=-1)
    G = jnp.concatenate([top, jnp.zeros(top.shape[:-2] + (1, n + 1), top.dtype)], axis=-2)
    maps = jax.lax.map(lambda g: stage_map(method)(g, h), G)  # one expm at a time: the plain path's rounding

    def body(Y, M):
        Y1 = M @ Y
        return Y1, Y1

    return _products(body, n + 1, maps)


def _rk4_products(A_tab, b_tab, omega, T, n_blocks: int):
    """[Phi | p_part] of :func:`propagate_stages` by RK4, at the start of each of
    n_blocks equal blocks of the steps and at the end: (n_blocks + 1, n, n + 1)
    complex, or (k, n_blocks + 1, n, n + 1) for k frequencies omega (k,) at once.

    The steps act on [A - i omega, b] [[Phi, p], [0, 1]] (the top n rows of the
    augmented system), for a real A as real arithmetic on the real and imaginary parts
    kept apart: A Y_r + omega Y_i + Re b e_n, A Y_i - omega Y_r + Im b e_n. Several
    frequencies share A and b: their columns side by side, one real product with A a
    stage (a vmap over omega would move the frequency axis at every product)."""
    As, bs = per_stage(A_tab), per_stage(b_tab)
    n = b_tab.shape[-1]
    m = n + 1
    h = T / bs[0].shape[0]
    k = None if jnp.ndim(omega) == 0 else jnp.shape(omega)[0]
    w = jnp.repeat(jnp.asarray(omega), m) if k else omega  # every column's omega
    e = jnp.tile(jnp.zeros(m).at[n].set(1.0), k or 1)  # b enters every last column (an outer product)
    eye = jnp.tile(jnp.eye(n, m), (1, k or 1))
    xs = (jnp.stack(As, axis=1), jnp.stack(bs, axis=1))  # (n_steps, 3, ...): a step's start, middle, end
    xs = jax.tree_util.tree_map(lambda x: x.reshape((n_blocks, -1) + x.shape[1:]), xs)
    if jnp.iscomplexobj(A_tab):
        def gen(A, b, Y):
            return A @ Y - 1j * w * Y + jnp.outer(b, e)

        Y0 = eye.astype(complex)
    else:
        xs = (xs[0], jnp.asarray(xs[1], complex))

        def gen(A, b, Y):
            Yr, Yi = Y
            return A @ Yr + w * Yi + jnp.outer(b.real, e), A @ Yi - w * Yr + jnp.outer(b.imag, e)

        Y0 = (eye, jnp.zeros_like(eye))

    def block(Y, xb):
        def step(Z, x):
            A, b = x
            return rk4_step(lambda W, i: gen(A[i], b[i], W), Z, 0, h, 1, 2), None

        return jax.lax.scan(step, Y, xb)[0], Y

    YT, Yk = jax.lax.scan(block, Y0, xs)
    if isinstance(YT, tuple):
        YT, Yk = jax.lax.complex(*YT), jax.lax.complex(*Yk)
    Ys = jnp.concatenate([Yk, YT[None]], axis=0)
    return Ys if k is None else jnp.moveaxis(Ys.reshape(Ys.shape[:2] + (k, m)), 2, 0)


@pytree_dataclass
class PeriodicSteadyState:
    """The periodic steady state of pdot = (A - i omega) p + b on a grid.

    p: (n_out, n) complex at t_k = t0 + k T / n_out; multipliers: (n,) the Floquet
    multipliers of the homogeneous system xdot = A x (eigenvalues of e^{i omega T} Phi).
    """

    p: jax.Array
    multipliers: jax.Array


def periodic_steady_state(A_fn, b_fn, omega, T, n_steps: int, *, n_out: int | None = None,
                          t0=0.0, method: str = "rk4", multipliers: bool = True) -> PeriodicSteadyState:
    """Exact periodic steady state p(t) (T-periodic) of pdot = (A - i omega) p + b.

    A_fn: t -> A(t) (n, n) real; b_fn: t -> b(t) (n,) complex; omega (rad/s); T (s).
    The response to the real input Re[b e^{i omega t}] is x = Re[p e^{i omega t}], and
    to Im[b e^{i omega t}] is Im[p e^{i omega t}]. n_steps must be a multiple of n_out
    (default n_out = n_steps): p is returned at t0 + k T / n_out, k = 0..n_out-1.
    """
    _check_out(n_steps, n_out)
    return _steady(*propagate(A_fn, b_fn, omega, t0, T, n_steps, method), omega, T, n_steps, n_out, multipliers)


def periodic_steady_state_stages(A_tab, b_tab, omega, T, *, n_out: int | None = None, method: str = "rk4",
                                 multipliers: bool = True) -> PeriodicSteadyState:
    """:func:`periodic_steady_state` from A and b evaluated beforehand at
    :func:`stage_times` (A_tab (n_t, n, n) real or complex, b_tab (n_t, n) complex;
    :func:`propagate_stages`): the same scheme and steady state, with the system's
    evaluation out of the sequential loop (vectorized, and shared where A does not
    depend on omega). omega (rad/s): a scalar, or (k,) frequencies at once with A and b
    shared (p then (k, n_out, n), multipliers (k, n); RK4 takes them together,
    :func:`_rk4_products`)."""
    n_steps = per_stage(b_tab, method)[0].shape[0]
    _check_out(n_steps, n_out)
    if method == "rk4":  # only the states at the output instants are kept
        n_out = n_steps if n_out is None else n_out
        Ys = _rk4_products(A_tab, b_tab, omega, T, n_out)
        if jnp.ndim(omega):
            return jax.vmap(lambda Y, om: _steady(Y[..., :-1], Y[..., -1], om, T, n_out, n_out, multipliers))(
                Ys, jnp.asarray(omega))
        return _steady(Ys[..., :-1], Ys[..., -1], omega, T, n_out, n_out, multipliers)
    if jnp.ndim(omega):
        return jax.vmap(lambda om: periodic_steady_state_stages(A_tab, b_tab, om, T, n_out=n_out, method=method,
                                                                multipliers=multipliers))(jnp.asarray(omega))
    return _steady(*propagate_stages(A_tab, b_tab, omega, T, method), omega, T, n_steps, n_out, multipliers)


def _check_out(n_steps, n_out):
    if n_out is not None and n_steps % n_out:
        raise InputError("n_steps", n_steps, f"a multiple of n_out = {n_out}")


def _steady(Phi, pp, omega, T, n_steps, n_out, multipliers):
    """The periodic steady state from one period's (Phi, p_part) (:func:`propagate`)."""
    n_out = n_steps if n_out is None else n_out
    n = Phi.shape[-1]
    p0 = periodic_start(Phi[-1], pp[-1])
    stride = n_steps // n_out
    Phi_k, pp_k = Phi[:-1:stride], pp[:-1:stride]
    p = jnp.einsum("kij,j->ki", Phi_k, p0) + pp_k
    mult = floquet_multipliers(jnp.exp(1j * omega * T) * Phi[-1]) if multipliers else jnp.zeros(n, complex)
    return PeriodicSteadyState(p=p, multipliers=mult)


def response_from_rest(A_fn, b_fn, omega, T, n_steps: int, *, n_out: int | None = None, t0=0.0,
                       tol: float = 1e-8, max_cycles: int = 2000, min_cycles: int = 3,
                       observe=None, tables=None):
    """The paper's way: z = x_c + i x_s from rest, zdot = A z + b e^{i omega t}, in real
    time by RK4 (n_steps per period), cycle by cycle until settled.

    Settling is judged, not assumed: after each cycle the change d_n = max over the
    cycle's grid of |y_n - y_{n-1}| of the observed quantity y = observe(z) (default
    |z|^2 componentwise, i.e. H_c^2 + H_s^2) is extrapolated with the observed
    contraction r = d_n / d_{n-1} (Aitken: the remaining error of a geometric
    transient is d_n r / (1 - r)), and integration stops when that estimate is below
    tol * max |y_n| (and at least min_cycles were run), or after max_cycles.

    tables: A and b evaluated beforehand at :func:`stage_times` (rk4), read every
    cycle (``integrate.rk4.harmonic_rk4_cycle``; A_fn and b_fn are then not called).

    Returns dict(p=(n_out, n) complex with z = p e^{i omega t} on the last cycle,
    i.e. directly comparable with :func:`periodic_steady_state`; cycles (int);
    error_estimate (relative); settled (bool)).
    """
    n_out = n_steps if n_out is None else n_out
    if n_steps % n_out:
        raise InputError("n_steps", n_steps, f"a multiple of n_out = {n_out}")
    stride = n_steps // n_out
    h = T / n_steps
    observe = observe or (lambda z: jnp.abs(z) ** 2)

    cycle = harmonic_rk4_cycle(A_fn, b_fn, omega, T, n_steps, stride, t0, tables)

    def one_cycle(z0, c):
        z1, zs = cycle(z0, c)
        return z1, zs, t0 + c * T + h * stride * jnp.arange(n_out)

    n = b_fn(t0).shape[-1] if tables is None else tables[1].shape[-1]
    z0 = jnp.zeros(n, complex)
    z1, zs, _ = one_cycle(z0, 0)
    y = observe(zs)

    def cond(s):
        c, _, _, _, d_prev, err, _ = s
        return (c < max_cycles) & ((c < min_cycles) | (err > tol))

    def body(s):
        c, z, y_prev, _, d_prev, _, _ = s
        z_new, zs_new, ts_new = one_cycle(z, c)
        y_new = observe(zs_new)
        scale = jnp.maximum(jnp.max(jnp.abs(y_new)), 1e-300)
        d = jnp.max(jnp.abs(y_new - y_prev)) / scale
        r = jnp.clip(d / jnp.maximum(d_prev, 1e-300), 0.0, 0.999)
        err = d * r / (1.0 - r) + d * (d >= d_prev)  # not contracting yet: d itself counts
        err = jnp.where(jnp.isfinite(d_prev), err, jnp.inf)
        return c + 1, z_new, y_new, zs_new, d, err, ts_new

    init = (jnp.asarray(1), z1, y, zs, jnp.asarray(jnp.inf), jnp.asarray(jnp.inf), t0 + jnp.zeros(n_out))
    c, _, _, zs, _, err, ts = jax.lax.while_loop(cond, body, init)
    p = zs * jnp.exp(-1j * omega * ts)[:, None]
    return dict(p=p, cycles=c, error_estimate=err, settled=err <= tol)
