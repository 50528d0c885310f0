"""The lift comparison of the paper's section II.D (Figs. 2-6; MODEL.md section 7).

A rigid section (w = phi = 0) at pitch theta0 in the pulsating stream
U = u0 (1 + mu sin(Omega t)); the lift ratio L/L0, L0 = rho b a0 theta0 u0^2.

- Classical (Greenberg-Theodorsen, :mod:`jaxblade.aero.classical`): the pulsation
  u_s sin(Omega t) passes through C(k_Omega), so the history is explicit:
  L/L0 = (pi/a0) mu k cos + (2 pi/a0)(1 + mu sin)(1 + mu (F sin + G cos)).
- ONERA (:mod:`jaxblade.aero.onera`): the circulation equation
  t_T Gammadot + lam Gamma = lam a0 U theta0 is integrated with ``lax.scan`` (RK4,
  ``n_steps`` per cycle). Two ways to reach the settled cycle:
  ``n_cycles=None`` (default): start the lag state at the exact periodic solution of
  the discrete map (one cycle from Gamma = 0, then Gamma* = Gamma_T / (1 - m^n),
  m the RK4 amplification of the constant coefficient -lam/t_T), and integrate one
  more cycle from it; ``n_cycles=N``: start from the steady state at u0 and run N
  cycles, returning the cycle-to-cycle change of the last two cycles so that the
  caller can judge the transient (it decays like exp(-lam 2 pi / k_Omega) per cycle,
  see :func:`cycles_to_settle`). Both are differentiable (reverse mode through the scan).
  Settled, it is L/L0 = (s/a0) mu k (1 + mu sin) cos + (1 + mu sin)(1 + mu (F1 sin +
  G1 cos)), C1 = F1 + i G1 = lam/(lam + i k).

Statistics over one settled cycle (uniform samples, endpoint excluded):
``mean``; ``rms`` = the root mean square of the fluctuation of L/L0 about its cycle
mean (= its standard deviation over the cycle); ``rms_total`` = sqrt(mean((L/L0)^2));
``amplitude`` = half the peak-to-peak. Fig. 5 is read as ``rms`` (see
:func:`cycle_stats`).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import InputError
from ..params import Onera
from ..units import RHO_AIR
from .classical import classical_loads, pulsation_through_c
from .functions import lag_function, theodorsen
from .onera import onera_circulation_rate, onera_loads

__all__ = [
    "lift_reference",
    "classical_lift_cycle",
    "onera_lift_cycle",
    "onera_lift_closed_form",
    "classical_lift_closed_form",
    "cycle_stats",
    "cycles_to_settle",
    "lift_sweep",
    "onera_step_response",
    "onera_step_closed_form",
    "omega_from_k",
    "required_steps",
]

#: Table 1's semichord (m), the section of the lift comparison.
B_TABLE1 = 1.57 * 0.0254


def omega_from_k(k_omega, b, u0):
    """Omega (rad/s) from the reduced pulsation frequency k_Omega = Omega b / u0."""
    return k_omega * u0 / b


def lift_reference(onera, b, rho, u0, theta0):
    """L0 = rho b a0 theta0 u0^2 (N/m), the paper's normalization (MODEL.md section 7)."""
    return rho * b * onera.a0 * theta0 * u0**2


def _times(omega, n_steps):
    period = 2.0 * math.pi / omega
    return jnp.arange(n_steps) * (period / n_steps), period / n_steps


def _stream(u0, mu, omega, t):
    return u0 * (1.0 + mu * jnp.sin(omega * t)), u0 * mu * omega * jnp.cos(omega * t)


def classical_lift_cycle(onera, b, rho, u0, mu, omega, theta0, n_steps=256):
    """One cycle of the classical L/L0 with w = phi = 0 (MODEL.md sections 5 and 7).

    onera: supplies a0 of L0 only; b (m); rho (kg/m^3); u0 (m/s); mu (-); omega: the
    pulsation Omega (rad/s); theta0 (rad, nonzero). Returns (t [s], ratio), each
    (n_steps,), t over [0, 2 pi/Omega). The pulsation passes through C(k_Omega).
    """
    from ..checks import lift_cycle_inputs

    lift_cycle_inputs(u0=u0, mu=mu, omega=omega, theta0=theta0, b=b, rho=rho)
    t, _ = _times(omega, n_steps)
    U, Udot = _stream(u0, mu, omega, t)
    c = theodorsen(omega * b / u0)
    u_r = pulsation_through_c(u0, mu, omega, t, c)
    zero = jnp.zeros_like(t)
    lift, _ = classical_loads(b, 0.0, rho, u0, U, Udot, theta0, u_r, u_r, zero, zero, zero,
                              zero, zero, c, omega)
    return t, lift / lift_reference(onera, b, rho, u0, theta0)


