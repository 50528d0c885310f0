"""``lax.scan`` integrators of the ONERA system, batched over realizations.

- ``rk4_step``: classical fourth-order Runge-Kutta (global error O(dt^4)) for
  qdot = f(q, t) with per-realization coefficients (u_eta != 0: each realization
  has its own U(t)); the state is (B, n).
- ``integrate_rk4``: a plain deterministic run returning the whole history, for
  checks and short runs only (memory grows with the steps).
- ``lifted_cycles``: the exact periodic discretization (``discretize.lifted_blocks``)
  scanned over cycles, with the per-sample output sums of each realization in the
  carry; the state is (n, B) so that each block is one (n_out K + n, n + K + 1) @
  (n + K + 1, B) matmul.
- ``rk4_cycles``: the same statistics with RK4 and per-realization coefficients.

All statistics carried are per realization and per sample-in-cycle: the sums of y
and y^2 over the cycles at or after ``c_settle`` (y = the system's output rows:
w_tip m, phi_tip rad, wdot_tip m/s, phidot_tip rad/s). Memory is independent of the
number of steps.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .statespace import OneraSystem

__all__ = ["rk4_step", "integrate_rk4", "lifted_cycles", "periodic_table", "rk4_cycles", "RK4_ORDER"]

RK4_ORDER = 4


def rk4_step(f, x, t, dt):
    """One classical RK4 step of xdot = f(x, t) (order 4)."""
    k1 = f(x, t)
    k2 = f(x + 0.5 * dt * k1, t + 0.5 * dt)
    k3 = f(x + 0.5 * dt * k2, t + 0.5 * dt)
    k4 = f(x + dt * k3, t + dt)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def integrate_rk4(system: OneraSystem, stream, inp, x0, dt, n_steps: int):
    """Deterministic RK4 run; returns the states at t_k = k dt, k = 0..n_steps
    (shape (n_steps + 1, B, n)).

    stream(t) -> (U (B,), Udot (B,)) in m/s, m/s^2; inp(t) -> u (B,) = theta0 +
    alpha_G (rad); x0 (B, n)."""
    def f(x, t):
        U, Ud = stream(t)
        return system.rhs(x, inp(t), U, Ud)

    def body(x, k):
        xn = rk4_step(f, x, k * dt, dt)
        return xn, xn

    _, xs = jax.lax.scan(body, x0, jnp.arange(n_steps, dtype=jnp.float64))
    return jnp.concatenate([x0[None], xs], axis=0)


def lifted_cycles(G, tab, x0, n_cycles: int, c_settle, n_out: int):
    """Scan the block-lifted periodic maps over ``n_cycles`` cycles.

    G: (nb, n_out K + n, n + K + 1) from ``discretize.lifted_blocks``; tab:
    (Np + K + 1, B) input samples theta0 + alpha_G (rad) at t_j = j dt, periodic in
    Np samples (rows Np.. repeat rows 0..); x0: (n, B); n_cycles (static): cycles
    run; c_settle (may be traced): the first cycle counted. Returns (x_end (n, B),
    S1, S2) with S1, S2 of shape (P n_out, B): per realization, the sums over cycles
    c >= c_settle of y_k and y_k^2, row index k n_out + output.

    One scan step per block: a single (n_out K + n, n + K + 1) @ (n + K + 1, B)
    GEMM, and the block's rows of the sums updated in place, so the loop body and
    its working set stay small whatever P (measured 1.6x faster than a cycle
    body with its blocks unrolled).
    """
    nb, _, cols = G.shape
    n = x0.shape[0]
    K = cols - n - 1
    P = nb * K
    B = x0.shape[1]
    Np = tab.shape[0] - K - 1

    def block(carry, jb):
        x, s1, s2, on = carry
        b, j0 = jb
        ub = jax.lax.dynamic_slice_in_dim(tab, j0, K + 1, axis=0)  # (K + 1, B)
        z = G[b] @ jnp.concatenate([x, ub], axis=0)
        y = z[: n_out * K] * on
        return (z[n_out * K:], s1.at[b].add(y), s2.at[b].add(y * y), on), None

    def cycle(carry, c):
        j0 = jnp.mod(c * P + jnp.arange(nb) * K, Np)
        on = (c >= c_settle).astype(x0.dtype)
        (x, s1, s2, _), _ = jax.lax.scan(block, carry[:3] + (on,), (jnp.arange(nb), j0))
        return (x, s1, s2), None

    z = jnp.zeros((nb, n_out * K, B), x0.dtype)
    (x, S1, S2), _ = jax.lax.scan(cycle, (x0, z, z), jnp.arange(n_cycles))
    return x, S1.reshape(P * n_out, B), S2.reshape(P * n_out, B)


def periodic_table(u, rows: int):
    """Rows 0..rows-1 of the periodic extension of u (Np, B) along axis 0."""
    reps = -(-rows // u.shape[0])
    return jnp.concatenate([u] * reps, axis=0)[:rows]


def rk4_cycles(system: OneraSystem, stream_half, inp_half, x0, dt, P: int, n_cycles: int, c_settle: int):
    """RK4 over ``n_cycles`` cycles of P steps with per-realization coefficients.

    stream_half(j) -> (U, Udot) (B,) and inp_half(j) -> u (B,) at the half-step
    index j (time j dt/2); x0 (B, n). Returns (x_end (B, n), S1, S2 (P n_out, B),
    lognorm_settle (B,)) with S1, S2 as in ``lifted_cycles`` and lognorm_settle the
    log state norm at the first statistics cycle (for growth detection).
    """
    C = system.outputs
    n_out = C.shape[0]
    B = x0.shape[0]

    def f_at(x, j):
        U, Ud = stream_half(j)
        return system.rhs(x, inp_half(j), U, Ud)

    def step(x, k):
        j = 2 * k
        k1 = f_at(x, j)
        k2 = f_at(x + 0.5 * dt * k1, j + 1)
        k3 = f_at(x + 0.5 * dt * k2, j + 1)
        k4 = f_at(x + dt * k3, j + 2)
        xn = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return xn, x @ C.T

    def cycle(carry, c):
        x, S1, S2, ln0 = carry
        x, ys = jax.lax.scan(step, x, c * P + jnp.arange(P))  # ys (P, B, n_out)
        y = jnp.transpose(ys, (0, 2, 1)).reshape(P * n_out, B)
        w = (c >= c_settle).astype(y.dtype)
        ln0 = jnp.where(c == c_settle, jnp.log(jnp.linalg.norm(x, axis=1) + 1e-300), ln0)
        return (x, S1 + w * y, S2 + w * (y * y), ln0), None

    z = jnp.zeros((P * n_out, B))
    (x, S1, S2, ln0), _ = jax.lax.scan(cycle, (x0, z, z, jnp.zeros(B)), jnp.arange(n_cycles))
    return x, S1, S2, ln0
