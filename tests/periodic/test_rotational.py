"""The exact periodic variance of the forward-flight ONERA blade under the rotationally
sampled field (jaxblade.periodic.rotational; docs/model.md "Forward flight:
rotationally sampled turbulence, exact").

Second methods: a direct RK4 integration from rest of qdot = A(t) q + B_e(t) w(t) with
w from turbulence.rotational.sample_gusts (the Monte Carlo's synthesis, same phases);
hover's azimuth independence; the body-fixed route on the same field components in the
limit L >> R_tip; central finite differences for a gradient.
"""

import dataclasses
import math
import tomllib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade as jb
from jaxblade.compiled import jitted
from jaxblade.aero.rotor import R_REF_FRACTION, element_radii, tip_radius
from jaxblade.systems.build import rotor_case
from jaxblade.aero.stream import pulsating_stream
from jaxblade.casefile import parse_case, to_case
from jaxblade.errors import InputError
from jaxblade.periodic.exact import onera_exact_responses, onera_multipliers
from jaxblade.periodic.rotational import field_weights, rotational_plan, rotational_responses, rotational_variance_curves
from jaxblade.systems.onera import FF_UPWASH
from jaxblade.systems.build import onera_system
from jaxblade.turbulence.rotational import STREAM_FIELD, field_grid, sample_gusts
from jaxblade.turbulence.synthesis import realization_phases

EXAMPLE = "examples/rotor_rotational.toml"


def small_case(mu=0.2, **rotor):
    """The example's blade with 2 flap, 1 torsion modes and 2 elements (n = 8 states)."""
    with open(EXAMPLE, "rb") as f:
        data = tomllib.load(f)
    data["blade"].update(n_flap=2, n_torsion=1, n_elements=2)
    data["rotor"].update(advance_ratio=mu, **rotor)
    return rotor_case(to_case(parse_case(data, EXAMPLE, figure=False)))


def few_shells(L, n_theta=6, n_shells=4):
    """A handful of components: shells log-spaced around 1 / L (rad/m), n_theta angles each."""
    e = np.concatenate([[0.0], np.geomspace(0.3 / L, 30.0 / L, n_shells)])
    return dict(edges=e, kappa=0.5 * (e[1:] + e[:-1]), n_theta=np.full(n_shells, n_theta), kappa_max=float(e[-1]))


