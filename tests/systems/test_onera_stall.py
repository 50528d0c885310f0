"""The blade through stall (systems/onera_stall.py) in the Monte Carlo: below stall it
is the linear blade on the same realizations; through stall its variance and its
distribution are not the linear ones."""

import math
from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade
from jaxblade.aero.stall import COEFFICIENT_SETS
from jaxblade.errors import InputError
from jaxblade.mc.kernel import LANES, make_plan, rk4_records, run_grid
from jaxblade.params import (Case, Gust, Onera, OneraStall, Sizes, StallBreakPoint, StallCoefficients, StallLoad,
                             StallTable)
from jaxblade.structure.calibrate import default_blade

DEG = math.pi / 180.0
QUOTED = StallCoefficients(**{k: v for k, v in COEFFICIENT_SETS["quoted-naca0012-lift"].items() if k != "source"})
# short runs sharing one compiled kernel: 12 cycles at mu = 0.1's Omega, statistics from the 5th
DT = 1.0 / 3200.0  # h_tau = 0.20 <= aero.stall.H_TAU_LIMIT (1/800 s: 0.79, refused)
SHORT = dict(dt=DT, duration=0.5, settle_time=0.25, realizations=128, seed=3)
SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2)  # 8 linear states, 8 stall states


def _stall(case, alpha_s_deg=12.0, slope_post=-1.0):
    return OneraStall(onera=case.onera, lift=StallLoad(StallBreakPoint(alpha_s_deg * DEG, slope_post), QUOTED))


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade(sizes=SIZES), sizes=SIZES)


@pytest.mark.slow
def test_below_stall_the_stall_monte_carlo_is_the_linear_one(case):
    """The paper's gust level (alpha_G rms 0.33 deg) with random parametric excitation
    (u_eta = 0.02 u0: both runs are RK4 on the same realizations): every element stays
    below a 12 deg stall angle, the stall states stay zero, and the variance and mean
    are the linear Monte Carlo's to 1e-10 relative. Slow (about 65 s on 2 cores): two
    RK4 programs compiled (linear, stall), on the smallest blade (2 flap, 1 torsion
    mode, 2 elements) and one lane batch (128 realizations, the kernel's width)."""
    c = replace(case, gust=Gust(u_eta_rms_ratio=0.02))
    lin = jaxblade.variance(c, "onera-mc", **SHORT)
    st = jaxblade.variance(c, "onera-mc", stall=_stall(c), **SHORT)
    assert st.method == "onera-mc (RK4, stall)" and lin.method == "onera-mc (RK4, u_eta)"
    for f in ("var_w", "var_phi", "var_wdot", "var_phidot"):
        a, b = getattr(lin, f), getattr(st, f)
        assert np.max(np.abs(b - a)) <= 1e-10 * np.max(np.abs(a)), f
    assert np.max(np.abs(st.mean_w - lin.mean_w)) <= 1e-10 * np.max(np.abs(lin.mean_w))


def _fourth_moments(y, P):
    """Per realization, the mean of z^4 (-) over records y (n_stat P, B), each sample
    standardized by the ensemble mean and variance at its sample-in-cycle (a
    Gaussian cyclostationary process gives 3 in the mean): (B,)."""
    z = np.asarray(y).reshape(-1, P, y.shape[-1])
    z = (z - z.mean(axis=(0, 2), keepdims=True)) / z.std(axis=(0, 2), keepdims=True)
    return (z**4).mean(axis=(0, 1))


def _mean_se(v):
    return v.mean(), v.std(ddof=1) / math.sqrt(v.size)