def _rk4_cycle(onera, b, u0, mu, omega, theta0, n_steps, gamma0):
    """RK4 over one cycle of dGamma/dt (alpha = theta0, phidot = 0) from gamma0.
    Returns (Gamma at the cycle's end, Gamma at the n_steps sample times)."""
    t, h = _times(omega, n_steps)

    def rate(tt, g):
        U, _ = _stream(u0, mu, omega, tt)
        return onera_circulation_rate(onera, b, u0, U, theta0, 0.0, g)

    def step(g, tn):
        k1 = rate(tn, g)
        k2 = rate(tn + h / 2, g + h / 2 * k1)
        k3 = rate(tn + h / 2, g + h / 2 * k2)
        k4 = rate(tn + h, g + h * k3)
        return g + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), g

    return jax.lax.scan(step, gamma0, t)


def _onera_ratio(onera, b, rho, u0, mu, omega, theta0, t, gamma):
    U, Udot = _stream(u0, mu, omega, t)
    lift, _ = onera_loads(onera, b, 0.0, rho, u0, U, Udot, theta0, 0.0, gamma)
    return lift / lift_reference(onera, b, rho, u0, theta0)


def required_steps(lam, k_omega, minimum=256, z_max=0.25):
    """RK4 steps per cycle (host int) that keep lam h / t_T = 2 pi lam / (k n) <= z_max:
    inside RK4's stability interval (2.79) with margin, and accurate where the lag is
    fast against the cycle (k_Omega -> 0). lam, k_omega concrete (arrays: the worst)."""
    lam = float(np.max(np.asarray(lam, dtype=float)))
    k = float(np.min(np.asarray(k_omega, dtype=float)))
    return max(int(minimum), int(math.ceil(2.0 * math.pi * lam / (z_max * k))))


def _concrete(x):
    try:
        return float(np.asarray(x))
    except (TypeError, jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError):
        return None


def onera_lift_cycle(onera, b, rho, u0, mu, omega, theta0, n_steps=None, n_cycles=None):
    """One settled cycle of the ONERA L/L0 with w = phi = 0 (MODEL.md sections 6-7).

    Arguments as :func:`classical_lift_cycle`, plus the ONERA coefficients (a0, lam,
    s; delta plays no part at phidot = 0). n_steps: RK4 steps per cycle (static);
    n_cycles (static): None for the periodic start (see the module docstring), or the
    number of cycles integrated from Gamma = a0 u0 theta0. n_steps None: chosen by
    :func:`required_steps` (needs concrete lam, Omega, b, u0); an explicit n_steps
    whose step does not resolve the lag (2 pi lam/(k n) > 2) is refused.

    Returns a dict: ``t`` (s), ``ratio`` (n_steps,), ``gamma`` (m/s, n_steps,),
    ``cycle_change``: max |ratio_last - ratio_previous| over the last two cycles
    (for the periodic start, the periodicity residual |Gamma(T) - Gamma(0)| / (a0 u0
    theta0) instead).
    """
    from ..checks import lift_cycle_inputs

    lift_cycle_inputs(u0=u0, mu=mu, omega=omega, theta0=theta0, b=b, rho=rho)
    vals = [_concrete(v) for v in (onera.lam, omega, b, u0)]
    if n_steps is None:
        if None in vals:
            raise InputError("n_steps", None, "an explicit step count when lambda, Omega, b or u0 is traced "
                             "(see required_steps)")
        n_steps = required_steps(vals[0], vals[1] * vals[2] / vals[3])
    elif None not in vals:
        z = 2.0 * math.pi * vals[0] * vals[3] / (vals[1] * vals[2] * n_steps)
        if z > 2.0:  # RK4 is stable to 2.79; past 2 the lag is not resolved at all
            raise InputError("n_steps", n_steps, f">= {required_steps(vals[0], vals[1] * vals[2] / vals[3])} "
                             f"at lambda = {vals[0]:g}, k_Omega = {vals[1] * vals[2] / vals[3]:.4g} "
                             "(the RK4 step must resolve the lag)")
    t, h = _times(omega, n_steps)
    scale = onera.a0 * u0 * theta0
    if n_cycles is None:
        g_end0, _ = _rk4_cycle(onera, b, u0, mu, omega, theta0, n_steps, jnp.zeros_like(scale))
        z = -onera.lam * h * u0 / b
        m = (1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) ** n_steps
        g_star = g_end0 / (1.0 - m)
        g_end, gam = _rk4_cycle(onera, b, u0, mu, omega, theta0, n_steps, g_star)
        change = jnp.abs(g_end - g_star) / jnp.abs(scale)
    else:
        if int(n_cycles) < 2:
            raise InputError("n_cycles", n_cycles, "an integer >= 2 (the last two cycles are compared)")

        def cycle(carry, _):
            g, _prev = carry
            g_end, gam = _rk4_cycle(onera, b, u0, mu, omega, theta0, n_steps, g)
            return (g_end, gam), None

        g0 = scale * jnp.ones(())
        (g, prev), _ = jax.lax.scan(cycle, (g0, jnp.zeros(n_steps) + g0), None, length=int(n_cycles) - 1)
        _, gam = _rk4_cycle(onera, b, u0, mu, omega, theta0, n_steps, g)
        r_prev = _onera_ratio(onera, b, rho, u0, mu, omega, theta0, t, prev)
        r_last = _onera_ratio(onera, b, rho, u0, mu, omega, theta0, t, gam)
        change = jnp.max(jnp.abs(r_last - r_prev))
    ratio = _onera_ratio(onera, b, rho, u0, mu, omega, theta0, t, gam)
    return dict(t=t, ratio=ratio, gamma=gam, cycle_change=change)