@pytest.mark.slow
def test_harmonic_series_equals_direct_integration_of_one_realization():
    """One realization: sum_m Re[sqrt(2 G_m) e^{i Phi_m} y_m(t)] against RK4 from rest
    (twice the steps a period) with w_j(t) from sample_gusts; the transient is let decay
    to |rho|^C < 1e-8 of its start."""
    case = small_case(mu=0.2, length_scale_m=3.0)  # L of the disk's size: the element radii matter
    rot = case.rotor
    plan = rotational_plan(case, shells=few_shells(3.0), harmonic_tol=1e-12)
    n_az, spa = 8, 40
    y, G, mult = jitted(rotational_responses, plan=plan, n_azimuth=n_az, steps_per_azimuth=spa)(case,
                                                                                               jnp.asarray(plan.H))
    rho = float(np.max(np.abs(mult)))
    C = int(math.ceil(math.log(1e-8) / math.log(rho))) + 1
    Om, T = float(rot.speed), 2 * math.pi / float(rot.speed)
    V = float(rot.advance_ratio) * Om * float(tip_radius(case))
    grid = field_grid(rot.sigma_w, rot.length_scale, rot.field_spectrum, max_separation=plan.max_separation,
                      shells=plan.shells)
    np.testing.assert_array_equal(np.asarray(grid.k1), plan.k1)
    key = jax.random.PRNGKey(7)
    ph = realization_phases(key, 0, grid.n, STREAM_FIELD)
    omega0 = -plan.k1 * V
    amp = np.sqrt(2 * np.asarray(G)) * np.exp(1j * np.asarray(ph)) * np.exp(1j * omega0 * (C - 1) * T)
    series = np.real(np.einsum("m,mki->ki", amp, np.asarray(y)))  # the last cycle's t_k

    # the direct integration: RK4, S2 steps a period, w at every half step
    S2 = 2 * n_az * spa
    h = T / S2
    tq = 0.5 * h * np.arange(2 * S2 * C + 1)
    w = np.asarray(sample_gusts(key, [0], grid, np.asarray(element_radii(case)), tq, Om, V))[0]
    system = onera_system(case)
    NN = case.sizes.n_elements
    U, Ud = pulsating_stream(case.flow, jnp.asarray(tq[: 2 * S2 + 1]))
    # one solve a time (AB_inputs): AB beside input_matrix made two batched solves in one program, which
    # XLA may run side by side, and they once deadlocked its 2-thread CPU pool here (a CI run hung at 900 s)
    def tables(u, ud):
        A_, _, E = system.AB_inputs(u, ud)
        return A_, E[:, FF_UPWASH: FF_UPWASH + NN]

    A, Be = jax.jit(jax.vmap(tables))(U, Ud)

    def run(A, Be, wq):  # the arrays as arguments (not constants folded into the program)
        def step(q, k):
            i = 2 * (k % S2)
            f = lambda j, x: A[i + j] @ x + Be[i + j] @ wq[2 * k + j]  # noqa: E731
            k1 = f(0, q)
            k2 = f(1, q + 0.5 * h * k1)
            k3 = f(1, q + 0.5 * h * k2)
            k4 = f(2, q + h * k3)
            return q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), q

        return jax.lax.scan(step, jnp.zeros(system.layout.n), jnp.arange(S2 * C))[1]

    qs = jax.jit(run)(A, Be, jnp.asarray(w))
    last = np.asarray(qs[(C - 1) * S2::S2 // n_az]) @ np.asarray(system.outputs).T  # (n_az, 4)
    for i in (0, 1):  # w_tip, phi_tip
        scale = np.max(np.abs(series[:, i]))
        print("direct vs series, row", i, np.max(np.abs(last[:, i] - series[:, i])) / scale, "cycles", C)
        assert np.max(np.abs(last[:, i] - series[:, i])) < 1e-5 * scale, (i, last[:, i], series[:, i])
    assert plan.n_harmonics >= 3  # the elements see the field's harmonics, not the hub's gust


@pytest.mark.slow
def test_step_doubling_and_floquet_multipliers():
    """The curves at 320 and 640 steps a period agree to RK4's accuracy, and the
    multipliers are the body-fixed route's (one homogeneous system)."""
    case = small_case(mu=0.2, length_scale_m=3.0)
    plan = rotational_plan(case, shells=few_shells(3.0), harmonic_tol=1e-6)
    H = jnp.asarray(plan.H)
    v1 = jitted(rotational_variance_curves, plan=plan, n_azimuth=8, steps_per_azimuth=40)(case, H)
    v2 = jitted(rotational_variance_curves, plan=plan, n_azimuth=8, steps_per_azimuth=80)(case, H)
    for k in ("var_w", "var_phi"):
        rel = np.max(np.abs(v1[k] - v2[k]) / v2[k])
        print("step doubling", k, rel)
        assert rel < 1e-5, (k, rel)
    m = np.asarray(jitted(onera_multipliers, n_steps=640)(case))
    np.testing.assert_allclose(np.sort(np.abs(np.asarray(v2["multipliers"]))), np.sort(np.abs(m)), rtol=1e-10)


@pytest.mark.slow
def test_hover_variance_does_not_depend_on_azimuth():
    """Hover: A is constant and the sampled field stationary, so the variance is flat in
    azimuth; with more angles a shell than harmonics (n_theta > N) the angular sums of
    the grid are exact and it is flat to rounding."""
    case = small_case(mu=0.0, length_scale_m=3.0)
    plan = rotational_plan(case, shells=few_shells(3.0, n_theta=4), harmonic_tol=1e-4)
    N = plan.n_harmonics
    plan = rotational_plan(case, shells=few_shells(3.0, n_theta=N + 1), harmonic_tol=1e-4)
    assert plan.n_harmonics == N and N >= 2
    v = jitted(rotational_variance_curves, plan=plan, n_azimuth=12, steps_per_azimuth=30)(case, jnp.asarray(plan.H))
    for k in ("var_w", "var_phi", "var_wdot", "var_phidot"):
        x = np.asarray(v[k])
        print("hover", k, np.ptp(x) / np.mean(x))
        assert np.ptp(x) < 1e-11 * np.mean(x), (k, np.ptp(x) / np.mean(x))
    # forward flight on the same grid: the azimuth does matter
    ff = small_case(mu=0.2, length_scale_m=3.0)
    vf = jitted(rotational_variance_curves, plan=plan, n_azimuth=12, steps_per_azimuth=30)(ff, jnp.asarray(plan.H))
    assert np.ptp(np.asarray(vf["var_w"])) > 1e-2 * np.mean(np.asarray(vf["var_w"]))


#: The gradient tests' grid (one compiled jax.grad, one held-table jax.grad and one
#: forward program, shared by both through the `gradients` fixture).
GRAD_GRID = dict(n_azimuth=4, steps_per_azimuth=80)


@pytest.fixture(scope="module")
def gradients():
    """jax.grad of f = mean var_w + var_phi (scaled) in x = (sigma_w, length_scale, speed,
    advance_ratio, Rotor.hub_radius, Blade.R) at mu_R 0.2, L 3 m, hub 0.2 m, with the
    table's radial derivative (plan.dH) and holding the table (dH = None); f itself
    (compiled once) for the central differences, and the plan of a case."""
    case = small_case(mu=0.2, length_scale_m=3.0, hub_radius_m=0.2)
    shells = few_shells(3.0)

    def plan_at(c):
        return rotational_plan(c, shells=shells, harmonic_tol=1e-4)

    def with_x(x):
        rot = dataclasses.replace(case.rotor, sigma_w=x[0], length_scale=x[1], speed=x[2], advance_ratio=x[3],
                                  hub_radius=x[4])
        return rotor_case(dataclasses.replace(case, rotor=rot, blade=dataclasses.replace(case.blade, R=x[5])))

    plan = plan_at(case)

    def f(x, H, dH):
        v = rotational_variance_curves(with_x(x), H, dH, plan=plan, **GRAD_GRID)
        return jnp.mean(v["var_w"]) * 1e6 + jnp.mean(v["var_phi"]) * 1e6

    x0 = np.array([case.rotor.sigma_w, case.rotor.length_scale, case.rotor.speed, case.rotor.advance_ratio,
                   float(case.rotor.hub_radius), float(case.blade.R)])
    H, dH = jnp.asarray(plan.H), jnp.asarray(plan.dH)
    g = np.asarray(jax.jit(jax.grad(f))(jnp.asarray(x0), H, dH))
    g_held = np.asarray(jax.jit(jax.grad(lambda x: f(x, H, None)))(jnp.asarray(x0)))
    return dict(x0=x0, g=g, g_held=g_held, f=jax.jit(f), H=H, plan=plan, plan_at=plan_at, with_x=with_x)


@pytest.mark.slow
def test_gradient_matches_central_differences(gradients):
    """d(mean var_w + var_phi scaled) / d(sigma_w, length_scale, speed, advance_ratio) by
    jax.grad against central differences (the grid geometry and H held fixed)."""
    x0, g, fj, H = gradients["x0"], gradients["g"], gradients["f"], gradients["H"]
    f0 = float(fj(jnp.asarray(x0), H, None))
    for i in range(4):
        d = 1e-5 * abs(x0[i])
        e = np.zeros(x0.size)
        e[i] = d
        fd = (float(fj(jnp.asarray(x0 + e), H, None)) - float(fj(jnp.asarray(x0 - e), H, None))) / (2 * d)
        print("gradient", i, g[i], fd, abs(g[i] - fd) / abs(fd))
        assert abs(g[i] - fd) <= 1e-6 * max(abs(fd), 1e-3 * abs(f0 / x0[i])), (i, g[i], fd)
    assert g[0] > 0  # the variance grows with sigma_w (as sigma_w^2)
    np.testing.assert_allclose(g[0] * x0[0], 2 * f0, rtol=1e-10)


@pytest.mark.slow
def test_gradient_in_the_radii_moves_the_field_sampling(gradients):
    """d/d(Rotor.hub_radius, Blade.R) with the table's radial derivative (plan.dH) against
    central differences that rebuild the Bessel table at the moved radii (the shells and
    the harmonic order the same); holding the table (dH = None) misses the field's part."""
    x0, g, g_held, fj, plan = (gradients[k] for k in ("x0", "g", "g_held", "f", "plan"))
    for i in (4, 5):
        e = np.zeros(x0.size)
        e[i] = 1e-5 * x0[i]
        vals = []
        for xs in (x0 + e, x0 - e):
            p = gradients["plan_at"](gradients["with_x"](xs))
            assert p.n_harmonics == plan.n_harmonics
            vals.append(float(fj(jnp.asarray(xs), jnp.asarray(p.H), None)))
        fd = (vals[0] - vals[1]) / (2 * e[i])
        print("radius gradient", i, g[i], fd, g_held[i])
        assert abs(g[i] - fd) <= 1e-6 * abs(fd), (i, g[i], fd)
        assert abs(g_held[i] - fd) > 1e-3 * abs(fd)  # the field's part is not small


def test_methods_that_do_not_take_the_field_refuse_it():
    case = small_case()
    with pytest.raises(InputError, match="discrete_dt"):
        jb.variance(case, "onera-exact", discrete_dt=1 / 800)
    with pytest.raises(InputError, match="integrator"):
        jb.variance(case, "onera-exact", integrator="magnus4")


@pytest.mark.slow
def test_sizes_beyond_the_limits_are_refused_before_compile(monkeypatch):
    """The resource estimate (limits.rotational_exact_estimate) refuses before any compile,
    naming the size furthest above its typical value; the sensitivities' reverse mode is
    estimated at about three times the work and with every step stored."""
    from jaxblade import limits

    case = small_case(mu=0.1)
    monkeypatch.setenv("JAXBLADE_WORK_LIMIT", "1e8")
    # n_azimuth 200: the Floquet check's 200 steps a period (n_azimuth x ceil(200 / n_azimuth)) as
    # the default's below, one compiled program of onera_multipliers for both
    with pytest.raises(InputError, match="n_azimuth = 200.*rotationally sampled exact variance"):
        jb.variance(case, "onera-exact", n_azimuth=200)
    monkeypatch.setattr(limits, "MEMORY_FRACTION", 1e-9)  # now the table's own check, before it is built
    with pytest.raises(InputError, match="Rotor.length_scale = 30.0.*field harmonic table.*fits in memory"):
        jb.variance(case, "onera-exact")
    fwd = limits.rotational_exact_estimate(1232, 31, 4, 16, 800, 100, 64)
    rev = limits.rotational_exact_estimate(1232, 31, 4, 16, 800, 100, 64, reverse=True)
    assert rev["work"] == 3 * fwd["work"] and rev["memory_bytes"] - fwd["memory_bytes"] == 16 * 1232 * 1601 * 68


@pytest.mark.slow
def test_variance_api_and_cli_run_the_rotational_field(capsys, tmp_path):
    """jb.variance of a rotational rotor case (the small blade) is the rotational route,
    with its truncations in info; the CLI runs the same from a case file's [rotor]."""
    case = small_case(mu=0.1)
    r = jb.variance(case, "onera-exact", n_azimuth=10)
    rot = r.info["rotational"]
    assert rot["components"] > 100 and rot["harmonic_dropped_fraction_max"] <= 1e-3
    assert abs(rot["field_dropped_fraction"] - 0.005) < 1e-9  # the grid's tail_tol
    assert r.info["rotor"]["turbulence"] == "rotational" and "gust_spectrum" not in r.info
    assert np.all(r.var_w > 0) and np.all(r.var_phi > 0) and r.mean_w is not None
    with open(EXAMPLE) as f:
        text = f.read().replace("n_torsion = 2", "n_torsion = 1\nn_elements = 2").replace(
            "n_flap = 4", "n_flap = 2").replace("advance_ratio = 0.1", "advance_ratio = 0.1")
    path = tmp_path / "small.toml"
    path.write_text(text)
    from jaxblade.cli.main import main

    capsys.readouterr()
    assert main(["variance", "--case", str(path), "--method", "onera-exact", "--azimuth-bins", "10", "--json"]) == 0
    import json

    d = json.loads(capsys.readouterr().out)
    assert d["info"]["rotational"]["components"] == rot["components"]
    np.testing.assert_allclose(d["var_w_tip_m2"], r.var_w, rtol=1e-12)


@pytest.mark.slow
def test_large_length_scale_approaches_the_body_fixed_route_on_the_same_components():
    """L >> R_tip: the elements sample nearly the hub's gust w(-V t, 0), so the rotational
    variance approaches the body-fixed route's driven by the same components (each at
    f_m = |k1_m| V / 2 pi with variance G_m, alpha_G = w_G / U_ref). The difference is the
    rotational sampling's move of input variance from n = 0 to the 1/rev harmonics,
    1 - J_0^2(kappa r) ~ (kappa r)^2 / 2 for components with kappa r << 1 (these shells
    end at 30 / L): it falls as (R / L)^2, a factor 100 from L = 100 m to 1000 m (measured:
    5.0e-4 and 5.0e-6 of the flap variance). (With the full grid's tail, up to
    kappa ~ 1 / R, the von Karman structure function's (R / L)^(2/3) would take over.)"""
    diffs = []
    for L in (100.0, 1000.0):
        case = small_case(mu=0.1, length_scale_m=L)
        plan = rotational_plan(case, shells=few_shells(L, n_theta=8, n_shells=6), harmonic_tol=1e-8)
        v = jitted(rotational_variance_curves, plan=plan, n_azimuth=8, steps_per_azimuth=40)(case,
                                                                                         jnp.asarray(plan.H))
        V = float(case.rotor.advance_ratio) * float(case.rotor.speed) * float(tip_radius(case))
        f = np.abs(plan.k1) * V / (2 * math.pi)
        y, _ = jitted(onera_exact_responses, n_azimuth=8, steps_per_azimuth=40)(case, f_hz=jnp.asarray(f))
        Gm = np.asarray(field_weights(case.rotor, plan))
        u_ref = R_REF_FRACTION * float(tip_radius(case)) * float(case.rotor.speed)
        bf_w = np.einsum("m,mk->k", Gm, np.abs(np.asarray(y)[:, :, 0]) ** 2) / u_ref**2
        rel = np.max(np.abs(np.asarray(v["var_w"]) - bf_w) / bf_w)
        diffs.append(rel)
    print("relative differences (L = 100, 1000 m):", diffs)
    assert 50 < diffs[0] / diffs[1] < 200 and diffs[0] < 2e-3