@pytest.mark.slow
def test_through_stall_the_variance_and_the_distribution_are_not_the_linear_ones(case):
    """A gust 400 times the paper's PSD (alpha_G rms 6.6 deg) at theta0 = 10 deg
    against a 12 deg stall angle (flat beyond), on the same 512 realizations: the
    stall blade's peak flap variance is not the linear one (3.6 times it, seen) and
    its tip flap kurtosis departs from 3 and from the linear blade's (seen: linear
    2.797 +- 0.030, stall 2.569 +- 0.081, paired difference -0.229 +- 0.087, 2.6
    standard errors: the weakest of the three facts). The linear
    kurtosis is not 3 either: the 40-bin Shinozuka record is not Gaussian at the
    tip. Slow (about 90 s on 2 cores): two RK4 programs of the smallest blade over
    3 s records at 1/3200 s; 512 realizations for a kurtosis error of 0.08."""
    c = replace(case, flow=replace(case.flow, theta0=10.0 * DEG), gust=Gust(alpha_psd=400 * case.gust.alpha_psd))
    grid = run_grid(c, DT, 3.0, half_steps=True)
    plan, run = make_plan(c, grid, seed=SHORT["seed"], settle_time=SHORT["settle_time"],
                          stall=_stall(c, 12.0, 0.0))
    r = jnp.arange(4 * LANES, dtype=jnp.uint32)
    rec = jax.jit(rk4_records)
    first = run.c_settle * grid.P
    y_st = np.asarray(rec(plan, r))[first:, 0]  # tip flap w (m), (n_stat P, 512)
    y_lin = np.asarray(rec(replace(plan, system=plan.system.linear), r))[first:, 0]
    assert np.all(np.isfinite(y_st)) and y_st.shape == (run.n_stat * grid.P, 4 * LANES)
    m_lin, m_st = _fourth_moments(y_lin, grid.P), _fourth_moments(y_st, grid.P)
    (k_lin, se_lin), (k_st, se_st), (dk, se_dk) = _mean_se(m_lin), _mean_se(m_st), _mean_se(m_st - m_lin)
    v_lin = y_lin.reshape(-1, grid.P, y_lin.shape[-1]).var(axis=(0, 2))
    v_st = y_st.reshape(-1, grid.P, y_st.shape[-1]).var(axis=(0, 2))
    print(f"kurtosis linear {k_lin:.4f} +- {se_lin:.4f}, stall {k_st:.4f} +- {se_st:.4f}, stall - linear "
          f"{dk:.4f} +- {se_dk:.4f}; peak var_w linear {v_lin.max():.4e} m^2, stall {v_st.max():.4e} m^2")
    assert v_st.max() > 1.5 * v_lin.max()
    assert abs(k_st - 3.0) > 4 * se_st
    assert abs(dk) > 2 * se_dk


@pytest.mark.parametrize("method", ["onera-exact", "onera-superposed", "classical-exact"])
def test_a_linear_method_refuses_a_stall_model_by_name(case, method):
    with pytest.raises(InputError, match=r"stall.*no stall model for " + method):
        jaxblade.variance(case, method, stall=_stall(case))


def test_bad_stall_runs_are_refused_before_compiling(case):
    with pytest.raises(InputError, match=r"dt.*h_tau"):  # 1/800 s: h_tau = 0.79
        jaxblade.variance(case, "onera-mc", stall=_stall(case), dt=1.0 / 800.0, duration=0.5)
    with pytest.raises(InputError, match=r"stall\.onera"):
        jaxblade.variance(case, "onera-mc", stall=OneraStall(onera=Onera(lam=0.2), lift=_stall(case).lift), **SHORT)
    tab = StallTable(alpha=np.array([-0.3, 0.0, 0.3]), c=6.2 * np.array([-0.3, 0.0, 0.3]))  # not a0 = 5.9
    with pytest.raises(InputError, match=r"lift\.curve.*slope"):
        jaxblade.variance(case, "onera-mc", stall=OneraStall(onera=case.onera, lift=StallLoad(tab, QUOTED)), **SHORT)
    with pytest.raises(InputError, match="stall"):
        jaxblade.variance(case, "onera-mc", stall=case.onera, **SHORT)
    with pytest.raises(InputError, match=r"Rotor\.turbulence"):  # a rotor through stall: body-fixed gust only
        jaxblade.variance(replace(case, rotor=jaxblade.Rotor(speed=50.0, turbulence="rotational")), "onera-mc",
                          stall=_stall(case), **SHORT)
    # the stall section has no reversed-flow part: an innermost element inside the circle
    # r < mu_R R_tip is refused (root on the axis, 2 elements: the first midpoint at R/4)
    with pytest.raises(InputError, match=r"Rotor\.advance_ratio.*< 0\.25 for the stall model"):
        jaxblade.variance(replace(case, rotor=jaxblade.Rotor(speed=50.0, advance_ratio=0.3)), "onera-mc",
                          stall=_stall(case), **SHORT)


