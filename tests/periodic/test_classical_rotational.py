"""The classical blade in the rotationally sampled field (jaxblade.periodic.classical_rotational;
docs/model.md "The classical blade in the rotationally sampled field").

Second methods: the classical rotor system's own A(t) and B(t) (the pair's trigonometric
interpolation against them where no station meets reversed flow, the pair's tables where
one does); a direct RK4 integration from rest of one pair with the system's own
functions; in reversed flow, a plan's pairs against a periodic RK4 solution written
here (monodromy and particular solution); classical-tf against classical-exact; hover's azimuth
independence; the body-fixed classical route on the hub's samples of the same
components in the limit L >> R_tip; central finite differences for a gradient.
"""

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade as jb
from jaxblade.compiled import jitted
from jaxblade.aero.rotor import R_REF_FRACTION, tip_radius
from jaxblade.systems.build import rotor_case
from jaxblade.errors import InputError
from jaxblade.periodic.classical_rotational import (classical_rotational_curves, classical_rotational_plan,
                                                    classical_rotational_variance, meets_reversed_flow, pair_functions,
                                                    pair_tables, pair_responses)
from jaxblade.periodic.exact import classical_exact_responses
from jaxblade.periodic.rotational import field_weights
from jaxblade.periodic.steady import response_from_rest
from jaxblade.systems.classical import frequency_aero
from jaxblade.systems.build import classical_system

# the example's blade with 2 flap and 1 torsion modes (here the classical system: 6 states)
from .test_rotational import EXAMPLE, small_case



def shells(edges, n_theta=5):
    """Shells between the given wavenumber edges (rad/m), n_theta angles each."""
    e = np.asarray(edges, dtype=float)
    return dict(edges=e, kappa=0.5 * (e[1:] + e[:-1]), n_theta=np.full(e.size - 1, n_theta), kappa_max=float(e[-1]))


#: Wavenumbers whose pairs all have |omega| >= 1.5 rad/s at mu_R = 0.2 (V = 5 m/s): every
#: pair's frozen-frequency system is stable (below about 0.5 rad/s the classical
#: realization F x + (G/omega) xdot is not; docs/model.md), so from rest settles.
STABLE_SHELLS = shells([1.0, 2.0, 4.0, 7.0])


@functools.partial(jax.jit, static_argnames="direct")
def _pair_and_system(sys, om, w_s, t, *, direct):
    """A pair's A(t), B(t) (pair_functions; pair_tables, the tables the solvers read) and
    the system's own at t (one program for every case of these sizes: sys an argument)."""
    A_fn, b_fn, bi = pair_functions(sys, om, w_s, direct=direct)
    A_tab, b_tab = pair_tables(sys, om, w_s, t[None], direct=direct)
    return A_fn(t), sys.A(t, bi.C, bi.omega), b_fn(t), sys.b_field(t, bi, w_s), A_tab[0], b_tab[0]


def _tables_against_the_system(case, direct, rng):
    """The largest relative difference of a pair's A(t), B(t) (pair_functions and
    pair_tables, direct or interpolated) from the system's own at random instants, for
    frequencies of both signs and 0; and the system."""
    sys = classical_system(case)
    w_s = jnp.asarray(rng.normal(size=sys.stream.a_s.shape) + 1j * rng.normal(size=sys.stream.a_s.shape))
    worst = 0.0
    for om in (-300.0, -2.0, 0.0, 17.3, 450.0):
        for t in rng.uniform(0.0, 0.2, 3):
            A1, A2, b1, b2, A3, b3 = (np.asarray(x) for x in _pair_and_system(sys, om, w_s, jnp.asarray(t),
                                                                               direct=direct))
            worst = max(worst, np.max(np.abs(A1 - A2)) / np.max(np.abs(A2)), np.max(np.abs(b1 - b2)) / np.max(np.abs(b2)),
                        np.max(np.abs(A3 - A2)) / np.max(np.abs(A2)), np.max(np.abs(b3 - b2)) / np.max(np.abs(b2)))
    return worst, sys