def cycles_to_settle(lam, k_omega, tol=1e-12, minimum=3):
    """Cycles (host int) after which the ONERA lag transient is below ``tol``: it
    decays by exp(-lam T / t_T) = exp(-2 pi lam / k_Omega) per cycle."""
    per_cycle = 2.0 * math.pi * float(lam) / float(k_omega)
    return max(int(minimum), int(math.ceil(math.log(1.0 / tol) / per_cycle)) + 2)


def onera_lift_closed_form(onera, mu, k_omega, psi):
    """Settled ONERA L/L0 at azimuths psi = Omega t (rad):
    (s/a0) mu k (1 + mu sin) cos + (1 + mu sin)(1 + mu (F1 sin + G1 cos)), C1 = lam/(lam + ik)."""
    c1 = lag_function(k_omega, onera.lam)
    sn, cs = jnp.sin(psi), jnp.cos(psi)
    return (onera.s / onera.a0) * mu * k_omega * (1 + mu * sn) * cs + (1 + mu * sn) * (
        1 + mu * (jnp.real(c1) * sn + jnp.imag(c1) * cs))


def classical_lift_closed_form(onera, mu, k_omega, psi):
    """Classical L/L0 at azimuths psi = Omega t (rad):
    (pi/a0) mu k cos + (2 pi/a0)(1 + mu sin)(1 + mu (F sin + G cos)), C = C(k_Omega)."""
    c = theodorsen(k_omega)
    sn, cs = jnp.sin(psi), jnp.cos(psi)
    return (math.pi / onera.a0) * mu * k_omega * cs + (2 * math.pi / onera.a0) * (1 + mu * sn) * (
        1 + mu * (jnp.real(c) * sn + jnp.imag(c) * cs))


def cycle_stats(ratio):
    """Statistics of L/L0 over one cycle of uniform samples (endpoint excluded).

    mean; rms: root mean square of the fluctuation about the mean (the standard
    deviation over the cycle) -- the reading taken for the paper's Fig. 5, since the
    total root mean square differs from Fig. 4's mean only at O(mu^2) and would not
    show the models' different dynamic response; rms_total = sqrt(mean(ratio^2)) is
    returned too; amplitude: half peak-to-peak (max - min)/2. The last axis is the
    cycle. Returns a dict of arrays.
    """
    mean = jnp.mean(ratio, axis=-1)
    rms = jnp.sqrt(jnp.mean((ratio - mean[..., None]) ** 2, axis=-1))
    return dict(mean=mean, rms=rms, rms_total=jnp.sqrt(jnp.mean(ratio**2, axis=-1)),
                amplitude=0.5 * (jnp.max(ratio, axis=-1) - jnp.min(ratio, axis=-1)))


