"""What a user would otherwise write for the paper's direct time-domain case.

The same ONERA system (``jaxblade.systems.onera.onera_system``), the same realizations
(phases from ``jaxblade.turbulence.synthesis.realization_phases``, stream
STREAM_ALPHA_G) and the same statistics (per-step-in-cycle sums of y, y^2 over the
cycles after the transient) as ``jaxblade.mc.driver``, integrated four ways:

- ``scipy_solve_ivp``: one realization at a time with ``scipy.integrate.solve_ivp``
  (RK45, rtol 1e-6), the right-hand side as one would write it from Eq. 17:
  Mhat(U) qdot = Khat(U, Udot) q + Fhat(U, Udot) u with a NumPy solve per call and
  alpha_G(t) summed from its 40 Shinozuka components; outputs at the 1/800 s grid.
- ``numpy_rk4``: classical RK4 at dt = 1/800 s over a (B, n) batch in NumPy, A(t) and
  B(t) tabulated once at the P half-steps of a cycle, alpha_G tabulated on its period
  at the half-steps (one GEMM per run).
- ``jax_rk4``: the same RK4 as a plain ``lax.scan`` over (B, n) states (jit).
- ``diffrax_tsit5``: diffrax's Tsit5 at a constant step dt, vmapped over the
  realizations, the right-hand side summing alpha_G(t) as in the SciPy version
  (optional: skipped if diffrax is not installed).

All numbers are float64. Each function returns (s1, s2) sums of shape (P, 4) over its
realizations and counted cycles (w_tip m, phi_tip rad, wdot_tip m/s, phidot_tip
rad/s), so that the variances can be set beside the solver's.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

import jaxblade  # noqa: F401  (float64)
from jaxblade.systems.build import onera_system
from jaxblade.turbulence.synthesis import STREAM_ALPHA_G, realization_phases

__all__ = ["Problem", "make_problem", "scipy_solve_ivp", "numpy_rk4", "jax_rk4", "diffrax_tsit5",
           "have_diffrax", "FLOPS"]


class Problem:
    """The constant data of the paper's case in NumPy (host) form.

    Mhat(U) = M0 + U^2 M2, Khat(U, Ud) = K0 + U K1 + U^2 K2 + U Ud K3 and the same
    monomials for Fhat (exact: the ONERA loads are polynomial in U, Udot, see
    ``jaxblade.systems.onera``); A_half, B_half: A(t), B(t) at t = j dt/2,
    j = 0..2P-1 (one cycle); C: (4, n) output rows; f_hz, amp: the alpha_G bins (Hz)
    and amplitudes sqrt(2 G df) (rad).
    """


def make_problem(case, dt: float = 1.0 / 800.0):
    from jaxblade.integrate.discretize import steps_per_cycle
    from jaxblade.aero.stream import pulsating_stream
    from jaxblade.turbulence.spectra import bins_from_gust

    system = onera_system(case)
    flow = case.flow
    P = steps_per_cycle(flow, dt)

    def mats(U, Ud):
        return [np.asarray(a) for a in system.matrices(U, Ud)]

    (M00, K00, F00), (Mp, Kp, Fp), (Mm, Km, Fm), (M11, K11, F11) = (mats(0.0, 0.0), mats(1.0, 0.0),
                                                                   mats(-1.0, 0.0), mats(1.0, 1.0))
    pb = Problem()
    pb.M0, pb.M2 = M00, 0.5 * (Mp + Mm) - M00
    pb.K0, pb.K1, pb.K2, pb.K3 = K00, 0.5 * (Kp - Km), 0.5 * (Kp + Km) - K00, K11 - Kp
    pb.F0, pb.F1, pb.F2, pb.F3 = F00, 0.5 * (Fp - Fm), 0.5 * (Fp + Fm) - F00, F11 - Fp
    th = jnp.arange(2 * P) * (0.5 * dt)
    U, Ud = pulsating_stream(flow, th)
    A, B = jax.vmap(system.AB)(U, Ud)
    pb.A_half, pb.B_half = np.asarray(A), np.asarray(B)
    pb.C = np.asarray(system.outputs)
    alpha, _ = bins_from_gust(case.gust)
    pb.f_hz = np.asarray(alpha.f_hz)
    pb.amp = np.asarray(alpha.amplitudes())
    pb.u0, pb.mu, pb.omega, pb.theta0 = (float(flow.u0), float(flow.mu), float(flow.omega), float(flow.theta0))
    pb.P, pb.dt, pb.n = P, dt, system.layout.n
    return pb


def phases(seed: int, realizations, n_bins: int) -> np.ndarray:
    """(R, n_bins) phases of the given realizations (the solvers' draw)."""
    key = jax.random.PRNGKey(seed)
    r = jnp.asarray(np.asarray(realizations), dtype=jnp.uint32)
    return np.asarray(jax.vmap(lambda i: realization_phases(key, i, n_bins, STREAM_ALPHA_G))(r))


def _alpha_table(pb, ph, n_samples, h):
    """theta0 + alpha_G at t = j h, j = 0..n_samples-1, shape (n_samples, R), one GEMM."""
    t = np.arange(n_samples) * h
    arg = 2 * np.pi * pb.f_hz[:, None] * t[None, :]
    basis = np.concatenate([np.cos(arg), -np.sin(arg)], axis=0)  # (2M, L)
    coef = np.concatenate([pb.amp * np.cos(ph), pb.amp * np.sin(ph)], axis=1)  # (R, 2M)
    return pb.theta0 + basis.T @ coef.T


def _half_period(pb):
    """Period of the alpha_G record in half-steps (lcm of denominators of f_i dt/2)."""
    from fractions import Fraction

    p = 1
    for f in pb.f_hz:
        d = Fraction(float(f) * pb.dt / 2).limit_denominator(1 << 20).denominator
        p = p * d // math.gcd(p, d)
    return p


def _stats(y, P, skip):
    """(s1, s2) (P, 4) from outputs y (n_steps, R, 4) at t = k dt, cycles >= skip."""
    nc = y.shape[0] // P
    y = y[: nc * P].reshape(nc, P, *y.shape[1:])[skip:]
    return y.sum(axis=(0, 2)), (y * y).sum(axis=(0, 2))


# ------------------------------------------------------------------ SciPy solve_ivp


def scipy_solve_ivp(pb, ph_one, n_cycles: int, skip: int = 0, rtol: float = 1e-6, atol: float = 1e-9):
    """One realization (phases (M,)) from rest over n_cycles cycles by solve_ivp
    (RK45). Returns (s1, s2, nfev)."""
    from scipy.integrate import solve_ivp

    amp, w = pb.amp, 2 * np.pi * pb.f_hz
    u0, mu, Om, th0 = pb.u0, pb.mu, pb.omega, pb.theta0

    def rhs(t, x):
        U = u0 * (1 + mu * math.sin(Om * t))
        Ud = u0 * mu * Om * math.cos(Om * t)
        u = th0 + float(np.sum(amp * np.cos(w * t + ph_one)))
        M = pb.M0 + U * U * pb.M2
        K = pb.K0 + U * pb.K1 + U * U * pb.K2 + U * Ud * pb.K3
        F = pb.F0 + U * pb.F1 + U * U * pb.F2 + U * Ud * pb.F3
        return np.linalg.solve(M, K @ x + F * u)

    n_steps = n_cycles * pb.P
    t_eval = np.arange(n_steps) * pb.dt
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), np.zeros(pb.n), method="RK45", t_eval=t_eval, rtol=rtol, atol=atol)
    y = (pb.C @ sol.y).T[:, None, :]
    s1, s2 = _stats(y, pb.P, skip)
    return s1, s2, sol.nfev