@pytest.mark.slow
def test_pair_system_is_the_classical_system():
    """A(t) and B(t) of a pair equal the system's own (ClassicalSystem.A, b_field) at
    instants other than the samples, for frequencies of both signs and 0: from the
    2 TRIG_DEGREE + 1 azimuth samples where no station meets reversed flow (the hub at
    0.2 m, outside the circle r < mu_R R_tip), evaluated at each time where one does (the
    root on the axis; there the interpolation is not the system, which is why);
    C and S of a negative frequency are the conjugates, of 0 one."""
    rng = np.random.default_rng(3)
    outside = small_case(mu=0.25, hub_radius_m=0.2)
    assert not meets_reversed_flow(outside)
    worst, _ = _tables_against_the_system(outside, False, rng)
    print("trig interpolation (no reversed flow), largest relative difference", worst)
    assert worst < 1e-12
    case = small_case(mu=0.25)
    assert meets_reversed_flow(case)
    worst, sys = _tables_against_the_system(case, True, rng)
    print("evaluated at each time (reversed flow), largest relative difference", worst)
    assert worst < 1e-12
    interp, _ = _tables_against_the_system(case, False, rng)
    print("trig interpolation in reversed flow, largest relative difference", interp)
    assert interp > 1e-3
    plus, minus, zero = (frequency_aero(sys, w) for w in (40.0, -40.0, 0.0))
    np.testing.assert_allclose(np.asarray(minus.C), np.conj(np.asarray(plus.C)), rtol=1e-15)
    np.testing.assert_allclose(np.asarray(minus.S), np.conj(np.asarray(plus.S)), rtol=1e-15)
    assert np.all(np.asarray(zero.C) == 1.0) and np.all(np.asarray(zero.S) == 1.0)
    g = jax.grad(lambda w: jnp.real(jnp.sum(frequency_aero(sys, w).C)))(0.0)
    assert np.isfinite(g)  # no NaN in a derivative at omega = 0


@pytest.mark.slow
def test_plan_drops_pairs_by_input_variance_and_reports_it():
    """The kept pairs' input variance plus the dropped equals the grid's at every station
    (Neumann's identity), the dropped share is within pair_tol + harmonic_tol, and more
    tolerance keeps fewer pairs."""
    case = small_case(mu=0.1, length_scale_m=3.0)
    sh = shells(np.geomspace(0.1, 30.0, 6), n_theta=7)
    p1 = classical_rotational_plan(case, shells=sh, harmonic_tol=1e-4, pair_tol=1e-4)
    p2 = classical_rotational_plan(case, shells=sh, harmonic_tol=1e-4, pair_tol=1e-2)
    G = p1.field_weights
    kept = G[p1.comp] @ np.abs(p1.H) ** 2
    np.testing.assert_allclose(kept + p1.input_dropped, p1.field.grid_variance, rtol=1e-12)
    for p, tol in ((p1, 1e-4), (p2, 1e-2)):
        frac = np.max(p.input_dropped) / p.field.grid_variance
        print("pairs", p.n_pairs, "of", p.pairs_total, "dropped", frac)
        assert frac <= tol + 1e-4 + 1e-12
    assert p2.n_pairs < p1.n_pairs < p1.pairs_total
    assert np.all(np.diff(p1.comp) >= 0)  # component order


#: RK4 step-doubling differences of one pair's tip response (rows w, phi) in reversed
#: flow (mu_R 0.25, the root on the axis), measured against RK4 at 2560 steps a period:
#: 320 steps 8.1e-7, 5.2e-6; 640 steps 6.8e-7, 5.2e-6; 1280 steps 1.4e-7, 1.0e-6. |U_s|
#: has a kink in time where a station crosses the reversed-flow circle, so RK4 converges
#: there at a low, irregular order: step doubling is not a 1e-6 check in reversed flow,
#: the same steps are (the schemes' difference, real time from rest against the
#: periodic solve in the p-frame, 4e-9 and 1.6e-8 at 640 steps).
REVERSED_FLOW_RK4_DOUBLING = {320: (8.1e-7, 5.2e-6), 640: (6.8e-7, 5.2e-6), 1280: (1.4e-7, 1.0e-6)}
#: The grid of the single-pair checks (one pair a call: one compiled program of
#: pair_responses a `direct`, shared by the tests below).
PAIR_GRID = dict(n_azimuth=8, steps_per_azimuth=40)


