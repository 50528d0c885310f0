"""The nonlinear ONERA model's stall part (jaxblade/aero/stall.py) at the section level,
through the pitch loop of jaxblade/analysis/stall.py, against models written here from
docs/model.md ("The blade through stall"), not through our code:

- the coefficient form in reduced time tau = u0 t / b, integrated by scipy's DOP853:
  C_L = s alpha' + C1 + C2,  C1' + lam C1 = lam a0 alpha + delta alpha',
  C2'' + a C2' + r C2 = -(r dC + e dC'),  r = (r0 + r2 dC^2)^2, a = a0 + a2 dC^2,
  e = e2 dC^2;
- below stall (dC = 0) the linear element's harmonic response in closed form,
  C1 = (lam a0 + i k delta) alpha_hat / (lam + i k).

The break-point curve's stall angle and post-stall slope are test values (no published
NACA 0012 pair was found); the coefficients are the quoted lift set of
aero.stall.COEFFICIENT_SETS.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from jaxblade.aero.onera import onera_circulation_rate, onera_loads
from jaxblade.aero.stall import (COEFFICIENT_SETS, stall_coefficients, stall_deviation, stall_deviation_rate,
                                 static_lift_coefficient)
from jaxblade.analysis.lift import B_TABLE1
from jaxblade.analysis.stall import loop_history, loop_steps, stall_loop
from jaxblade.errors import InputError
from jaxblade.integrate.rk4 import rk4_step
from jaxblade.params import (Onera, OneraStall, StallBreakPoint, StallCoefficients, StallLoad, StallTable)

from ..compiles import assert_no_recompile

QUOTED = {k: v for k, v in COEFFICIENT_SETS["quoted-naca0012-lift"].items() if k != "source"}
ONERA = Onera()
DEG = math.pi / 180.0
U0, B, RHO = 20.0, B_TABLE1, 1.225


def _stall(alpha_s_deg=12.0, slope_post=-1.0, moment=None, coefficients=None):
    c = StallCoefficients(**(coefficients or QUOTED))
    return OneraStall(onera=ONERA, lift=StallLoad(StallBreakPoint(alpha_s_deg * DEG, slope_post), c), moment=moment)


def _coefficient_form(k, alpha_m, alpha_a, alpha_s, slope_post, coef, n_cycles, n_out):
    """C_L over the last cycle, sampled at n_out points from its start, by DOP853 on the
    coefficient form (module docstring), from the steady state at alpha_m."""
    o = ONERA

    def dev(al):  # the break point's deviation and its slope d(dC)/d(alpha)
        ex = abs(al) - alpha_s
        return (math.copysign((o.a0 - slope_post) * ex, al), o.a0 - slope_post) if ex > 0 else (0.0, 0.0)

    def rhs(tau, y):
        c1, c2, c2p = y
        al, alp = alpha_m + alpha_a * math.sin(k * tau), alpha_a * k * math.cos(k * tau)
        dc, ddc = dev(al)
        r = (coef["r0"] + coef["r2"] * dc**2) ** 2
        a = coef["a0"] + coef["a2"] * dc**2
        e = coef["e2"] * dc**2
        return [-o.lam * c1 + o.lam * o.a0 * al + o.delta * alp, c2p, -a * c2p - r * c2 - r * dc - e * ddc * alp]

    period = 2 * math.pi / k
    y0 = [o.a0 * alpha_m, -dev(alpha_m)[0], 0.0]
    tau = (n_cycles - 1) * period + np.arange(n_out) * period / n_out
    sol = solve_ivp(rhs, (0.0, tau[-1]), y0, method="DOP853", rtol=1e-12, atol=1e-13, t_eval=tau, max_step=0.05)
    al_p = alpha_a * k * np.cos(k * tau)
    return o.s * al_p + sol.y[0] + sol.y[1]


def test_below_stall_the_model_is_the_linear_element():
    """dC = 0 exactly all through the motion, so the stall states' forcing is exactly
    zero and they stay at rest: C_L is the linear element's RK4 history
    (onera_circulation_rate and onera_loads stepped here; 1e-14, the rounding of another
    order of sums), and both are the linear element's closed-form harmonic response."""
    k, am, aa = 0.3, 2.0 * DEG, 3.0 * DEG
    st = _stall(alpha_s_deg=20.0)
    n = loop_steps(k)
    cl, _, al = (np.asarray(v) for v in loop_history(st, B, RHO, U0, k, am, aa, n_steps=n, n_cycles=12))
    assert np.all(np.asarray(stall_deviation(st.lift.curve, ONERA.a0, jnp.asarray(al))) == 0.0)
    omega = k * U0 / B
    h = 2 * math.pi / omega / n

    def f(g, t):
        return onera_circulation_rate(ONERA, B, U0, U0, am + aa * jnp.sin(omega * t), aa * omega * jnp.cos(omega * t),
                                      g)

    def body(g, i):
        t = i * h
        a, ad = am + aa * jnp.sin(omega * t), aa * omega * jnp.cos(omega * t)
        lift, _ = onera_loads(ONERA, B, -0.5, RHO, U0, U0, 0.0, a, ad, g, ad)
        return rk4_step(f, g, t, h), lift / (RHO * U0**2 * B)

    _, cl_lin = jax.lax.scan(body, jnp.asarray(ONERA.a0 * U0 * am), jnp.arange(12 * n, dtype=jnp.float64))
    np.testing.assert_allclose(cl.ravel(), np.asarray(cl_lin), rtol=0, atol=1e-14)
    # the closed form over the last cycle, phase k tau from 0
    phase = np.arange(n) * 2 * math.pi / n
    c1 = (ONERA.lam * ONERA.a0 + 1j * k * ONERA.delta) / (ONERA.lam + 1j * k) * aa
    exact = ONERA.a0 * am + np.imag(c1 * np.exp(1j * phase)) + ONERA.s * aa * k * np.cos(phase)
    # after 11 cycles the start's remainder is exp(-lam 2 pi 11 / k) = 1e-15; RK4's error at
    # h_tau = 0.05 is what is left: 6.3e-12 (2026-12-24)
    np.testing.assert_allclose(cl[-1], exact, rtol=0, atol=1e-10)