@pytest.mark.slow
def test_grad_of_a_monte_carlo_statistic_through_stall_is_the_central_difference(case):
    """jax.grad of the peak tip flap variance over a fixed set of 16 realizations
    (records of ``rk4_records``, statistics from the 3rd of 4 cycles) through stall
    (theta0 = 10 deg, 400 x the paper's PSD, break point 12 deg), w.r.t. a blade
    parameter (the flap stiffness EI, as a factor; the system's dof mass solved per
    step, as without a resolvent) and a stall parameter (the break point
    alpha_s, rad), against central differences of the same function. Slow (about 60 s):
    the reverse pass of a 2000-step scan of the stall system is compiled."""
    from jaxblade.aero.stall import stall_model
    from jaxblade.mc.kernel import make_plan
    from jaxblade.systems.build import onera_system
    from jaxblade.systems.onera_stall import stall_system

    c = replace(case, flow=replace(case.flow, theta0=10.0 * DEG), gust=Gust(alpha_psd=400 * case.gust.alpha_psd))
    grid = run_grid(c, DT, 0.5, half_steps=True)
    plan, run = make_plan(c, grid, seed=3, settle_time=0.25, stall=_stall(c, 12.0, 0.0))
    r = jnp.arange(16, dtype=jnp.uint32)
    first, P = run.c_settle * grid.P, grid.P

    def peak_var(ei_factor, alpha_s):
        cp = replace(c, blade=replace(c.blade, EI=c.blade.EI * ei_factor))
        st = stall_model(c.onera, StallBreakPoint(alpha_s, 0.0))
        system = stall_system(cp, st, onera_system(cp))  # the solve (the closed-form resolvent is host-side)
        w = rk4_records(replace(plan, system=system), r)[first:, 0].reshape(-1, P, r.shape[0])
        return jnp.max(jnp.var(w, axis=(0, 2)))  # m^2: the peak over the cycle of the ensemble variance

    f = jax.jit(peak_var)
    x = (1.0, 12.0 * DEG)
    g = jax.jit(jax.grad(peak_var, argnums=(0, 1)))(*x)
    # steps from a convergence study (seen: EI's central difference -1.68371e-3 at h = 1e-4,
    # -1.683034651e-3 at 1e-5, grad -1.683034660e-3; alpha_s's -8.72819e-3 at 1e-4, -8.72841e-3
    # at 1e-5, -8.728576e-3 at 1e-6, grad -8.72858e-3: the break point's kinks need the small step)
    for i, h, rel in ((0, 1e-5, 1e-6), (1, 1e-6, 1e-5)):
        xp, xm = list(x), list(x)
        xp[i] += h
        xm[i] -= h
        fd = (f(*xp) - f(*xm)) / (2 * h)
        print(f"d peak var_w / d x{i}: grad {float(g[i]):.8e}, central difference {float(fd):.8e}")
        assert abs(float(g[i])) > 0 and float(g[i]) == pytest.approx(float(fd), rel=rel), i


