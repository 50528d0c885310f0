"""Exact per-step discretization of the periodic ONERA system (u_eta = 0).

With U(t) = u0 (1 + mu sin Omega t) the coefficients of qdot = A(t) q + B(t) u,
u = theta0 + alpha_G, repeat every T = 2 pi / Omega. When T/dt = P is an integer
(dt = 1/800 s, Omega = 8 Hz: P = 100) the map over step k of the cycle,

    x_{k+1} = Phi_k x_k + Gamma0_k u_k + Gamma1_k u_{k+1},

with u held first-order (linear) between samples, is the same in every cycle. Phi_k,
Gamma0_k, Gamma1_k are the transition matrix of the augmented homogeneous system

    d/ds [x; z; v0; v1] = [[A(s), B(s), 0, 0], [0, 0, -1/dt, 1/dt], 0, 0] [x; z; v0; v1],
    z(0) = v0 (so z = u(s) = v0 + (v1 - v0) s/dt),

over the step, computed once per run (not per realization) by the fourth-order
Magnus integrator (two Gauss points per substep, ``expm`` of each substep's
exponent). Its error is O(h^4) in the *time variation* of A only (A constant is exact);
with 8 substeps per 1/800 s step it is far below the Monte Carlo noise (tests
compare it with a fine RK4 run and measure its order). A stiff system (a large ONERA
lag rate lambda U/b) needs more: :func:`magnus_substeps` chooses them from the model's
fastest rate, and :func:`check_finite_map` refuses a map with a NaN or an overflow. The monodromy matrix is the product of the Phi_k over a cycle; its
eigenvalues are the Floquet multipliers (docs/model.md section 9).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import InputError
from ..aero.stream import pulsating_stream
from .magnus import GAUSS_POINTS, balanced_expm, balancing, magnus4_exponent
from ..params import Flow, pytree_dataclass
from ..systems.onera import OneraSystem

__all__ = [
    "steps_per_cycle",
    "PeriodicMap",
    "discretize_periodic",
    "PeriodicInputMap",
    "discretize_periodic_inputs",
    "magnus_substeps",
    "check_finite_map",
]

MAGNUS_SUBSTEPS = 8
#: Largest h omega_model (rad) of a Magnus-4 substep. Beyond h |lambda| ~ 1 the substep's
#: Magnus series is outside its convergence and the map is wrong (3 % at lambda = 2e3 with 8
#: substeps of 1/800 s) or NaN (expm's 16 squarings); at 0.5 the stiff maps agree with an
#: independent stiff integrator to 3e-10 (tests/integrate/test_integrate.py). Every
#: Nyquist-checked dt (dt omega_model <= pi) keeps the 8 substeps.
H_MAGNUS = 0.5


def magnus_substeps(dt: float, rate_rad_s: float) -> int:
    """Substeps of a step of dt (s) for a model whose fastest rate is ``rate_rad_s``
    (rad/s; e.g. 2 pi x :func:`jaxblade.integrate.timegrid.highest_frequency_hz`):
    MAGNUS_SUBSTEPS, or the power-of-two multiple of it (one compiled program per
    doubling) that keeps h rate <= H_MAGNUS. Host side."""
    need = float(dt) * float(rate_rad_s) / H_MAGNUS
    n = MAGNUS_SUBSTEPS
    while n < need:
        n *= 2
    return n


def check_finite_map(pm, *, what: str, name: str, value, remedy: str) -> None:
    """InputError naming the setting ``name`` = ``value`` if a step map (any of Phi, G0,
    G1 of ``pm``; concrete) has a NaN or an infinite entry: never a NaN passed on to a
    variance or called an instability. ``what``: the method and its map; ``remedy``:
    what to change. NaN (a failed expm or solve) and overflow are told apart."""
    arrays = [np.asarray(a) for a in (pm.Phi, pm.G0, pm.G1)]
    if all(np.all(np.isfinite(a)) for a in arrays):
        return
    if any(np.any(np.isnan(a)) for a in arrays):
        kind = "NaN (not a number: a failed matrix exponential or solve, not an overflow)"
    else:
        kind = f"an overflow (entries beyond {np.finfo(float).max:.3g})"
    raise InputError(name, value, f"a setting whose {what} is finite: the map has {kind}; {remedy}")


def steps_per_cycle(flow: Flow, dt: float) -> int:
    """P = T/dt (T = 2 pi/Omega) when it is an integer (to 1e-9), else InputError.

    Host-side (concrete flow.omega and dt)."""
    if not (isinstance(dt, (int, float, np.floating)) and math.isfinite(dt) and dt > 0):
        raise InputError("dt", dt, "a time step > 0 (s)")
    T = 2.0 * math.pi / float(flow.omega)
    P = T / dt
    if abs(P - round(P)) > 1e-9 * P or round(P) < 1:
        raise InputError("dt", dt, f"a step dividing the period T = {T:.6g} s into an integer number of "
                         f"steps for the exact periodic discretization (T/dt = {P:.6g})")
    return int(round(P))


@pytree_dataclass
class PeriodicMap:
    """Per-step-in-cycle maps, shapes Phi (P, n, n), G0 (P, n), G1 (P, n); dt (s)."""

    Phi: jax.Array
    G0: jax.Array
    G1: jax.Array
    dt: float


def _aug(system: OneraSystem, flow: Flow, t, dt):
    """Augmented generator over [x; z; v0; v1], z = the held input: z' = (v1 - v0)/dt,
    z(0) = v0, so u(s) = v0 + (v1 - v0) s/dt. Only A(t), B(t) vary (on the slow time
    scale of Omega), which is what keeps the Magnus error small."""
    U, Ud = pulsating_stream(flow, t)
    A, B = system.AB(U, Ud)
    n = A.shape[0]
    G = jnp.zeros((n + 3, n + 3))
    G = G.at[:n, :n].set(A).at[:n, n].set(B)
    return G.at[n, n + 1].set(-1.0 / dt).at[n, n + 2].set(1.0 / dt)


def _substep_expm(generator, h, substeps: int):
    """The expm of the substeps' exponents: plain within the Nyquist limit (the
    MAGNUS_SUBSTEPS of every ordinary run, whose maps stay as they were), balanced
    (:func:`jaxblade.integrate.magnus.balancing`, once from ``generator`` h) for a
    stiff model's extra substeps, whose tens of thousands of products would accumulate
    the plain expm's error on its far-from-normal exponent."""
    if substeps <= MAGNUS_SUBSTEPS:
        return jax.scipy.linalg.expm
    d = balancing(generator * h)
    return lambda Omega: balanced_expm(Omega, d)