def lift_sweep(k_omega, *, model="onera", onera=None, mu=0.1, u0=20.0, theta0=math.radians(3.0),
               b=B_TABLE1, rho=RHO_AIR, n_steps=256):
    """Figs. 4-5: mean, rms (and the rest of :func:`cycle_stats`) of L/L0 against
    k_Omega, vmapped over ``k_omega`` (1-D array, -) in one jitted call. Omega =
    k u0 / b. model: "onera" (periodic start, exact) or "classical". n_steps: samples
    per cycle, raised for ONERA to :func:`required_steps` over the grid.
    Returns a dict of arrays of k_omega's shape (and ``ratio``, (n_k, n_steps))."""
    from ..checks import lift_inputs

    lift_inputs(k_omega, mu=mu, u0=u0, theta0=theta0, b=b, rho=rho, n_steps=n_steps, model=model)
    onera = onera if onera is not None else Onera()
    if model == "onera":
        n_steps = required_steps(onera.lam, k_omega, minimum=n_steps)
    return _lift_sweep(k_omega, model, onera, mu, u0, theta0, b, rho, n_steps)


def _lift_sweep(k_omega, model, onera, mu, u0, theta0, b, rho, n_steps):
    if model not in ("onera", "classical"):
        raise InputError("model", model, "'onera' or 'classical'")
    onera = onera if onera is not None else Onera()
    k = jnp.asarray(k_omega, dtype=jnp.float64)

    def one(kk):
        om = omega_from_k(kk, b, u0)
        if model == "classical":
            _, r = classical_lift_cycle(onera, b, rho, u0, mu, om, theta0, n_steps)
        else:
            r = onera_lift_cycle(onera, b, rho, u0, mu, om, theta0, n_steps)["ratio"]
        return r

    ratio = jax.jit(jax.vmap(one))(k)
    out = cycle_stats(ratio)
    out["ratio"] = ratio
    out["k_omega"] = k
    return out


def onera_step_closed_form(tau, lam, a0=5.9, delta=3.245, kind="pitch"):
    """ONERA's indicial circulatory lift Gamma / (a0 U alpha) against tau = u0 t / b:
    pitch 1 - (1 - delta/a0) e^(-lam tau), plunge 1 - e^(-lam tau) (MODEL.md section 6;
    the OCR's '(a0 - delta/a0)' is read as 1 - delta/a0, which starts at delta/a0)."""
    tau = jnp.asarray(tau, dtype=jnp.float64)
    if kind == "pitch":
        return 1.0 - (1.0 - delta / a0) * jnp.exp(-lam * tau)
    if kind == "plunge":
        return 1.0 - jnp.exp(-lam * tau)
    raise InputError("kind", kind, "'pitch' or 'plunge'")


def onera_step_response(tau_max, onera=None, kind="pitch", n=2000, b=B_TABLE1, u0=20.0):
    """ONERA step responses integrated in time (RK4, ``lax.scan``), Fig. 6.

    A unit step in pitch (alpha and phi step together: phidot is an impulse, which
    puts Gamma(0+) = delta U alpha) or in plunge (alpha steps through -wdot/u0, no
    phidot), U = u0. Returns (tau, Gamma/(a0 u0 alpha)) at n + 1 points on
    [0, tau_max] (tau = u0 t / b). Equal to :func:`onera_step_closed_form` to RK4
    accuracy.
    """
    onera = onera if onera is not None else Onera()
    if kind not in ("pitch", "plunge"):
        raise InputError("kind", kind, "'pitch' or 'plunge'")
    from ..checks import integer, numbers, stream_inputs

    numbers("tau_max", tau_max, lo=0.0, lo_open=True, allowed="a finite reduced time > 0 (semichords)")
    integer("n", n, lo=1, hi=10_000_000)
    stream_inputs(u0=u0, b=b)
    alpha = 1.0
    dt = tau_max * b / u0 / n
    g0 = onera.delta * u0 * alpha if kind == "pitch" else 0.0

    def rate(g):
        return onera_circulation_rate(onera, b, u0, u0, alpha, 0.0, g)

    def step(g, _):
        k1 = rate(g)
        k2 = rate(g + dt / 2 * k1)
        k3 = rate(g + dt / 2 * k2)
        k4 = rate(g + dt * k3)
        return g + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), g

    g_end, gs = jax.lax.scan(step, jnp.asarray(g0, dtype=jnp.float64) * jnp.ones(()), None, length=n)
    gs = jnp.concatenate([gs, g_end[None]])
    tau = jnp.linspace(0.0, tau_max, n + 1)
    return tau, gs / (onera.a0 * u0 * alpha)


def _np(d):
    return {k: np.asarray(v) for k, v in d.items()}


# --- the data of the paper's Figs. 2-6 (dicts of NumPy arrays, for plots and CSVs) ----

PAPER_LAMBDAS = (0.15, 0.3)
FIG45_K = np.linspace(0.01, 1.5, 75)