@pytest.mark.slow
def test_theta0_moves_the_stall_variance_and_not_the_linear_one(case):
    """The paper's Fig. 10 setting (mu = 0.2) at 400 x its PSD against a 12 deg break
    point: the stall blade's peak flap variance at theta0 = 10 deg is not the one at 0
    beyond three standard errors (seen: 8.30e-4 +- 7.5e-5 and 1.49e-3 +- 1.1e-4 m^2, 5.0
    combined errors), while the linear one moves by less than one (seen: 8.583e-4 and
    8.596e-4 +- 7.4e-5 m^2; the linear
    variance does not depend on theta0; what it moves here is the transient's mean left
    in the short record). Slow (about 2 minutes): the linear and the stall kernels, on
    the SHORT records (0.5 s at 1/3200 s, one lane batch)."""
    runs = {}
    for th in (0.0, 10.0):
        c = replace(case, flow=replace(case.flow, mu=0.2, theta0=th * DEG), gust=Gust(alpha_psd=400 * case.gust.alpha_psd))
        for name, st in (("linear", None), ("stall", _stall(c, 12.0, 0.0))):
            r = jaxblade.variance(c, "onera-mc", stall=st, **SHORT)
            i = int(np.argmax(np.asarray(r.var_w)))
            runs[name, th] = float(r.var_w[i]), float(r.stderr_var_w[i])
    for name, beyond in (("linear", False), ("stall", True)):
        (v0, s0), (v1, s1) = runs[name, 0.0], runs[name, 10.0]
        print(f"{name}: peak var_w {v0:.4e} +- {s0:.1e} at theta0 = 0, {v1:.4e} +- {s1:.1e} m^2 at 10 deg")
        se = math.hypot(s0, s1)
        assert (abs(v1 - v0) > 3 * se) if beyond else (abs(v1 - v0) < se), name


@pytest.mark.slow
def test_below_stall_the_stall_monte_carlo_is_within_its_error_of_the_exact_variance(case):
    """The linear limit against an independent model: at the paper's gust level (alpha_G
    rms 0.33 deg about theta0 = 3 deg, far below a 12 deg stall angle) the stall blade's
    Monte Carlo (RK4 at 1/3200 s, 128 realizations) is within its standard error of the
    exact periodic variance of the linear ONERA blade (``onera-exact``, harmonic balance
    and Floquet: no time stepping, no realizations), per azimuth: |z| < 4.5 everywhere
    and the cycle mean of z (correlated across azimuth) within 3 of zero, as the linear
    Monte Carlo's own check (tests/periodic/test_exact.py). Slow: the stall RK4 kernel
    over 6 s at 1/3200 s (the default settle, the linear system's Floquet transient, 4.25 s)."""
    mc = jaxblade.variance(case, "onera-mc", stall=_stall(case), dt=DT, duration=6.0, realizations=LANES, seed=7)
    assert mc.method == "onera-mc (RK4, stall)"
    n = len(mc.psi_over_pi)  # one bin a step: psi_k = 2 pi k / n, the exact method's grid
    ex = jaxblade.variance(case, "onera-exact", n_azimuth=n)
    np.testing.assert_allclose(ex.psi_over_pi, mc.psi_over_pi, rtol=0, atol=1e-12)
    for f in ("w", "phi"):
        z = (np.asarray(getattr(mc, f"var_{f}")) - np.asarray(getattr(ex, f"var_{f}"))) / np.asarray(
            getattr(mc, f"stderr_var_{f}"))
        print(f"var_{f}: z max {np.max(np.abs(z)):.2f}, cycle mean {np.mean(z):+.2f}")
        assert np.max(np.abs(z)) < 4.5 and abs(np.mean(z)) < 3.0, f


@pytest.mark.slow
def test_through_stall_a_resumed_run_and_any_chunk_give_the_same_bits(case, tmp_path):
    """The stall Monte Carlo keeps the linear one's run guarantees (tests/mc/test_kernel.py):
    256 realizations through stall (theta0 = 10 deg, 400 x the PSD, a 12 deg break point)
    in one chunk, in chunks of 128, and stopped after its first chunk then resumed from
    the checkpoint, give the same bits; a checkpoint of one stall model does not resume a
    run of another (the fingerprint holds the model). Slow: the stall kernel, three runs."""
    c = replace(case, flow=replace(case.flow, theta0=10.0 * DEG), gust=Gust(alpha_psd=400 * case.gust.alpha_psd))
    st = _stall(c, 12.0, 0.0)
    opts = dict(dt=DT, duration=0.5, settle_time=0.25, realizations=2 * LANES, seed=3, stall=st)
    whole = jaxblade.variance(c, "onera-mc", chunk=2 * LANES, **opts)
    halves = jaxblade.variance(c, "onera-mc", chunk=LANES, **opts)
    ck = str(tmp_path / "stall.ckpt")
    assert jaxblade.variance(c, "onera-mc", chunk=LANES, checkpoint=ck, stop_after_chunks=1, **opts) is None
    resumed = jaxblade.variance(c, "onera-mc", chunk=LANES, checkpoint=ck, resume=True, **opts)
    assert np.all(np.isfinite(whole.var_w)) and np.all(whole.var_w > 0)
    for f in ("var_w", "var_phi", "var_wdot", "stderr_var_w", "stderr_var_phi", "mean_w", "mean_phi"):
        assert np.array_equal(getattr(halves, f), getattr(whole, f)), f
        assert np.array_equal(getattr(resumed, f), getattr(whole, f)), f
    other = dict(opts, stall=_stall(c, 14.0, 0.0))
    with pytest.raises(InputError, match="resume"):
        jaxblade.variance(c, "onera-mc", chunk=LANES, checkpoint=ck, resume=True, **other)