# ------------------------------------------------------------------ NumPy batched RK4


def numpy_rk4(pb, ph, n_cycles: int, skip: int = 0):
    """RK4 at dt over a batch (phases (R, M)), NumPy, states (R, n). Returns (s1, s2)."""
    R = ph.shape[0]
    P, dt = pb.P, pb.dt
    Lh = _half_period(pb)
    tab = _alpha_table(pb, ph, Lh, 0.5 * dt)  # (Lh, R)
    AT = np.ascontiguousarray(np.transpose(pb.A_half, (0, 2, 1)))
    Bh = pb.B_half
    x = np.zeros((R, pb.n))
    CT = pb.C.T
    s1 = np.zeros((P, 4))
    s2 = np.zeros((P, 4))
    for c in range(n_cycles):
        for k in range(P):
            j = 2 * k  # A, B periodic in 2P half-steps; the record in Lh
            ja = (2 * (c * P + k)) % Lh
            u0, um, u1 = tab[ja], tab[(ja + 1) % Lh], tab[(ja + 2) % Lh]
            if c >= skip:
                y = x @ CT
                s1[k] += y.sum(0)
                s2[k] += (y * y).sum(0)
            k1 = x @ AT[j] + u0[:, None] * Bh[j]
            k2 = (x + 0.5 * dt * k1) @ AT[j + 1] + um[:, None] * Bh[j + 1]
            k3 = (x + 0.5 * dt * k2) @ AT[j + 1] + um[:, None] * Bh[j + 1]
            jn = (j + 2) % (2 * P)
            k4 = (x + dt * k3) @ AT[jn] + u1[:, None] * Bh[jn]
            x = x + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return s1, s2