def _history(k, mu, u0=20.0, n_steps=256, n_periods=2):
    b, theta0 = B_TABLE1, math.radians(3.0)
    om = float(omega_from_k(k, b, u0))
    out = {}
    t, r = classical_lift_cycle(Onera(), b, RHO_AIR, u0, mu, om, theta0, n_steps)
    period = 2 * math.pi / om
    tt = np.concatenate([np.asarray(t) + i * period for i in range(n_periods)] + [[n_periods * period]])
    tile = lambda x: np.concatenate([np.tile(np.asarray(x), n_periods), np.asarray(x)[:1]])  # noqa: E731
    out["t_s"] = tt
    out["classical"] = tile(r)
    for lam in PAPER_LAMBDAS:
        d = onera_lift_cycle(Onera(lam=lam), b, RHO_AIR, u0, mu, om, theta0, n_steps)
        out[f"onera_lam{lam:g}"] = tile(d["ratio"])
    return out


def figure2_data():
    """Fig. 2: L/L0 against t (s) over two settled cycles, Omega = 5 Hz, mu = 0.1,
    u0 = 20 m/s (k_Omega = 0.0626): keys t_s, classical, onera_lam0.15, onera_lam0.3."""
    k = 2 * math.pi * 5.0 * B_TABLE1 / 20.0
    return _history(k, 0.1)


def figure3_data():
    """Fig. 3: L/L0 over two cycles at k_Omega = 0.3, mu = 0.1 (a) and 0.5 (b), u0 = 20 m/s
    (Omega = 23.9 Hz; L/L0 depends on k_Omega and mu only, so the caption's 5 Hz changes
    only the time axis). Keys as Fig. 2, suffixed _mu0.1 and _mu0.5."""
    out = {}
    for mu in (0.1, 0.5):
        d = _history(0.3, mu)
        out.update({f"{k}_mu{mu:g}": v for k, v in d.items()})
    return out


def _fig45(stat, k=None):
    k = FIG45_K if k is None else np.asarray(k, dtype=float)
    out = {"k_omega": k, "classical": np.asarray(lift_sweep(k, model="classical")[stat])}
    for lam in PAPER_LAMBDAS:
        out[f"onera_lam{lam:g}"] = np.asarray(lift_sweep(k, onera=Onera(lam=lam))[stat])
    return out


def figure4_data(k=None):
    """Fig. 4: the cycle mean of L/L0 against k_Omega, u0 = 20 m/s, mu = 0.1:
    keys k_omega, classical, onera_lam0.15, onera_lam0.3."""
    return _fig45("mean", k)


def figure5_data(k=None):
    """Fig. 5: the rms of L/L0 (fluctuation about the cycle mean, see
    :func:`cycle_stats`) against k_Omega; keys as Fig. 4."""
    return _fig45("rms", k)


def figure6_data(tau_max=40.0, n=400):
    """Fig. 6: indicial lift against tau = u0 t / b. Keys: tau; wagner_jones, wagner_exact,
    kussner_sears_sparks, kussner_exact; onera_pitch_lam{0.15,0.3}_delta{0,3.245} and
    onera_plunge_lam{0.15,0.3} (integrated with lax.scan)."""
    tau = np.linspace(0.0, tau_max, n + 1)
    ts = np.maximum(tau, 1e-6)
    out = {"tau": tau, "wagner_jones": np.asarray(wagner_jones_np(tau)),
           "wagner_exact": _exact("wagner", ts), "kussner_sears_sparks": np.asarray(kussner_np(tau)),
           "kussner_exact": _exact("kussner", ts)}
    for lam in PAPER_LAMBDAS:
        for delta in (0.0, 3.245):
            _, g = onera_step_response(tau_max, Onera(lam=lam, delta=delta), "pitch", n)
            out[f"onera_pitch_lam{lam:g}_delta{delta:g}"] = np.asarray(g)
        _, g = onera_step_response(tau_max, Onera(lam=lam), "plunge", n)
        out[f"onera_plunge_lam{lam:g}"] = np.asarray(g)
    return out


def _exact(kind, s):
    from .functions import kussner_exact, wagner_exact

    v = wagner_exact(s) if kind == "wagner" else kussner_exact(s)
    if kind == "kussner":
        v = np.where(s <= 1e-6, 0.0, v)
    return v


def wagner_jones_np(s):
    from .functions import wagner_jones

    return np.asarray(wagner_jones(s))


def kussner_np(s):
    from .functions import kussner_sears_sparks

    return np.asarray(kussner_sears_sparks(s))


FIGURE_DATA = {2: figure2_data, 3: figure3_data, 4: figure4_data, 5: figure5_data, 6: figure6_data}