def _table_of_break_point(case, alpha_s_deg=12.0, slope_post=0.0, alpha_max_deg=60.0):
    """The break-point curve as a StallTable whose points hold its kinks (+-alpha_s) and
    its ends (+-alpha_max): linear interpolation is exact on a piecewise-linear curve, so
    the two deviations differ only by rounding (and the jvp at a kink, a set of measure 0)."""
    a0, s_ = float(case.onera.a0), alpha_s_deg * DEG
    alpha = np.array([-alpha_max_deg * DEG, -s_, 0.0, s_, alpha_max_deg * DEG])
    c = np.where(np.abs(alpha) <= s_, a0 * alpha, np.sign(alpha) * (a0 * s_ + slope_post * (np.abs(alpha) - s_)))
    return StallTable(alpha=alpha, c=c)


@pytest.mark.slow
def test_a_table_of_the_break_point_curve_gives_the_break_point_blade_rate(case):
    """The blade's stall rate (StallSystem.rhs) with the break-point curve and with the
    same curve as a table agree to rounding (the interpolation error of a piecewise-
    linear curve tabled at its kinks is zero) at random states whose elements are on
    both sides of the 12 deg break point; a state whose angle leaves the table gives a
    NaN rate (no extrapolation: the Monte Carlo then ends as a non-finite run)."""
    from jaxblade.aero.stall import stall_model
    from jaxblade.systems.build import onera_system
    from jaxblade.systems.onera_stall import stall_system

    bp = stall_model(case.onera, StallBreakPoint(12.0 * DEG, 0.0))
    tb = stall_model(case.onera, _table_of_break_point(case))
    lin = onera_system(case)
    s_bp, s_tb = stall_system(case, bp, lin), stall_system(case, tb, lin)
    B, n = 64, s_bp.layout.n
    x = 0.02 * jax.random.normal(jax.random.PRNGKey(0), (B, n))
    u = jnp.linspace(-25.0, 25.0, B) * DEG  # theta0 + alpha_G across the break points
    U, Ud = 23.0 * (1.0 + 0.1 * jnp.sin(jnp.arange(B))), 10.0 * jnp.cos(jnp.arange(B))
    f_bp, f_tb = jax.jit(lambda s: s.rhs(x, u, U, Ud))(s_bp), jax.jit(lambda s: s.rhs(x, u, U, Ud))(s_tb)
    assert np.all(np.isfinite(f_bp))
    stall_part = np.asarray(f_bp[:, lin.layout.n:])
    assert np.max(np.abs(stall_part)) > 1.0  # the stall states are driven: elements beyond 12 deg
    err = np.max(np.abs(np.asarray(f_tb - f_bp))) / np.max(np.abs(np.asarray(f_bp)))
    print(f"table vs break point: largest rate difference {err:.2e} of the largest rate")
    assert err <= 1e-13
    narrow = stall_model(case.onera, _table_of_break_point(case, alpha_max_deg=20.0))
    f_out = jax.jit(lambda s: s.rhs(x, u, U, Ud))(stall_system(case, narrow, lin))
    assert not np.all(np.isfinite(f_out))  # elements at 25 deg: outside a +-20 deg table