# ------------------------------------------------------------------ plain lax.scan RK4


def jax_rk4(pb, ph, n_cycles: int, skip: int = 0):
    """The same RK4 as a plain lax.scan over (R, n) states (jit; compile on first call
    of a shape). Returns a jitted callable run() -> (s1, s2)."""
    R = ph.shape[0]
    P, dt = pb.P, pb.dt
    Lh = _half_period(pb)
    tab = jnp.asarray(_alpha_table(pb, ph, Lh, 0.5 * dt))
    AT = jnp.asarray(np.transpose(pb.A_half, (0, 2, 1)))
    Bh = jnp.asarray(pb.B_half)
    CT = jnp.asarray(pb.C.T)

    @jax.jit
    def run(tab, AT, Bh, CT):
        def step(carry, kk):
            x, s1, s2 = carry
            c, k = kk // P, kk % P
            j = 2 * k
            ja = (2 * kk) % Lh
            u0, um, u1 = tab[ja], tab[(ja + 1) % Lh], tab[(ja + 2) % Lh]
            on = (c >= skip).astype(x.dtype)
            y = x @ CT
            s1 = s1.at[k].add(on * y.sum(0))
            s2 = s2.at[k].add(on * (y * y).sum(0))
            k1 = x @ AT[j] + u0[:, None] * Bh[j]
            k2 = (x + 0.5 * dt * k1) @ AT[j + 1] + um[:, None] * Bh[j + 1]
            k3 = (x + 0.5 * dt * k2) @ AT[j + 1] + um[:, None] * Bh[j + 1]
            jn = (j + 2) % (2 * P)
            k4 = (x + dt * k3) @ AT[jn] + u1[:, None] * Bh[jn]
            return (x + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4), s1, s2), None

        z = jnp.zeros((P, 4))
        (x, s1, s2), _ = jax.lax.scan(step, (jnp.zeros((R, pb.n)), z, z), jnp.arange(n_cycles * P))
        return s1, s2

    return lambda: run(tab, AT, Bh, CT)


# ------------------------------------------------------------------ diffrax (optional)


def have_diffrax() -> bool:
    try:
        import diffrax  # noqa: F401
    except Exception:  # noqa: BLE001 - any import failure means: skip
        return False
    return True