def discretize_periodic(system: OneraSystem, flow: Flow, dt: float, P: int,
                        substeps: int = MAGNUS_SUBSTEPS) -> PeriodicMap:
    """The exact (to the Magnus error) step maps for the P steps of one cycle, with u
    linear between samples. Steps start at t_k = k dt, k = 0..P-1 (psi_k = 2 pi k/P).
    Differentiable in every physical parameter of ``system`` and ``flow``."""
    n = system.layout.n
    h = dt / substeps
    c = jnp.array(GAUSS_POINTS)
    expm = _substep_expm(_aug(system, flow, 0.0, dt), h, substeps)

    def one_step(k):
        t0 = k * dt

        def sub(E, j):
            s1, s2 = (j + c) * h
            A1 = _aug(system, flow, t0 + s1, dt)
            A2 = _aug(system, flow, t0 + s2, dt)
            return expm(magnus4_exponent(A1, A2, h)) @ E, None

        E, _ = jax.lax.scan(sub, jnp.eye(n + 3), jnp.arange(substeps, dtype=jnp.float64))
        # z(0) = v0: the x-response to v0 is E[:n, n] + E[:n, n+1]
        return E[:n, :n], E[:n, n] + E[:n, n + 1], E[:n, n + 2]

    # lax.map, not vmap: a vmapped LU (the solve in AB, the expm) is a batched LAPACK call
    # that fans out on XLA's intra-op pool and, from inside a loop on a 2-thread pool,
    # can deadlock (all workers waiting in ParallelBatchMap); unbatched it runs inline
    Phi, G0, G1 = jax.lax.map(one_step, jnp.arange(P, dtype=jnp.float64))
    return PeriodicMap(Phi=Phi, G0=G0, G1=G1, dt=dt)




@pytree_dataclass
class PeriodicInputMap:
    """Per-step-in-cycle maps of a system with m inputs: Phi (P, n, n), G0 (P, n, m),
    G1 (P, n, m); dt (s). x_{k+1} = Phi_k x_k + G0_k u_k + G1_k u_{k+1}."""

    Phi: jax.Array
    G0: jax.Array
    G1: jax.Array
    dt: float


def discretize_periodic_inputs(system: OneraSystem, flow: Flow, dt: float, P: int, first: int, m: int,
                               substeps: int = MAGNUS_SUBSTEPS) -> PeriodicInputMap:
    """:func:`discretize_periodic` for the m extra inputs ``first .. first + m - 1`` of a
    forward-flight system (``OneraSystem.input_matrix``: e.g. the NN element upwashes
    w_l, m/s, from ``systems.onera.FF_UPWASH``), each held first-order between samples.
    The augmented generator is [[A, B, 0, 0], [0, 0, -I/dt, I/dt], 0, 0] over
    [x; z; v0; v1] (z, v0, v1 of size m), integrated by the same Magnus-4 substeps."""
    n = system.layout.n
    h = dt / substeps
    c = jnp.array(GAUSS_POINTS)
    eye = jnp.eye(m)

    def aug(t):
        U, Ud = pulsating_stream(flow, t)
        A, _ = system.AB(U, Ud)
        B = system.input_matrix(U, Ud)[:, first: first + m]
        G = jnp.zeros((n + 3 * m, n + 3 * m))
        G = G.at[:n, :n].set(A).at[:n, n: n + m].set(B)
        return G.at[n: n + m, n + m: n + 2 * m].set(-eye / dt).at[n: n + m, n + 2 * m:].set(eye / dt)

    expm = _substep_expm(aug(0.0), h, substeps)

    def one_step(k):
        t0 = k * dt

        def sub(E, j):
            s1, s2 = (j + c) * h
            return expm(magnus4_exponent(aug(t0 + s1), aug(t0 + s2), h)) @ E, None

        E, _ = jax.lax.scan(sub, jnp.eye(n + 3 * m), jnp.arange(substeps, dtype=jnp.float64))
        # z(0) = v0: the x-response to v0 is E[:n, z] + E[:n, v0]
        return E[:n, :n], E[:n, n: n + m] + E[:n, n + m: n + 2 * m], E[:n, n + 2 * m:]

    Phi, G0, G1 = jax.lax.map(one_step, jnp.arange(P, dtype=jnp.float64))  # lax.map: see discretize_periodic
    return PeriodicInputMap(Phi=Phi, G0=G0, G1=G1, dt=dt)