@pytest.mark.slow
def test_through_stall_a_tabled_curve_gives_the_break_point_monte_carlo(case):
    """The blade through stall (theta0 = 10 deg, 400 x the paper's PSD, break point 12
    deg, flat beyond) with the static curve as a break point and as a table of it (the
    kinks and +-60 deg ends as points): the Monte Carlo variances agree to 1e-10
    relative (the interpolation error is zero on this curve; seen: rounding, <= 1e-13).
    The same run on a +-20 deg table, which the elements' angles leave, fails as a
    non-finite run (UnstableSystemError naming the table), never with a clamped curve.
    Slow (about 60 s on 2 cores): the stall kernel compiled for two curve types (the
    table's two runs share one program), SHORT records, one lane batch."""
    c = replace(case, flow=replace(case.flow, theta0=10.0 * DEG), gust=Gust(alpha_psd=400 * case.gust.alpha_psd))
    from jaxblade.errors import UnstableSystemError

    bp = jaxblade.variance(c, "onera-mc", stall=_stall(c, 12.0, 0.0), **SHORT)
    tb = jaxblade.variance(c, "onera-mc", stall=OneraStall(onera=c.onera, lift=StallLoad(
        _table_of_break_point(c), QUOTED)), **SHORT)
    for f in ("var_w", "var_phi", "mean_w"):
        a, b = np.asarray(getattr(bp, f)), np.asarray(getattr(tb, f))
        print(f"{f}: table vs break point {np.max(np.abs(b - a)) / np.max(np.abs(a)):.2e} relative")
        assert np.max(np.abs(b - a)) <= 1e-10 * np.max(np.abs(a)), f
    narrow = OneraStall(onera=c.onera, lift=StallLoad(_table_of_break_point(c, alpha_max_deg=20.0), QUOTED))
    with pytest.raises(UnstableSystemError, match="tabled static curve"):
        jaxblade.variance(c, "onera-mc", stall=narrow, **SHORT)


@pytest.mark.slow
def test_the_rotor_stall_systems_angles_are_the_forward_flight_elements():
    """The rotor's stall system (``rotor_stall_system``, the system of ``mc.rotor_stall``)
    on the example rotor in forward flight (mu_R = 0.2,
    cyclic pitch), three states across the 8 deg break point: its element angle is the
    linear forward-flight element's (the circulation rows of its rate are
    ``onera_circulation_rate_normal`` at w_n = U_l alpha, to rounding), and its angle rate
    is the time derivative of that angle along the system's own motion (central
    differences over RK4 steps converge on it at second order: 1.65e-4, 1.65e-6, 1.65e-8
    of it at h = 1e-5, 1e-6, 1e-7 s seen). Slow (about 40 s on 2 cores when evaluated op by
    op): the forward-flight assembly, then the rate, the angles and the RK4 step, each
    compiled once."""
    from jaxblade.aero.onera import onera_circulation_rate_normal
    from jaxblade.aero.rotor import inflow_ratio, on_rotor_flow, pitch, tip_radius
    from jaxblade.aero.stall import stall_model
    from jaxblade.casefile import read_case
    from jaxblade.integrate.rk4 import rk4_step
    from jaxblade.systems.onera_stall import rotor_stall_system

    case = read_case("examples/rotor_blade.toml")
    case = replace(case, sizes=SIZES, rotor=replace(case.rotor, advance_ratio=0.2, cyclic_cos=2 * DEG,
                                                    cyclic_sin=-3 * DEG))
    sysm = jax.jit(rotor_stall_system)(case, stall_model(case.onera, StallBreakPoint(8 * DEG, 0.0)))
    fl, NN, lay = on_rotor_flow(case).flow, SIZES.n_elements, sysm.linear.layout
    v_i = inflow_ratio(case.rotor) * case.rotor.speed * tip_radius(case)

    def stream(t):
        return fl.u0 * (1 + fl.mu * jnp.sin(fl.omega * t)), fl.u0 * fl.mu * fl.omega * jnp.cos(fl.omega * t)

    def d_of(t):
        th, thd = pitch(case.rotor, t)
        return jnp.concatenate([jnp.stack([th, thd]), -v_i * jnp.ones(NN)])

    x0 = 0.01 * jax.random.normal(jax.random.PRNGKey(1), (3, sysm.layout.n))
    ag = jnp.array([0.0, 2.0, 12.0]) * DEG

    def f(x, t):
        return sysm.rhs(x, (ag, d_of(t)), *stream(t))

    @jax.jit
    def angles(x, q, t):
        return sysm.element_angles(x[:, :lay.n], q[:, :lay.n], ag, d_of(t), *stream(t))

    step = jax.jit(lambda x, t, h: rk4_step(f, x, t, h))
    t0 = 0.013
    q = jax.jit(f)(x0, t0)
    a0, adot, U_l = angles(x0, q, t0)
    assert np.min(np.asarray(a0)) < 8 * DEG < np.max(np.asarray(a0))  # both sides of the break point
    g_ref = onera_circulation_rate_normal(case.onera, sysm.strip.b_el / sysm.v_T, U_l, a0 * U_l,
                                          x0[:, lay.phidot] @ sysm.strip.theta_mid.T, x0[:, lay.gamma])
    assert np.max(np.abs(q[:, lay.gamma] - g_ref)) <= 1e-14 * np.max(np.abs(g_ref))
    errs = []
    for h in (1e-5, 1e-6):
        ap = angles(step(x0, t0, h), q, t0 + h)[0]
        am = angles(step(x0, t0, -h), q, t0 - h)[0]
        errs.append(float(np.max(np.abs((ap - am) / (2 * h) - adot)) / np.max(np.abs(adot))))
    print(f"angle rate against central differences: {errs}")
    assert errs[0] < 1e-3 and 80 < errs[0] / errs[1] < 120, errs  # second order: x100 for h / 10