def diffrax_tsit5(pb, ph, n_cycles: int, skip: int = 0):
    """diffrax Tsit5 at the constant step dt, vmapped over realizations (phases
    (R, M)); the right-hand side as in the SciPy version (a solve of Mhat(U) per
    stage, shared by the batch; alpha_G summed). Returns a jitted run() -> (s1, s2)."""
    import diffrax

    P, dt = pb.P, pb.dt
    n_steps = n_cycles * P
    ts = jnp.arange(n_steps) * dt
    c = {k: jnp.asarray(getattr(pb, k)) for k in ("M0", "M2", "K0", "K1", "K2", "K3", "F0", "F1", "F2", "F3")}
    amp, w = jnp.asarray(pb.amp), jnp.asarray(2 * np.pi * pb.f_hz)
    u0, mu, Om, th0 = pb.u0, pb.mu, pb.omega, pb.theta0
    C = jnp.asarray(pb.C)

    def vf(t, x, phr):
        U = u0 * (1 + mu * jnp.sin(Om * t))
        Ud = u0 * mu * Om * jnp.cos(Om * t)
        u = th0 + jnp.sum(amp * jnp.cos(w * t + phr))
        M = c["M0"] + U * U * c["M2"]
        K = c["K0"] + U * c["K1"] + U * U * c["K2"] + U * Ud * c["K3"]
        F = c["F0"] + U * c["F1"] + U * U * c["F2"] + U * Ud * c["F3"]
        return jnp.linalg.solve(M, K @ x + F * u)

    term = diffrax.ODETerm(vf)

    def one(phr):
        sol = diffrax.diffeqsolve(term, diffrax.Tsit5(), t0=0.0, t1=(n_steps - 1) * dt, dt0=dt, y0=jnp.zeros(pb.n),
                                  args=phr, saveat=diffrax.SaveAt(ts=ts),
                                  stepsize_controller=diffrax.ConstantStepSize(), max_steps=n_steps + 8)
        return sol.ys @ C.T  # (n_steps, 4)

    @jax.jit
    def run(ph):
        y = jnp.transpose(jax.vmap(one)(ph), (1, 0, 2))  # (n_steps, R, 4)
        nc = n_steps // P
        y = y.reshape(nc, P, *y.shape[1:])[skip:]
        return y.sum(axis=(0, 2)), (y * y).sum(axis=(0, 2))

    php = jnp.asarray(ph)
    return lambda: run(php)


# ------------------------------------------------------------------ flop counts


def FLOPS(n: int, n_out: int = 4, K: int = 10, n_bins: int = 40, rk45_fev_per_step: float = 6.0):
    """Floating-point operations per realization-step (a multiply-add counts 2),
    by method. n: state size; K: the lifted block length.

    - lifted: one (n_out K + n) x (n + K + 1) block map per K steps, plus the
      statistics (y and y^2 added: 3 flops per output);
    - per-step exact map: x <- Phi x + g0 u0 + g1 u1 and y = C x;
    - RK4 (tabulated A, B): 4 stages of a dense A x (2 n^2), B u (2 n) and the stage
      combinations (about 8 n), plus y = C x;
    - solve_ivp RK45: per right-hand side an LU solve (2/3 n^3 + 2 n^2), the sums
      K x (2 n^2) and the three matrix polynomials (about 10 n^2), alpha_G
      (about 2 + 20 per bin for the cosine), times the evaluations per output step.
    """
    lifted = 2 * (n_out * K + n) * (n + K + 1) / K + 3 * n_out
    step = 2 * n * n + 4 * n + 2 * n_out * n + 3 * n_out
    rk4 = 4 * (2 * n * n + 2 * n) + 8 * n + 2 * n_out * n + 3 * n_out
    rhs = 2 / 3 * n**3 + 2 * n**2 + 2 * n**2 + 10 * n**2 + 22 * n_bins
    return dict(lifted=lifted, per_step_map=step, rk4=rk4, rk45_rhs=rhs,
                solve_ivp=rk45_fev_per_step * rhs)