@pytest.mark.slow
@pytest.mark.parametrize("hub, steps_factor", [(0.2, 2), (0.0, 1)], ids=["forward-flow", "reversed-flow"])
def test_one_pair_against_direct_integration(hub, steps_factor):
    """One pair's periodic steady state against the paper's way on the system's own A(t)
    and b_field: RK4 from rest to 1e-10. Where no station meets reversed flow (the hub
    at 0.2 m, mu_R 0.25) the pair's system is interpolated, and the direct run takes
    twice the steps; with the root on the axis (reversed flow, the system at every step
    time) the same steps (REVERSED_FLOW_RK4_DOUBLING: RK4 across |U_s|'s kinks)."""
    case = small_case(mu=0.25, hub_radius_m=hub)
    assert meets_reversed_flow(case) == (hub == 0.0)
    sys = classical_system(case)
    rng = np.random.default_rng(5)
    w = jnp.asarray(rng.normal(size=sys.stream.a_s.shape) + 1j * rng.normal(size=sys.stream.a_s.shape))
    k1, n = 3.0, 1.0  # omega = -3 V + Omega_R = 12.4 rad/s
    n_az, spa = PAIR_GRID["n_azimuth"], PAIR_GRID["steps_per_azimuth"]
    y, rho = jitted(pair_responses, **PAIR_GRID, direct=meets_reversed_flow(case))(case, jnp.array([k1]),
                                                                                   jnp.array([n]), w[None])
    V = float(case.rotor.advance_ratio) * float(case.rotor.speed) * float(tip_radius(case))
    om = -k1 * V + n * float(case.rotor.speed)
    bi = frequency_aero(sys, om)

    def direct():
        r = response_from_rest(lambda t: sys.A(t, bi.C, bi.omega), lambda t: sys.b_field(t, bi, w), om, sys.T,
                               steps_factor * n_az * spa, n_out=n_az, tol=1e-10, max_cycles=2000,
                               observe=lambda z: jnp.abs(z @ sys.outputs.T.astype(z.dtype)) ** 2)
        ts = sys.T * jnp.arange(n_az) / n_az
        return (r["p"] @ sys.outputs.T.astype(complex)) * jnp.exp(1j * om * ts)[:, None], r["settled"]

    yd, ok = jax.jit(direct)()
    assert bool(ok) and float(rho[0]) < 1.0
    for i in (0, 1):
        err = np.max(np.abs(np.asarray(yd)[:, i] - np.asarray(y)[0, :, i])) / np.max(np.abs(np.asarray(yd)[:, i]))
        print("pair vs direct, row", i, err)
        assert err < 1e-6, (i, err)


