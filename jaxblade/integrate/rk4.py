"""Classical fourth-order Runge-Kutta, written once: the step (``rk4_step``), its
one-step map of a linear system (``rk4_map``), and the ``lax.scan`` loops built on
it (a deterministic run, the u_eta Monte Carlo's cycles with per-sample sums, one
period of a harmonically forced periodic system)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .. import jax_config  # noqa: F401  (float64 before any of our computations)


__all__ = ["RK4_ORDER", "rk4_step", "rk4_map", "rk4_map_of_stages", "RK4_STAGES", "integrate_rk4", "rk4_cycles", "harmonic_rk4_cycle"]


RK4_ORDER = 4


def rk4_step(f, x, t, dt, t_mid=None, t_end=None):
    """One classical RK4 step (order 4) of xdot = f(x, t) from t over dt; x an array
    or a tuple of arrays (f then returns a tuple of the same shapes).

    t_mid, t_end: where f is evaluated for the middle stages and the last one
    (default t + dt/2 and t + dt). Callers whose f reads precomputed tables pass
    table indices instead of times (the u_eta Monte Carlo's half steps, the stage
    matrices of ``rk4_map``)."""
    t_mid = t + 0.5 * dt if t_mid is None else t_mid
    t_end = t + dt if t_end is None else t_end

    def axpy(a, k):  # x + a k, leaf by leaf (a tuple state: e.g. the real and imaginary parts)
        return jax.tree_util.tree_map(lambda xi, ki: xi + a * ki, x, k)

    k1 = f(x, t)
    k2 = f(axpy(0.5 * dt, k1), t_mid)
    k3 = f(axpy(0.5 * dt, k2), t_mid)
    k4 = f(axpy(dt, k3), t_end)
    return jax.tree_util.tree_map(lambda xi, a, b, c, d: xi + (dt / 6.0) * (a + 2.0 * b + 2.0 * c + d),
                                  x, k1, k2, k3, k4)


def integrate_rk4(system, stream, inp, x0, dt, n_steps: int):
    """system: anything with ``rhs(x, u, U, Udot)`` (a ``systems.onera.OneraSystem``).
    Deterministic RK4 run; returns the states at t_k = k dt, k = 0..n_steps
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


def rk4_cycles(system, stream_half, inp_half, x0, dt, P: int, n_cycles: int, c_settle: int):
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
        return rk4_step(f_at, x, j, dt, j + 1, j + 2), x @ C.T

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


#: The stage times of an RK4 step, as fractions of it (the start, the middle, the end).
RK4_STAGES = (0.0, 0.5, 1.0)


def rk4_map_of_stages(G, h):
    """The RK4 step map M (Y_{k+1} = M Y_k) of Y' = G(t) Y over a step of h from G at
    its ``RK4_STAGES`` (a sequence of three (m, m) matrices, or an array (3, m, m))."""
    eye = jnp.eye(G[0].shape[-1], dtype=jnp.result_type(G[0], G[1], G[2]))
    return rk4_step(lambda Y, i: G[i] @ Y, eye, 0, h, 1, 2)


def rk4_map(gen, t, h):
    """One RK4 step map M (Y_{k+1} = M Y_k) of Y' = G(t) Y over [t, t + h]."""
    return rk4_map_of_stages((gen(t), gen(t + 0.5 * h), gen(t + h)), h)  # each stage's matrix once


def harmonic_rk4_cycle(A_fn, b_fn, omega, T, n_steps: int, stride: int = 1, t0=0.0, tables=None):
    """One period of classical RK4 (n_steps steps of h = T/n_steps) for the
    harmonically forced periodic system z' = A(t) z + b(t) e^{i omega t}.

    tables: None, or (A_tab (2 n_steps + 1, n, n), b_tab (2 n_steps + 1, n)), A and b
    evaluated beforehand at the half-step grid t0 + j h/2 of one period
    (``periodic.steady.stage_times``); the coefficients being T-periodic, every cycle
    reads them there (A_fn and b_fn are then not called).

    Returns cycle(z, c) -> (z after cycle c, z at every ``stride``-th step of cycle
    c, starting at t0 + c T): the building block of the start-from-rest methods
    (``response_from_rest`` here, ``timefreq.classical_tf_u_eta``)."""
    h = T / n_steps
    if tables is None:
        def f(z, t):
            return A_fn(t) @ z + b_fn(t) * jnp.exp(1j * omega * t)

        def rk4(z, x):
            t = x
            return rk4_step(f, z, t, h), z
    else:
        A_tab, b_tab = tables
        # the forcing at the half-step grid of one cycle, b e^{i omega t} from t0; cycle c's is
        # that times e^{i omega c T}: no transcendental function in the loop
        fb_tab = b_tab * jnp.exp(1j * omega * (t0 + 0.5 * h * jnp.arange(b_tab.shape[0])))[:, None]
        stages = tuple(jnp.stack([X[:-1:2], X[1::2], X[2::2]], axis=1) for X in (A_tab, fb_tab))  # (n_steps, 3, ...)
        split = not jnp.iscomplexobj(A_tab)  # a real A: z's real and imaginary parts apart, real arithmetic

        def cycle(z, c):
            phase = jnp.exp(1j * omega * c * T)

            def rk4(z, k):
                A, fb = stages[0][k], stages[1][k] * phase  # indexed, not scanned over (no per-cycle copy)
                if split:
                    def f(z, i):
                        return A[i] @ z[0] + fb[i].real, A[i] @ z[1] + fb[i].imag
                else:
                    def f(z, i):
                        return A[i] @ z + fb[i]

                return rk4_step(f, z, 0, h, 1, 2), z

            if split:
                (zr, zi), (zsr, zsi) = jax.lax.scan(rk4, (z.real, z.imag), jnp.arange(n_steps))
                return jax.lax.complex(zr, zi), jax.lax.complex(zsr, zsi)[::stride]
            z1, zs = jax.lax.scan(rk4, z, jnp.arange(n_steps))
            return z1, zs[::stride]

        return cycle

    def cycle(z, c):
        z1, zs = jax.lax.scan(rk4, z, t0 + c * T + h * jnp.arange(n_steps))
        return z1, zs[::stride]

    return cycle