@pytest.mark.slow
def test_through_stall_the_loop_is_the_coefficient_form_integrated_by_scipy():
    """A loop 10 +- 8 deg through a 12 deg break point at k = 0.1: our Peters-form RK4
    against DOP853 on the coefficient form, the last of 6 cycles: 7.3e-7 in C_L at
    h_tau = 0.049, 1.5e-8 at a quarter of that step (2026-12-24). Between, the error is
    erratic (4.6e-7 at h_tau = 0.061, 1.1e-7 at 0.020): the deviation's slope jumps at the
    break point, which falls anywhere within a step, so the order is not RK4's clean 4."""
    k, am, aa = 0.1, 10.0 * DEG, 8.0 * DEG
    st = _stall()
    ref = _coefficient_form(k, am, aa, 12.0 * DEG, -1.0, QUOTED, 6, 64)
    errs = []
    for n in (1280, 5120):  # h_tau = 0.049, 0.012
        cl, _, _ = loop_history(st, B, RHO, U0, k, am, aa, n_steps=n, n_cycles=6)
        errs.append(np.max(np.abs(np.asarray(cl)[-1][:: n // 64] - ref)))
    assert errs[0] < 2e-6, errs
    assert errs[1] < errs[0] / 8, errs  # better than second order's 16x would need; 47x seen


@pytest.mark.slow
def test_a_slow_oscillation_follows_the_static_curve():
    """k -> 0: the loop collapses onto the static curve, its largest distance from it
    falling in proportion to k (the lags are O(k))."""
    st = _stall()
    gaps = []
    for k in (0.004, 0.002):
        r = stall_loop(st, k=k, alpha_m=10.0 * DEG, alpha_a=8.0 * DEG)
        gaps.append(np.max(np.abs(r.cl - r.cl_static)))
    assert gaps[0] < 0.03, gaps  # 0.019 at k = 0.004 (2026-12-24)
    assert 1.6 < gaps[0] / gaps[1] < 2.4, gaps


def test_an_oscillation_through_stall_overshoots_and_reattaches_late():
    """10 +- 8 deg at k = 0.1 through a 12 deg break point: the lift overshoots the
    static maximum a0 alpha_s; the loop turns clockwise (upstroke above downstroke,
    loop_area > 0) where the linear element's own loop for the same motion turns the
    other way (its lift leads the angle: the delta alpha' and apparent-mass terms), so
    stall adds a clockwise loop larger than the linear one; and on the downstroke below the stall
    angle the lift stays below the linear model's for the same motion: the flow has not
    reattached. No published NACA 0012 loop with these coefficients was found to
    compare with; these are the features Tran & Petot's model is built to give (a
    measured loop of another section shows them too:
    test_the_loop_has_the_features_of_a_measured_loop)."""
    k, am, aa = 0.1, 10.0 * DEG, 8.0 * DEG
    r = stall_loop(_stall(), k=k, alpha_m=am, alpha_a=aa)
    lin = stall_loop(_stall(alpha_s_deg=85.0), k=k, alpha_m=am, alpha_a=aa)
    s = r.stats
    assert s["cl_static_max"] == pytest.approx(ONERA.a0 * 12.0 * DEG, rel=1e-3)  # a sample near the break point
    assert s["cl_overshoot"] > 0.1
    assert lin.stats["loop_area"] < 0 < s["loop_area"]
    assert s["loop_area"] - lin.stats["loop_area"] > 2 * abs(lin.stats["loop_area"])
    down = np.diff(np.append(r.alpha, r.alpha[0])) < 0
    below = down & (r.alpha < 11.0 * DEG) & (r.alpha > 6.0 * DEG)
    assert below.any()
    assert np.min(r.cl[below] - lin.cl[below]) < -0.1
    # the largest lift comes past the stall angle, on the upstroke
    assert s["alpha_at_cl_max_deg"] > 12.0


@pytest.mark.slow
def test_table_and_break_point_are_the_same_curve_and_the_rate_is_its_derivative():
    """A table sampling the break-point curve at its kinks interpolates it exactly; the
    deviation's rate is its derivative times alpha_dot (central differences)."""
    bp = StallBreakPoint(12.0 * DEG, -1.0)
    a = np.array([-30.0, -12.0, 0.0, 12.0, 30.0]) * DEG
    c_bp = ONERA.a0 * a - np.asarray(stall_deviation(bp, ONERA.a0, jnp.asarray(a)))
    tab = StallTable(alpha=a, c=c_bp)
    al = jnp.linspace(-29.0, 29.0, 59) * DEG
    np.testing.assert_allclose(stall_deviation(tab, ONERA.a0, al), stall_deviation(bp, ONERA.a0, al), atol=1e-14)
    x, xd, eps = 15.0 * DEG, 0.7, 1e-6
    dc, dc_dot = stall_deviation_rate(tab, ONERA.a0, jnp.asarray(x), jnp.asarray(xd))
    fd = (stall_deviation(tab, ONERA.a0, x + eps) - stall_deviation(tab, ONERA.a0, x - eps)) / (2 * eps) * xd
    assert float(dc_dot) == pytest.approx(float(fd), rel=1e-8)
    assert float(dc) == pytest.approx((ONERA.a0 + 1.0) * 3.0 * DEG, rel=1e-12)
    r, a_, e = stall_coefficients(StallCoefficients(**QUOTED), 0.5)
    assert (float(r), float(a_), float(e)) == pytest.approx(((0.2 + 0.1 * 0.25) ** 2, 0.25 + 0.1 * 0.25, -0.07 * 0.25))


@pytest.mark.slow
def test_the_moment_part_follows_its_static_curve_slowly():
    """A quarter-chord moment table (test values: C_M = 0 to 12 deg, then falling to
    -0.1 at 20 deg) with the lift's coefficients standing in for the moment's (no
    moment set was found): at k = 0.004 the dynamic C_M, less the linear element's own
    apparent-mass moment, follows the static C_M."""
    tab = StallTable(alpha=np.array([-25.0, -12.0, 12.0, 20.0, 25.0]) * DEG, c=np.array([0.15, 0.0, 0.0, -0.1, -0.15]))
    st = _stall(moment=StallLoad(tab, StallCoefficients(**QUOTED)))
    r = stall_loop(st, k=0.004, alpha_m=10.0 * DEG, alpha_a=8.0 * DEG)
    assert np.min(r.cm_static) == pytest.approx(-0.075, abs=1e-3)  # the table at 18 deg
    assert np.max(np.abs(r.cm - r.cm_static)) < 0.01


@pytest.mark.slow
def test_gradient_of_the_loop_against_finite_differences():
    """d/d e2 and d/d r0 of the mean C_L^2 over the last cycle (reverse mode through the
    scan) against central differences."""
    k, am, aa, n = 0.2, 10.0 * DEG, 8.0 * DEG, 700

    def stat(e2, r0):
        st = _stall(coefficients={**QUOTED, "e2": e2, "r0": r0})
        cl, _, _ = loop_history(st, B, RHO, U0, k, am, aa, n_steps=n, n_cycles=4)
        return jnp.mean(cl[-1] ** 2)

    g = jax.grad(stat, argnums=(0, 1))(-0.07, 0.2)
    for i, (x, eps) in enumerate(((-0.07, 1e-4), (0.2, 1e-5))):
        args = lambda v: (v, 0.2) if i == 0 else (-0.07, v)  # noqa: E731
        fd = (stat(*args(x + eps)) - stat(*args(x - eps))) / (2 * eps)
        assert float(g[i]) == pytest.approx(float(fd), rel=1e-5)
        assert float(g[i]) != 0.0


@pytest.mark.parametrize("make, name", [
    (lambda: StallCoefficients(r0=-0.2, r2=0.1, a0=0.25, a2=0.1, e2=-0.07), "StallCoefficients.r0"),
    (lambda: StallCoefficients(r0=0.2, r2=-0.1, a0=0.25, a2=0.1, e2=-0.07), "StallCoefficients.r2"),
    (lambda: StallCoefficients(r0=0.2, r2=0.1, a0=0.25, a2=0.1, e2=float("nan")), "StallCoefficients.e2"),
    (lambda: StallBreakPoint(alpha_s=0.0, slope_post=-1.0), "StallBreakPoint.alpha_s"),
    (lambda: StallTable(alpha=np.array([0.0, 0.2, 0.1]), c=np.array([0.0, 1.0, 0.5])), "StallTable.alpha"),
    (lambda: StallTable(alpha=np.array([0.0, 0.2]), c=np.array([0.0, 1.0, 0.5])), "StallTable.c"),
    (lambda: StallLoad(curve=1.0, coefficients=StallCoefficients(**QUOTED)), "StallLoad.curve"),
    (lambda: OneraStall(onera=ONERA, lift=None), "OneraStall.lift"),
])
def test_bad_parameters_are_refused_by_name(make, name):
    with pytest.raises(InputError, match=name.replace(".", r"\.")):
        make()


def test_a_table_off_the_linear_slope_at_small_angles_is_refused():
    """A table whose slope at alpha = 0 is not the element's a0 (lift) or zero (moment)
    gives dC != 0 below stall: refused by name, with the two slopes."""
    c = StallCoefficients(**QUOTED)
    al = np.array([-0.3, -0.2, 0.0, 0.2, 0.3])
    good = StallTable(alpha=al, c=np.array([-1.0, -0.2 * ONERA.a0, 0.0, 0.2 * ONERA.a0, 1.0]))
    OneraStall(onera=ONERA, lift=StallLoad(good, c))  # the linear part exactly: accepted
    bad = StallTable(alpha=al, c=np.array([-1.0, -1.0, 0.0, 1.0, 1.0]))  # slope 5 1/rad at alpha = 0
    with pytest.raises(InputError, match=r"OneraStall\.lift\.curve.*slope is 5 1/rad.*5\.9 1/rad"):
        OneraStall(onera=ONERA, lift=StallLoad(bad, c))
    shifted = StallTable(alpha=al, c=good.c + 0.01)  # the right slope, c(0) = 0.01
    with pytest.raises(InputError, match=r"OneraStall\.lift\.curve.*c\(0\) = 0\.01"):
        OneraStall(onera=ONERA, lift=StallLoad(shifted, c))
    with pytest.raises(InputError, match=r"OneraStall\.moment\.curve.*slope is 0\.5 1/rad"):
        OneraStall(onera=ONERA, lift=StallLoad(good, c), moment=StallLoad(StallTable(alpha=al, c=0.5 * al), c))
    with pytest.raises(InputError, match=r"OneraStall\.lift\.curve\.alpha.*covering alpha = 0"):
        OneraStall(onera=ONERA, lift=StallLoad(StallTable(alpha=al[3:], c=ONERA.a0 * al[3:]), c))


def test_bad_loop_inputs_are_refused_before_compiling():
    st = _stall()
    with pytest.raises(InputError, match="k"):
        stall_loop(st, k=0.0, alpha_m=0.1, alpha_a=0.1)
    with pytest.raises(InputError, match="alpha_a"):
        stall_loop(st, k=0.1, alpha_m=1.0, alpha_a=0.8)
    tab = StallTable(alpha=np.array([-0.2, 0.2]), c=ONERA.a0 * np.array([-0.2, 0.2]))
    st_tab = OneraStall(onera=ONERA, lift=StallLoad(tab, StallCoefficients(**QUOTED)))
    with pytest.raises(InputError, match=r"stall\.lift\.curve\.alpha"):
        stall_loop(st_tab, k=0.1, alpha_m=0.1, alpha_a=0.15)
    with pytest.raises(InputError, match="stall"):
        stall_loop(ONERA, k=0.1, alpha_m=0.1, alpha_a=0.1)
    with pytest.raises(InputError, match="fits"):  # 2.5e6 steps a cycle, 3 cycles
        stall_loop(st, k=5e-5, alpha_m=0.1, alpha_a=0.1)
    with pytest.raises(InputError, match="n_steps"):  # h_tau = 9.8: RK4 runs, but not the model's loop
        stall_loop(st, k=0.01, alpha_m=0.2, alpha_a=0.1, n_steps=64)


def test_the_static_curve_the_model_returns():
    st = _stall()
    al = jnp.array([5.0, 12.0, 20.0]) * DEG
    np.testing.assert_allclose(static_lift_coefficient(st, al),
                               [ONERA.a0 * 5 * DEG, ONERA.a0 * 12 * DEG, ONERA.a0 * 12 * DEG - 8 * DEG], rtol=1e-12)


def test_a_second_loop_with_new_values_compiles_nothing():
    """New angles, coefficients and break point at the same k (the same step and cycle
    counts): the compiled loop is reused, and the new loop is a different one."""
    def run(v):
        am, e2, a_s = v
        return stall_loop(_stall(alpha_s_deg=a_s, coefficients={**QUOTED, "e2": e2}), k=0.2, alpha_m=am * DEG,
                          alpha_a=6.0 * DEG)

    first = run((9.0, -0.07, 12.0))
    second = assert_no_recompile(run, (9.0, -0.07, 12.0), (11.0, -0.2, 13.0))
    assert second.stats["cl_max"] != first.stats["cl_max"]


def _measured_loop_script():
    """benchmarks/stall_measured_loop.py as a module (its data, its table, its model loop)."""
    import importlib.util
    import os

    path = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "benchmarks",
                        "stall_measured_loop.py")
    spec = importlib.util.spec_from_file_location("stall_measured_loop", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_the_loop_has_the_features_of_a_measured_loop():
    """A measured C_L loop through dynamic stall (OpenFAST's unsteady-aerodynamics
    validation case 05014051: a symmetric section at 15.195 +- 9.685 deg, k = 0.077;
    benchmarks/data/, source and commit in each file's header) against our loop on that
    case's static curve with the quoted NACA 0012 lift set, nothing fitted. The features
    both show: the lift overshoots the static maximum, its largest value comes on the
    upstroke past the static stall angle (14 deg), the loop turns clockwise (area > 0),
    and the downstroke's lift stays well below the static curve (late reattachment).
    Where they differ (docs/model.md, section 6.2): the measured overshoot (0.78, a
    leading-edge vortex's lift and its shedding near 23 deg) is five times ours (0.15),
    and the measured peak comes 5 deg later; the branches' rms C_L difference is 0.35."""
    m = _measured_loop_script()
    ref_alpha, ref_cl = m.measured_loop()
    assert ref_alpha.size == 128 and ref_alpha.min() == pytest.approx(5.51 * DEG)
    assert ref_alpha.max() == pytest.approx(24.88 * DEG)  # the driver's motion: 15.195 +- 9.685 deg
    loop, a0 = m.model_loop()
    c = m.compare(loop, ref_alpha, ref_cl)
    print({k: c[k] for k in ("rms_cl_difference", "upstroke_mean_difference", "downstroke_mean_difference")},
          c["model"], c["measured"])
    for s in (c["model"], c["measured"]):
        assert s["cl_static_max"] == pytest.approx(1.265, abs=0.005)
        assert s["cl_overshoot"] > 0.1
        assert s["alpha_at_cl_max_deg"] > 14.0 + 2.0
        assert s["loop_area"] > 0.1
        assert s["downstroke_min_excess"] < -0.5
    # the model's lift is below the measured on the upstroke (no vortex lift), on average
    assert c["upstroke_mean_difference"] < -0.1 and abs(c["downstroke_mean_difference"]) < 0.1


def test_branch_difference_of_a_loop_against_itself_and_a_shifted_one():
    """A loop against itself (sampled elsewhere on its own branches) differs by the
    interpolation error only (largest at the turning points, where C_L(alpha) on a
    branch is steepest: 0.013 seen, the rest below 1e-3); against itself shifted by 0.1 on the upstroke only, by
    -0.1 there and 0 on the downstroke."""
    from jaxblade.analysis.stall import branch_difference

    t = np.linspace(0.0, 2 * math.pi, 400, endpoint=False)
    a = 0.2 + 0.1 * np.sin(t)
    cl = 5.0 * a + 0.2 * np.cos(t)  # upstroke (cos > 0 near t = 0) above the downstroke
    tr = np.linspace(0.05, 2 * math.pi + 0.05, 57, endpoint=False)
    ar, clr = 0.2 + 0.1 * np.sin(tr), 5.0 * (0.2 + 0.1 * np.sin(tr)) + 0.2 * np.cos(tr)
    d, up = branch_difference(a, cl, ar, clr)
    assert np.max(np.abs(d)) < 0.03 and np.median(np.abs(d)) < 1e-3 and abs(up.sum() - 57 / 2) <= 2  # both turning points count as upstroke
    d2, up2 = branch_difference(a, cl, ar, clr + 0.1 * up)
    assert np.allclose(d2[up2], d[up2] - 0.1, atol=1e-12) and np.allclose(d2[~up2], d[~up2], atol=1e-12)


@pytest.mark.slow
def test_a_slow_oscillation_follows_a_curved_lift_table():
    """A lift table with a rounded stall (test values, 41 points: a0 alpha to 8 deg,
    then a quadratic roll-off to a maximum near 14 deg and a fall beyond; the linear
    part's slope at alpha = 0 is the model's a0) swept slowly through it, 10 +- 8 deg:
    the loop collapses onto the table, its largest distance from the interpolated
    table falling in proportion to k (the lags are O(k))."""
    a0 = float(ONERA.a0)
    deg = np.linspace(-20.0, 20.0, 41)
    x = np.abs(deg) * DEG
    s0 = 8.0 * DEG
    rolled = a0 * x - 0.5 * a0 / (12.0 * DEG) * (x - s0) ** 2  # slope a0 at 8 deg, 0 at 20 deg
    cl = np.sign(deg) * np.where(x <= s0, a0 * x, rolled)
    tab = StallTable(alpha=deg * DEG, c=cl)
    st = OneraStall(onera=ONERA, lift=StallLoad(tab, StallCoefficients(**QUOTED)))
    gaps = []
    for k in (0.004, 0.002):
        r = stall_loop(st, k=k, alpha_m=10.0 * DEG, alpha_a=8.0 * DEG)
        np.testing.assert_allclose(r.cl_static, np.interp(r.alpha, tab.alpha, tab.c), rtol=0, atol=1e-12)
        gaps.append(np.max(np.abs(r.cl - r.cl_static)))
    print(f"largest |C_L - C_L,table|: {gaps[0]:.4f} at k = 0.004, {gaps[1]:.4f} at k = 0.002")
    assert gaps[0] < 0.03, gaps
    assert 1.6 < gaps[0] / gaps[1] < 2.4, gaps