def _periodic_rk4(A_fn, b_fn, om, T, n_steps, n_out):
    """The periodic response x(t) = p(t) e^{i om t} (p T-periodic) of
    xdot = A(t) x + B(t) e^{i om t} at t_k = k T / n_out, by classical RK4 in real time
    written out here: one RK4 period of [Phi | x_p] from [I | 0] (the monodromy and the
    response from rest), x(0) = (e^{i om T} I - Phi)^{-1} x_p(T), then a second period
    from x(0). No stability needed (the periodic solution, not a settled run)."""
    h = T / n_steps
    n = A_fn(0.0).shape[0]

    def f(t, X):
        forcing = jnp.zeros((n, X.shape[1]), complex).at[:, -1].set(b_fn(t) * jnp.exp(1j * om * t))
        return A_fn(t).astype(complex) @ X + forcing

    def run(X0):
        def step(X, k):
            t = k * h
            k1 = f(t, X)
            k2 = f(t + 0.5 * h, X + 0.5 * h * k1)
            k3 = f(t + 0.5 * h, X + 0.5 * h * k2)
            k4 = f(t + h, X + h * k3)
            return X + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), X

        X, hist = jax.lax.scan(step, X0, jnp.arange(n_steps))
        return X, hist

    X, _ = run(jnp.concatenate([jnp.eye(n, dtype=complex), jnp.zeros((n, 1), complex)], axis=1))
    x0 = jnp.linalg.solve(jnp.exp(1j * om * T) * jnp.eye(n) - X[:, :n], X[:, n])
    _, hist = run(jnp.concatenate([jnp.zeros((n, n), complex), x0[:, None]], axis=1))
    return hist[:: n_steps // n_out, :, n]  # (n_out, n)


@pytest.mark.slow
def test_reversed_flow_pairs_against_a_periodic_rk4_written_here():
    """Reversed flow (mu_R 0.25, the root on the axis: the stations r < mu_R R_tip meet it
    on the retreating side): the field route's pairs (a plan's, its systems evaluated at
    every step time) against the periodic solution of the system's own A(t) and b_field
    by an RK4 written in this test (real time, monodromy and particular solution) at the
    same steps (REVERSED_FLOW_RK4_DOUBLING: why not twice); the file's tolerance (1e-6).
    The interpolated system (the plan's choice overridden) is 1e-2 off and more."""
    case = small_case(mu=0.25)
    plan = classical_rotational_plan(case, shells=STABLE_SHELLS, harmonic_tol=1e-3, pair_tol=1e-3)
    assert plan.reversed_flow and plan.n_pairs > 3
    sys = classical_system(case)
    G = np.asarray(plan.field_weights)
    # the pair of most input variance and the largest of each sign of frequency
    V = float(case.rotor.advance_ratio) * float(case.rotor.speed) * float(tip_radius(case))
    om_all = -plan.k1 * V + plan.harmonic * float(case.rotor.speed)
    big = np.argsort(-np.max(G[plan.comp, None] * np.abs(plan.H) ** 2, axis=1), kind="stable")
    pick = [int(big[0])]
    for sign in (1.0, -1.0):
        pick.append(int(next(i for i in big if sign * om_all[i] > 0 and i not in pick)))
    n_az, spa = PAIR_GRID["n_azimuth"], PAIR_GRID["steps_per_azimuth"]

    def responses(direct):  # one pair a call: the programs of test_one_pair_against_direct_integration
        ys = [jitted(pair_responses, **PAIR_GRID, direct=direct)(
            case, jnp.asarray(plan.k1[[i]]), jnp.asarray(plan.harmonic[[i]].astype(float)),
            jnp.asarray(plan.H[[i]]))[0] for i in pick]
        return np.concatenate([np.asarray(x) for x in ys])

    y = responses(plan.reversed_flow)
    y_interp = responses(False)

    @jax.jit
    def reference(om, w):
        bi = frequency_aero(sys, om)
        x = _periodic_rk4(lambda t: sys.A(t, bi.C, bi.omega), lambda t: sys.b_field(t, bi, w), om, sys.T,
                          n_az * spa, n_az)
        return x @ sys.outputs.T.astype(complex)

    for j, i in enumerate(pick):
        yd = np.asarray(reference(jnp.asarray(om_all[i]), jnp.asarray(plan.H[i])))
        for row in (0, 1):
            err = np.max(np.abs(yd[:, row] - np.asarray(y)[j, :, row])) / np.max(np.abs(yd[:, row]))
            off = np.max(np.abs(yd[:, row] - np.asarray(y_interp)[j, :, row])) / np.max(np.abs(yd[:, row]))
            print("pair", i, "omega", om_all[i], "row", row, "against the RK4 written here", err, "interpolated", off)
            assert err < 1e-6, (i, row, err)
            assert off > 1e-2, (i, row, off)


@pytest.mark.slow
def test_exact_against_time_frequency():
    """classical-tf (from rest to 1e-8) against classical-exact on a few components and
    harmonics at mu_R = 0.2, 400 steps a period: agreement at the settling tolerance.
    Over 60 s on 2 cores: with the root on the axis every pair meets reversed flow, so each
    pair's system is evaluated at every stage time, for both methods and the short run."""
    case = small_case(mu=0.2, length_scale_m=3.0)
    kw = dict(n_azimuth=8, steps_per_azimuth=50, shells=STABLE_SHELLS, harmonic_tol=1e-6, pair_tol=1e-6)
    ex = classical_rotational_variance(case, "classical-exact", **kw)
    tf = classical_rotational_variance(case, "classical-tf", **kw)
    assert tf.info["rotational"]["pairs_periodic_solution"] == 0 and tf.info["cycles_to_settle_max"] > 3
    # classical-tf plans from pair_multipliers (RK4 on A in real time, as its runs from
    # rest); the periodic pass's come from RK4 in the p-frame (A - i omega): the same
    # multipliers to the scheme's error (measured 5.1e-9)
    rho_ex, rho_tf = (r.info["rotational"]["pair_multiplier_max_modulus"] for r in (ex, tf))
    assert abs(rho_ex - rho_tf) < 1e-7, (rho_ex, rho_tf)
    assert ex.info["rotational"]["pairs"] > 100
    for k in ("var_w", "var_phi"):
        a, b = getattr(ex, k), getattr(tf, k)
        rel = np.max(np.abs(a - b)) / np.max(a)
        print("exact vs tf", k, rel)
        assert rel < 1e-6, (k, rel)
    # the cycles predicted from the slowest pair's multiplier against those run
    from jaxblade.periodic.classical_rotational import settle_cycles

    pred = float(settle_cycles([tf.info["rotational"]["pair_multiplier_max_modulus"]], 1e-8)[0])
    seen = tf.info["cycles_to_settle_max"]
    print("cycles predicted", pred, "run", seen)
    assert 0.5 * seen <= pred <= 2.0 * seen
    # a max_cycles the slowest pairs cannot settle in: those take their periodic solution
    # (no failure after the run), the rest still from rest
    few = classical_rotational_variance(case, "classical-tf", max_cycles=int(0.6 * pred), **kw)
    n_per = few.info["rotational"]["pairs_periodic_solution"]
    assert 0 < n_per < ex.info["rotational"]["pairs"] and few.info["cycles_to_settle_max"] <= int(0.6 * pred)
    np.testing.assert_allclose(few.var_w, ex.var_w, rtol=1e-6)


@pytest.mark.slow
def test_hover_variance_does_not_depend_on_azimuth():
    """Hover: A is constant and the sampled field stationary, so with more angles a shell
    than harmonics (n_theta > N) the variance is flat to rounding; forward flight is not."""
    case = small_case(mu=0.0, length_scale_m=3.0)
    sh = shells([0.5, 2.0, 6.0], n_theta=5)
    N = classical_rotational_plan(case, shells=sh, harmonic_tol=1e-4).field.n_harmonics
    plan = classical_rotational_plan(case, shells=shells([0.5, 2.0, 6.0], n_theta=2 * N + 1), harmonic_tol=1e-4,
                                     pair_tol=0.0)
    assert plan.field.n_harmonics == N and N >= 2
    v = jitted(classical_rotational_curves, plan=plan, n_azimuth=12, steps_per_azimuth=20)(case, jnp.asarray(plan.H))
    for k in ("var_w", "var_phi", "var_wdot", "var_phidot"):
        x = np.asarray(v[k])
        print("hover", k, np.ptp(x) / np.mean(x))
        assert np.ptp(x) < 1e-10 * np.mean(x), (k, np.ptp(x) / np.mean(x))
    ff = small_case(mu=0.2, length_scale_m=3.0)
    vf = jitted(classical_rotational_curves, plan=plan, n_azimuth=12, steps_per_azimuth=20)(ff, jnp.asarray(plan.H))
    assert np.ptp(np.asarray(vf["var_w"])) > 1e-2 * np.mean(np.asarray(vf["var_w"]))


@pytest.mark.slow
def test_large_length_scale_approaches_the_body_fixed_route_on_the_same_components():
    """L >> R_tip: the stations sample nearly the hub's gust, so the variance approaches
    the body-fixed classical route's driven by the same components (each at
    f_m = |k1_m| V / 2 pi with variance G_m, alpha_G = w_G / U_ref): the difference is the
    input variance rotational sampling moves off n = 0, (kappa r)^2 / 2, a factor 100 from
    L = 100 m to 1000 m (as the ONERA route's test). n_theta even: no component across the
    flight, whose hub frequency kappa cos(pi/2) V ~ 1e-19 rad/s would meet the classical
    realization's G/omega at its worst (the plan's k1 is exactly 0 there; the body-fixed
    bins take f as given)."""
    diffs = []
    for L in (100.0, 1000.0):
        case = small_case(mu=0.1, length_scale_m=L)
        e = np.concatenate([[0.0], np.geomspace(0.3 / L, 30.0 / L, 5)])
        plan = classical_rotational_plan(case, shells=shells(e, n_theta=8), harmonic_tol=1e-8, pair_tol=0.0)
        v = jitted(classical_rotational_curves, plan=plan, n_azimuth=8, steps_per_azimuth=25)(case,
                                                                                           jnp.asarray(plan.H))
        V = float(case.rotor.advance_ratio) * float(case.rotor.speed) * float(tip_radius(case))
        f = np.abs(plan.field.k1) * V / (2 * math.pi)
        y, _ = jitted(classical_exact_responses, n_azimuth=8, steps_per_azimuth=25)(case, f_hz=jnp.asarray(f))
        Gm = np.asarray(field_weights(case.rotor, plan.field))
        u_ref = R_REF_FRACTION * float(tip_radius(case)) * float(case.rotor.speed)
        bf_w = np.einsum("m,mk->k", Gm, np.abs(np.asarray(y)[:, :, 0]) ** 2) / u_ref**2
        diffs.append(np.max(np.abs(np.asarray(v["var_w"]) - bf_w) / bf_w))
    print("relative differences (L = 100, 1000 m):", diffs)
    assert 50 < diffs[0] / diffs[1] < 200 and diffs[0] < 2e-3


@pytest.mark.slow
def test_gradient_matches_central_differences():
    """d(mean var_w + var_phi, scaled) / d(sigma_w, length_scale, speed, advance_ratio) by
    jax.grad through the pairs' periodic steady states, against central differences
    (the grid geometry and H held fixed)."""
    case = small_case(mu=0.2, length_scale_m=3.0)
    plan = classical_rotational_plan(case, shells=shells([1.0, 3.0], n_theta=3), harmonic_tol=1e-2, pair_tol=1e-3)
    H = jnp.asarray(plan.H)
    x0 = np.array([case.rotor.sigma_w, case.rotor.length_scale, case.rotor.speed, case.rotor.advance_ratio])

    def f(x):
        rot = dataclasses.replace(case.rotor, sigma_w=x[0], length_scale=x[1], speed=x[2], advance_ratio=x[3])
        c = rotor_case(dataclasses.replace(case, rotor=rot))
        v = classical_rotational_curves(c, H, plan=plan, n_azimuth=4, steps_per_azimuth=50)
        return jnp.mean(v["var_w"]) * 1e6 + jnp.mean(v["var_phi"]) * 1e6

    g = np.asarray(jax.jit(jax.grad(f))(jnp.asarray(x0)))
    fj = jax.jit(f)
    for i in range(4):
        d = 1e-5 * abs(x0[i])
        e = np.zeros(4)
        e[i] = d
        fd = (float(fj(jnp.asarray(x0 + e))) - float(fj(jnp.asarray(x0 - e)))) / (2 * d)
        print("gradient", i, g[i], fd, abs(g[i] - fd) / abs(fd))
        assert abs(g[i] - fd) <= 1e-6 * max(abs(fd), 1e-3 * abs(float(fj(jnp.asarray(x0))) / x0[i])), (i, g[i], fd)
    np.testing.assert_allclose(g[0] * x0[0], 2 * float(fj(jnp.asarray(x0))), rtol=1e-10)


@pytest.mark.slow
def test_refusals_before_compile(monkeypatch):
    case = small_case()
    body = dataclasses.replace(case, rotor=dataclasses.replace(case.rotor, turbulence="body-fixed"))
    with pytest.raises(InputError, match="pair_tol"):
        jb.variance(body, "classical-exact", pair_tol=1e-3)
    with pytest.raises(InputError, match="pair_tol"):
        jb.variance(case, "classical-exact", pair_tol=0.9)
    with pytest.raises(InputError, match="n_realizations"):
        jb.variance(case, "classical-tf", n_realizations=4)
    with pytest.raises(InputError, match="integrator"):
        classical_rotational_variance(case, "classical-tf", integrator="magnus4")
    with pytest.raises(InputError, match="Classical.gust_force"):
        jb.variance(dataclasses.replace(case, classical=jb.Classical(gust_force="u2")), "classical-exact")
    monkeypatch.setenv("JAXBLADE_WORK_LIMIT", "1e6")
    with pytest.raises(InputError, match="pair_tol.*rotationally sampled field"):
        jb.variance(case, "classical-exact")


@pytest.mark.slow
def test_tf_work_refused_after_the_multipliers_before_any_run(monkeypatch):
    """classical-tf checks the work of its runs from rest with the cycles its pairs'
    multipliers predict before any pair runs from rest or takes a periodic solve."""
    import jaxblade.periodic.classical_rotational as cr

    def no_run(*a, **k):
        raise AssertionError("a pair ran before the work check")

    case = small_case(mu=0.2, length_scale_m=3.0)
    kw = dict(n_azimuth=8, steps_per_azimuth=25, shells=shells([1.0, 2.0], n_theta=3), harmonic_tol=1e-3,
              pair_tol=1e-3)
    monkeypatch.setattr(cr, "pair_responses", no_run)
    monkeypatch.setattr(cr, "settle_cycles", lambda rho, tol: np.full(np.shape(rho), 1999.0))
    # above the estimate at the default 10 cycles a pair, below the one at 1999
    monkeypatch.setenv("JAXBLADE_WORK_LIMIT", "2e9")
    with pytest.raises(InputError, match="method.*classical-exact gives the same"):
        classical_rotational_variance(case, "classical-tf", **kw)


@pytest.mark.slow
def test_variance_api_and_cli_run_the_rotational_field(capsys, tmp_path):
    """jb.variance of a rotational rotor case with a classical method is the pairs' route,
    its truncations in info; the CLI runs the same from a case file (--pair-tol),
    compared to 1e-12. The example's field (2 + 1 modes) at the coarsest options the API
    takes (pair_tol 0.5, 4 azimuth instants): the fewest pairs, the route not the physics."""
    case = small_case(mu=0.1)
    r = jb.variance(case, "classical-exact", n_azimuth=4, pair_tol=0.5)
    rot = r.info["rotational"]
    assert rot["pairs"] < rot["pairs_total"] and rot["input_dropped_fraction_max"] <= 0.5 + 1e-3
    assert len(rot["input_dropped_fraction"]) == len(rot["station_radii_m"]) == case.sizes.n_quad
    assert r.info["rotor"]["turbulence"] == "rotational" and "gust_spectrum" not in r.info
    assert np.all(r.var_w > 0) and np.all(r.var_phi > 0) and r.mean_w is not None
    with open(EXAMPLE) as f:
        text = f.read().replace("n_torsion = 2", "n_torsion = 1\nn_elements = 2").replace("n_flap = 4", "n_flap = 2")
    path = tmp_path / "small.toml"
    path.write_text(text)
    from jaxblade.cli.main import main

    capsys.readouterr()
    assert main(["variance", "--case", str(path), "--method", "classical-exact", "--azimuth-bins", "4",
                 "--pair-tol", "0.5", "--json"]) == 0
    import json

    d = json.loads(capsys.readouterr().out)
    assert d["info"]["rotational"]["pairs"] == rot["pairs"]
    np.testing.assert_allclose(d["var_w_tip_m2"], r.var_w, rtol=1e-12)
