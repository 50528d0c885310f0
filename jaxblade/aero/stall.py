"""The nonlinear ONERA model's stall part in Peters' circulation form (docs/model.md,
"The blade through stall"; Tran & Petot 1981, Petot 1989, in the form of McAlister,
Lambert & Petot, NASA TP 2399, 1984, their Eq. 3, as attributed: not checked against the
report; docs/model.md section 13 says which references were verified).

One element per call, per unit span, SI, every argument broadcastable (the pointwise
style of :mod:`jaxblade.aero.onera`). The linear element (the circulation Gamma of
:func:`jaxblade.aero.onera.onera_circulation_rate`) is unchanged; each load adds a
second-order stall state, written as a circulation like Gamma (m/s):

    t_T^2 G2'' + a t_T G2' + r G2 = -(r U dC + e t_T U d(dC)/dt),   t_T = b/u0,

with r = (r0 + r2 dC^2)^2, a = a0 + a2 dC^2, e = e2 dC^2 (reduced time tau = t/t_T),
dC = slope alpha - c_static(alpha) the static curve's deviation from its linear part
(slope a0 for the lift, 0 for a symmetric section's quarter-chord moment). The lift
adds rho b U G2 (N/m) at the quarter chord, the moment 2 rho b^2 U G2m (N, nose-up):
with U constant, G2 = U C2 of the coefficient form, and the steady state G2 = -U dC
gives back the static curve. Where dC = 0 the stall state is unforced and, started at
rest, stays exactly zero: the linear model.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..errors import InputError
from ..params import OneraStall, StallBreakPoint, StallCoefficients, StallLoad, StallTable

__all__ = ["H_TAU_LIMIT", "COEFFICIENT_SETS", "COEFFICIENT_NAMES", "DEFAULT_SET", "stall_model", "stall_deviation", "stall_deviation_rate", "stall_coefficients", "stall_state_rate",
           "stall_element_rates", "stall_loads", "stall_steady_states", "static_lift_coefficient",
           "static_moment_coefficient"]

#: The coarsest reduced time step h_tau = dt U / b an RK4 run of the stall states may take
#: (the section's loop: C_L within 3.1e-6 of DOP853 there, 7.3e-7 at h_tau = 0.05, for
#: 10 +- 8 deg at k = 0.1 through a break point; tests/aero/test_stall.py). The blade's
#: Monte Carlo takes the same bound (at 1/800 s the paper's blade has h_tau = 0.79 and
#: its stall states were seen to diverge).
H_TAU_LIMIT = 0.25

#: Published coefficient sets (r0, r2, a0, a2, e2), each with its source. The only set
#: found (issue 31's search, 2026-12-24) is the lift's, as QUOTED by a secondary source;
#: it has not been checked against Petot's report. No moment set was found: a moment
#: stall state needs the user's coefficients.
COEFFICIENT_SETS = {
    "quoted-naca0012-lift": dict(
        r0=0.20, r2=0.10, a0=0.25, a2=0.10, e2=-0.07,
        source="as quoted in github.com/mondididi/Multifidelity-LCO-Prediction, src/mflco/aero/onera_stall.py "
               "(commit 2c58ca1), which attributes them to Petot (NASA TM-88917, App. B) and McAlister, Lambert "
               "& Petot (NASA TP 2399, 1984) for NACA 0012; secondary, not checked against the primary source"),
}

#: The coefficient set an entry point takes when none is named.
DEFAULT_SET = "quoted-naca0012-lift"
#: The coefficients of a set, in the order of :class:`jaxblade.params.StallCoefficients`.
COEFFICIENT_NAMES = ("r0", "r2", "a0", "a2", "e2")


def stall_model(onera, curve, coefficients: str = DEFAULT_SET, overrides: dict | None = None,
                moment: StallLoad | None = None) -> OneraStall:
    """The :class:`~jaxblade.params.OneraStall` every entry point builds (the stall
    command, ``variance --stall``, a case file's ``[onera] model = "stall"``): ``onera``
    the linear part, ``curve`` the static lift curve (a break point or a table),
    ``coefficients`` a name in :data:`COEFFICIENT_SETS` with ``overrides`` (name ->
    value) over it; ``moment`` a moment stall part (None: lift only). InputError
    naming ``coefficients`` for an unknown set, StallCoefficients' own for a value."""
    if coefficients not in COEFFICIENT_SETS:
        raise InputError("coefficients", coefficients, f"one of {sorted(COEFFICIENT_SETS)}")
    values = {n: COEFFICIENT_SETS[coefficients][n] for n in COEFFICIENT_NAMES}
    values.update(overrides or {})
    return OneraStall(onera=onera, lift=StallLoad(curve, StallCoefficients(**values)), moment=moment)


def _break_point(curve, slope, alpha):
    excess = jnp.maximum(jnp.abs(alpha) - curve.alpha_s, 0.0)
    return jnp.sign(alpha) * (slope - curve.slope_post) * excess


def _table(curve, slope, alpha):
    # not extrapolated: an angle outside the table gives NaN, so that a blade run whose
    # angle leaves it ends as a non-finite (failed) run, never as a silently clamped curve
    a = jnp.asarray(curve.alpha)
    inside = (alpha >= a[0]) & (alpha <= a[-1])
    return jnp.where(inside, slope * alpha - jnp.interp(alpha, a, curve.c), jnp.nan)


_DEVIATION = {StallBreakPoint: _break_point, StallTable: _table}


def stall_deviation(curve, slope, alpha):
    """dC = slope alpha - c_static(alpha) (-): the static curve's deviation from its
    linear part. curve: :class:`~jaxblade.params.StallBreakPoint` or
    :class:`~jaxblade.params.StallTable` (NaN at an angle outside the table: no
    extrapolation); slope (1/rad); alpha (rad)."""
    return _DEVIATION[type(curve)](curve, slope, alpha)


def stall_deviation_rate(curve, slope, alpha, alpha_dot):
    """(dC, d(dC)/dt): the deviation and its rate (1/s) for alpha_dot (rad/s), by the
    forward derivative of :func:`stall_deviation` (a table's: its segment's slope)."""
    return jax.jvp(lambda al: stall_deviation(curve, slope, al), (alpha,), (alpha_dot,))


def stall_coefficients(coefficients, dc):
    """(r, a, e) at the deviation dC (reduced time): r = (r0 + r2 dC^2)^2,
    a = a0 + a2 dC^2, e = e2 dC^2."""
    d2 = dc * dc
    c = coefficients
    return (c.r0 + c.r2 * d2) ** 2, c.a0 + c.a2 * d2, c.e2 * d2


def stall_state_rate(coefficients, t_T, U, dc, dc_dot, g2, g2_dot):
    """(dG2/dt [m/s^2], d2G2/dt2 [m/s^3]) of one stall state from
    t_T^2 G2'' + a t_T G2' + r G2 = -(r U dC + e t_T U dC_dot); t_T (s), U (m/s),
    dC (-), dC_dot (1/s), G2 (m/s), G2_dot (m/s^2)."""
    r, a, e = stall_coefficients(coefficients, dc)
    inv_t2 = 1.0 / (t_T * t_T)  # a reciprocal, multiplied: XLA left x / y as is in one compile and made it
    # x * (1 / y) in another (a 4-device shard_map), which moved the last bits (tests/mc/test_sharding.py)
    g2_ddot = (-(r * (g2 + U * dc) + e * t_T * U * dc_dot) - a * t_T * g2_dot) * inv_t2
    return g2_dot, g2_ddot


def _loads(stall):
    """((load, linear slope), ...) of the loads that have a stall part."""
    parts = [(stall.lift, stall.onera.a0)]
    if stall.moment is not None:
        parts.append((stall.moment, 0.0))
    return parts


def stall_element_rates(stall, b, u0, U, alpha, alpha_dot, states):
    """Rates of the element's stall states (g2, g2_dot, gm2, gm2_dot) (lift, then
    quarter-chord moment; m/s and m/s^2). stall: :class:`~jaxblade.params.OneraStall`;
    b (m); u0 (m/s, sets t_T = b/u0); U (m/s); alpha (rad), alpha_dot (rad/s). Without
    a moment part its states have zero rates."""
    t_T = b / u0
    out = []
    for load, slope in _loads(stall):
        i = len(out)
        dc, dc_dot = stall_deviation_rate(load.curve, slope, alpha, alpha_dot)
        out += list(stall_state_rate(load.coefficients, t_T, U, dc, dc_dot, states[i], states[i + 1]))
    zero = jnp.zeros_like(jnp.asarray(states[0]))
    out += [zero] * (4 - len(out))
    return tuple(out)


def stall_steady_states(stall, U, alpha):
    """The states (g2, 0, gm2, 0) of the steady flow at alpha (rad), U (m/s):
    G2 = -U dC, which returns the static curves."""
    dc = stall_deviation(stall.lift.curve, stall.onera.a0, alpha)
    g2 = -U * dc
    gm2 = (-U * stall_deviation(stall.moment.curve, 0.0, alpha) if stall.moment is not None
           else jnp.zeros_like(g2))
    zero = jnp.zeros_like(g2)
    return g2, zero, gm2, zero


def stall_loads(b, a, rho, U, states):
    """The stall parts of the lift and of the moment about the elastic axis, per unit
    span: (L2 [N/m], M2_ea [N]), L2 = rho b U G2 at the quarter chord, M2_qc =
    2 rho b^2 U G2m, M2_ea = M2_qc + b (1/2 + a) L2 (a: elastic axis aft of midchord,
    semichords)."""
    l2 = rho * b * U * states[0]
    m2 = 2.0 * rho * b**2 * U * states[2]
    return l2, m2 + b * (0.5 + a) * l2


def static_lift_coefficient(stall, alpha):
    """The static C_L(alpha) (-) the model returns in steady flow: a0 alpha - dC_L."""
    return stall.onera.a0 * alpha - stall_deviation(stall.lift.curve, stall.onera.a0, alpha)


def static_moment_coefficient(stall, alpha):
    """The static quarter-chord C_M(alpha) (-, nose-up) of the stall part: -dC_M (zero
    without a moment part)."""
    if stall.moment is None:
        return jnp.zeros_like(jnp.asarray(alpha, dtype=float))
    return -stall_deviation(stall.moment.curve, 0.0, alpha)
