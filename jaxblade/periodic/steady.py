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
from ..integrate.maps import step_map
from ..integrate.rk4 import harmonic_rk4_cycle
from ..params import pytree_dataclass
from .floquet import floquet_multipliers

__all__ = [
    "propagate",
    "PeriodicSteadyState",
    "periodic_steady_state",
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

    eye = jnp.eye(m, dtype=complex)
    _, Ys = jax.lax.scan(body, eye, jnp.arange(n_steps))
    Y = jnp.concatenate([eye[None], Ys], axis=0)
    return Y[:, :-1, :-1], Y[:, :-1, -1]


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
    n_out = n_steps if n_out is None else n_out
    if n_steps % n_out:
        raise InputError("n_steps", n_steps, f"a multiple of n_out = {n_out}")
    Phi, pp = propagate(A_fn, b_fn, omega, t0, T, n_steps, method)
    n = Phi.shape[-1]
    p0 = jnp.linalg.solve(jnp.eye(n) - Phi[-1], pp[-1])
    stride = n_steps // n_out
    Phi_k, pp_k = Phi[:-1:stride], pp[:-1:stride]
    p = jnp.einsum("kij,j->ki", Phi_k, p0) + pp_k
    mult = floquet_multipliers(jnp.exp(1j * omega * T) * Phi[-1]) if multipliers else jnp.zeros(n, complex)
    return PeriodicSteadyState(p=p, multipliers=mult)


def response_from_rest(A_fn, b_fn, omega, T, n_steps: int, *, n_out: int | None = None, t0=0.0,
                       tol: float = 1e-8, max_cycles: int = 2000, min_cycles: int = 3,
                       observe=None):
    """The paper's way: z = x_c + i x_s from rest, zdot = A z + b e^{i omega t}, in real
    time by RK4 (n_steps per period), cycle by cycle until settled.

    Settling is judged, not assumed: after each cycle the change d_n = max over the
    cycle's grid of |y_n - y_{n-1}| of the observed quantity y = observe(z) (default
    |z|^2 componentwise, i.e. H_c^2 + H_s^2) is extrapolated with the observed
    contraction r = d_n / d_{n-1} (Aitken: the remaining error of a geometric
    transient is d_n r / (1 - r)), and integration stops when that estimate is below
    tol * max |y_n| (and at least min_cycles were run), or after max_cycles.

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

    cycle = harmonic_rk4_cycle(A_fn, b_fn, omega, T, n_steps, stride, t0)

    def one_cycle(z0, c):
        z1, zs = cycle(z0, c)
        return z1, zs, t0 + c * T + h * stride * jnp.arange(n_out)

    n = b_fn(t0).shape[-1]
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