@pytest.mark.slow
def test_below_stall_the_rotor_stall_monte_carlo_is_the_linear_rotor_one():
    """The rotor in forward flight through the stall model's Monte Carlo
    (``mc.rotor_stall``: the pitch and inflow as inputs of every realization, each from
    the linear periodic mean state) with a break point no element reaches (85 deg: the
    stall states stay exactly zero) is the linear rotor Monte Carlo (the gust part of
    the exact per-step maps) on the same realizations: the example rotor
    (examples/rotor_blade.toml, smallest sizes) at mu_R = 0.2, 5 deg collective, the
    paper's gust level; seen 5.3e-6 relative (w) and 5.7e-6 (phi), the RK4 step's
    error against the exact discretization, 8e-5 standard errors. Slow (about 2 min on
    2 cores): the linear and the stall kernels over 0.32 s at 1/32000 s (h_tau <= 0.25 at
    the tip), one lane batch."""
    from jaxblade.aero.stall import stall_model
    from jaxblade.casefile import read_case

    c = read_case("examples/rotor_blade.toml")
    c = replace(c, sizes=SIZES, rotor=replace(c.rotor, advance_ratio=0.2))
    opts = dict(dt=3.125e-5, duration=0.32, settle_time=0.16, realizations=LANES, seed=5)
    lin = jaxblade.variance(c, "onera-mc", **opts)
    st = jaxblade.variance(c, "onera-mc", stall=stall_model(c.onera, StallBreakPoint(85.0 * DEG, 0.0)), **opts)
    assert st.method == "onera-mc (RK4, stall)"
    for f in ("w", "phi"):
        a, b = np.asarray(getattr(lin, f"var_{f}")), np.asarray(getattr(st, f"var_{f}"))
        se = np.asarray(getattr(lin, f"stderr_var_{f}"))
        print(f"var_{f}: stall vs linear rotor {np.max(np.abs(b - a)) / np.max(a):.2e} relative, "
              f"{np.max(np.abs(b - a) / se):.2e} standard errors")
        assert np.max(np.abs(b - a)) <= 1e-4 * np.max(a) and np.max(np.abs(b - a) / se) < 0.01, f
