"""The public API (jaxblade/api.py): the default case and its overrides, the one
registry of variance methods and their options, differentiation through ``variance``
(against central finite differences), VarianceResult as a pytree, no recompilation on
a second call with new values of the same shapes, and the README's example.

Small sizes (2 flap + 1 torsion modes, 2 ONERA elements, 2 gust bins, 8 azimuth
points) keep each compile short; the physics of each method is tested in its own
module's tests.
"""

import dataclasses
import math
import re
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade
from jaxblade import api
from jaxblade.errors import InputError
from jaxblade.params import Case, Flow, Gust, Onera, Sizes, raw_blade
from jaxblade.periodic import exact
from jaxblade.results import VarianceResult
from jaxblade.structure import default_blade

from .compiles import assert_no_recompile, compiles

SMALL = dict(n_flap=2, n_torsion=1, n_elements=2, n_bins=2)
N_AZ = 8
#: a time-domain run as short as its transient allows: 2 cycles of statistics after 2 cycles
MC = dict(realizations=2, duration=0.5, settle_time=0.25)


@pytest.fixture(scope="module")
def case():
    return api.default_case(**SMALL)


def with_flow(case, **kw):
    return dataclasses.replace(case, flow=dataclasses.replace(case.flow, **kw))


# ------------------------------------------------------------ compilations



def test_the_counter_sees_a_compilation():
    with compiles() as n:
        jax.jit(lambda x: x * 3.0 + 1.0)(jnp.arange(7.0))
    assert n() >= 1


# ------------------------------------------------------------ default_case


def test_default_case_is_the_papers_case_on_the_calibrated_blade():
    c = api.default_case()
    assert c == Case(blade=default_blade(), flow=Flow(), onera=Onera(), gust=Gust(), sizes=Sizes())
    assert (c.flow.u0, c.flow.mu, c.gust.n_bins, c.sizes.n_flap) == (23.0, 0.1, 40, 3)
    assert jaxblade.default_case is api.default_case and jaxblade.variance is api.variance


def test_default_case_overrides_by_field_name():
    c = api.default_case(u0=30.0, mu=0.2, lam=0.3, n_bins=20, n_flap=4, alpha_psd=1e-6)
    assert (c.flow.u0, c.flow.mu, c.onera.lam, c.gust.n_bins, c.sizes.n_flap, c.gust.alpha_psd) == (
        30.0, 0.2, 0.3, 20, 4, 1e-6)
    # the blade is calibrated for the sizes asked for
    assert c.blade == default_blade(sizes=c.sizes)
    assert api.default_case(raw=True).blade == raw_blade()
    aft = api.default_case(centroid="aft").blade
    assert aft.e == -default_blade().e and aft.EI == default_blade().EI


@pytest.mark.parametrize("kw,name", [(dict(speed=23.0), "speed"), (dict(EI=7.0), "EI"), (dict(mu=1.5), "Flow.mu"),
                                     (dict(n_flap=0), "Sizes.n_flap"), (dict(centroid="left"), "centroid"),
                                     (dict(raw="yes"), "raw"), (dict(u0="fast"), "Flow.u0")])
def test_default_case_bad_input_names_it(kw, name):
    with pytest.raises(InputError) as e:
        api.default_case(**kw)
    assert e.value.name == name


def test_a_case_needs_a_blade_and_says_how_to_get_one():
    with pytest.raises(InputError, match="default_case") as e:
        Case(blade=None)
    assert e.value.name == "Case.blade"


# ------------------------------------------------------------ the registry and its options


def test_one_registry_of_every_method():
    assert set(api.METHODS) == {"classical-tf", "classical-exact", "onera-exact", "onera-mc", "onera-superposed"}
    assert jaxblade.METHODS is api.METHODS


@pytest.mark.parametrize("method,opts,name,text", [
    ("onera-mc", dict(discrete_dt=1 / 800), "discrete_dt", "onera-exact"),
    ("classical-exact", dict(realizations=4), "realizations", "onera-mc"),
    ("onera-superposed", dict(chunk=128), "chunk", "onera-mc"),
    ("classical-tf", dict(integrator="rk4"), "integrator", "classical-exact"),
    ("onera-exact", dict(n_azimut=8), "n_azimut", "n_azimuth"),
    ("onera-exact", dict(n_azimuth=2), "n_azimuth", "an integer"),
    ("onera-exact", dict(integrator="euler"), "integrator", "'rk4'"),
    ("onera-mc", dict(dt=-1.0), "dt", "> 0"),
    ("onera-mc", dict(seed=-1), "seed", "2147483647"),
    ("onera-mc", dict(single_record=1), "single_record", "True or False"),
    ("onera-mc", dict(progress="bar"), "progress", "function"),
    ("classical-tf", dict(tol=2.0), "tol", "(0, 1)"),
    ("magic", {}, "method", "onera-superposed"),
])
def test_an_option_that_does_not_apply_is_an_input_error(case, method, opts, name, text):
    with compiles() as n, pytest.raises(InputError) as e:
        api.variance(case, method, **opts)
    assert e.value.name == name and text in str(e.value)
    assert n() == 0  # refused before anything is compiled


def test_the_monte_carlo_refuses_a_traced_case(case):
    with pytest.raises(InputError, match="concrete values"):
        jax.grad(lambda u0: api.variance(with_flow(case, u0=u0), "onera-mc", **MC).var_w.sum())(23.0)


# ------------------------------------------------------------ the concrete path, compiled once


@pytest.mark.slow
def test_classical_exact_is_the_entry_point_and_compiles_once(case):
    from jaxblade.periodic.exact import classical_exact_variance

    run = lambda c: api.variance(c, "classical-exact", n_azimuth=N_AZ)  # noqa: E731
    r = assert_no_recompile(run, with_flow(case, u0=21.0), case)
    d = classical_exact_variance(case, n_azimuth=N_AZ)
    for f in ("psi_over_pi", "var_w", "var_phi", "var_wdot", "mean_w"):
        assert np.array_equal(getattr(r, f), getattr(d, f)), f
    assert r.method == "classical-exact" and r.var_w.shape == (N_AZ,)


@pytest.mark.slow
def test_onera_exact_is_the_entry_point_and_compiles_once(case):
    from jaxblade.periodic.exact import onera_exact_variance

    run = lambda c: api.variance(c, "onera-exact", n_azimuth=N_AZ)  # noqa: E731
    r = assert_no_recompile(run, with_flow(case, mu=0.2), case)
    assert np.array_equal(r.var_w, onera_exact_variance(case, n_azimuth=N_AZ).var_w)


@pytest.mark.slow
def test_classical_tf_compiles_once(case):
    r = assert_no_recompile(lambda c: api.variance(c, "classical-tf", n_azimuth=N_AZ), with_flow(case, u0=21.0), case)
    exact = api.variance(case, "classical-exact", n_azimuth=N_AZ)
    np.testing.assert_allclose(r.var_w, exact.var_w, rtol=1e-6)  # the same model, settled from rest


@pytest.mark.slow
def test_onera_mc_compiles_once(case):
    from jaxblade.mc.driver import onera_mc_variance

    r = assert_no_recompile(lambda c: api.variance(c, "onera-mc", **MC), with_flow(case, u0=21.0), case)
    assert np.array_equal(r.var_w, onera_mc_variance(case, **MC).var_w)


@pytest.mark.slow
def test_onera_superposed_compiles_once_and_matches_the_monte_carlo(case):
    r = assert_no_recompile(lambda c: api.variance(c, "onera-superposed", **MC), with_flow(case, u0=21.0), case)
    mc = api.variance(case, "onera-mc", **MC)
    np.testing.assert_allclose(r.var_w, mc.var_w, rtol=1e-9)


# ------------------------------------------------------------ differentiation


def _fd(f, x, h):
    return (f(x + h) - f(x - h)) / (2 * h)


@pytest.mark.slow
def test_grad_through_classical_exact_matches_finite_differences(case):
    f = lambda u0: api.variance(with_flow(case, u0=u0), "classical-exact", n_azimuth=N_AZ).var_w  # noqa: E731
    k = int(np.argmax(np.asarray(f(23.0))))
    g = jax.grad(lambda u0: f(u0)[k])(23.0)
    assert float(g) == pytest.approx(float(_fd(f, 23.0, 1e-2)[k]), rel=1e-6)


@pytest.mark.slow
def test_a_traced_result_is_a_variance_result_of_jax_arrays(case):
    r = jax.jit(lambda c: api.variance(c, "classical-exact", n_azimuth=N_AZ))(case)
    assert isinstance(r, VarianceResult) and isinstance(r.var_w, jax.Array)
    assert r.method == "classical-exact" and r.info["traced"] is True
    concrete = api.variance(case, "classical-exact", n_azimuth=N_AZ)
    for f in ("psi_over_pi", "var_w", "var_phi", "var_wdot", "var_phidot", "cov_w_wdot", "cov_phi_phidot",
              "mean_w", "mean_phi"):
        np.testing.assert_allclose(np.asarray(getattr(r, f)), getattr(concrete, f), rtol=1e-12, atol=1e-300,
                                   err_msg=f)


#: lam = 20: the ONERA lag (h omega > 0.5 at 8 substeps of 1/800 s) makes the concrete path
#: choose 32 Magnus substeps (periodic.exact.discrete_substeps, host side)
STIFF_LAM, STIFF_SUBSTEPS = 20.0, 32


def _discrete_var_w(case, seen):
    def f(u0):
        r = api.variance(with_flow(case, u0=u0), "onera-exact", discrete_dt=1 / 800)
        seen.append(r.info["integrator"])
        return r.var_w
    return f


def test_the_traced_discrete_path_refuses_under_jit(case):
    """Under jit the substep count (static) cannot be chosen from the model's values:
    discrete_dt is refused by name before anything compiles, not run at a fixed 8."""
    stiff = dataclasses.replace(case, onera=Onera(lam=STIFF_LAM))
    with pytest.raises(InputError, match="discrete_dt = 0.00125 is not allowed; expected None when the blade"):
        jax.jit(_discrete_var_w(stiff, []))(23.0)


@pytest.mark.slow
def test_the_traced_discrete_path_takes_the_concrete_substeps(case):
    """The traced discrete path (forward mode over u0) takes the concrete path's count,
    not a fixed 8. Slow: one forward-mode compile of the 32-substep maps and the periodic
    solve (84 s on the loaded 2-core machine, 2026-12-24); a smaller lam keeps 8 and
    shows nothing."""
    stiff = dataclasses.replace(case, onera=Onera(lam=STIFF_LAM))
    assert exact.discrete_substeps(stiff, 1 / 800, 100)[0] == STIFF_SUBSTEPS  # P = T/dt = 100
    seen = []
    jax.jvp(_discrete_var_w(stiff, seen), (23.0,), (1.0,))
    assert seen == [f"discrete maps, dt = 0.00125 s, {STIFF_SUBSTEPS} Magnus substeps"]


#: (method, options) of the forward-mode checks; the second's Jacobian is the reverse-mode check's reference too
JACFWD_RUNS = [("classical-exact", dict(n_azimuth=N_AZ)), ("onera-exact", dict(n_azimuth=N_AZ)),
               ("onera-exact", dict(discrete_dt=1 / 800)), ("classical-tf", dict(n_azimuth=N_AZ))]


def _jacfwd_params(case):
    return dict(u0=23.0, lam=0.15, EI=float(case.blade.EI))


def _jacfwd_var_w(case, method, opts):
    def build(p):
        return dataclasses.replace(case, flow=dataclasses.replace(case.flow, u0=p["u0"]), onera=Onera(lam=p["lam"]),
                                   blade=dataclasses.replace(case.blade, EI=p["EI"]))

    return lambda p: api.variance(build(p), method, **opts).var_w


@pytest.fixture(scope="module")
def jacfwd_of():
    """run index -> d var_w / d(u0, lam, blade.EI) by forward mode, each computed once
    (one compile) for the module."""
    done = {}

    def of(case, i):
        if i not in done:
            method, opts = JACFWD_RUNS[i]
            done[i] = jax.jacfwd(_jacfwd_var_w(case, method, opts))(_jacfwd_params(case))
        return done[i]
    return of


@pytest.mark.slow
@pytest.mark.parametrize("i", range(len(JACFWD_RUNS)), ids=[m for m, _ in JACFWD_RUNS])
def test_jacfwd_matches_finite_differences(case, jacfwd_of, i):
    """d var_w / d(u0, lam, blade.EI) by forward mode (one compile) against central
    differences (step 1e-3 relative: the discrete method's periodic solve rounds at
    1e-10). flow.omega stays concrete: the discrete method's steps per cycle need it."""
    f = _jacfwd_var_w(case, *JACFWD_RUNS[i])
    p0 = _jacfwd_params(case)
    jac = jacfwd_of(case, i)
    for name, x0 in p0.items():
        d = np.asarray(jac[name])
        fd = _fd(lambda x: np.asarray(f(dict(p0, **{name: x}))), x0, 1e-3 * x0)  # noqa: B023
        np.testing.assert_allclose(d, fd, rtol=1e-5, atol=1e-6 * np.max(np.abs(d)), err_msg=name)


@pytest.mark.slow
def test_grad_through_onera_exact_equals_jacfwd(case, jacfwd_of):
    """Reverse mode through onera-exact (a Case of cotangents) against forward mode (the
    forward-mode check's Jacobian of onera-exact at N_AZ, computed once for both). At
    the module's smallest sizes; its time is the compile of the periodic solve's reverse
    derivative (the heaviest of this file: 191 s with a second compile of its own in a
    CI-like run on a loaded 2-core machine, 2026-12-23)."""
    f = lambda c: api.variance(c, "onera-exact", n_azimuth=N_AZ).var_w  # noqa: E731
    k = int(np.argmax(np.asarray(api.variance(case, "onera-exact", n_azimuth=N_AZ).var_w)))
    g = jax.grad(lambda c: f(c)[k])(case)
    assert isinstance(g, Case)
    assert JACFWD_RUNS[1] == ("onera-exact", dict(n_azimuth=N_AZ))
    jf = jacfwd_of(case, 1)["u0"]
    assert float(g.flow.u0) == pytest.approx(float(jf[k]), rel=1e-9)


# ------------------------------------------------------------ VarianceResult as a pytree


def test_variance_result_is_a_pytree_with_hashable_static_info():
    r = VarianceResult(method="x", psi_over_pi=np.arange(3.0), var_w=np.ones(3), var_phi=np.ones(3),
                       info=dict(n_bins=2, cov=[1.0, 2.0], nested={"a": np.float64(1.0)}))
    leaves, tree = jax.tree_util.tree_flatten(r)
    assert len(leaves) == 3  # the Nones are empty subtrees
    hash(tree)
    back = jax.tree_util.tree_unflatten(tree, leaves)
    assert back.method == "x" and back.info == r.info and np.array_equal(back.var_w, r.var_w)
    doubled = jax.tree.map(lambda a: 2 * a, r)
    assert np.array_equal(doubled.var_w, 2 * r.var_w) and doubled.info is r.info
    # the same static data gives the same treedef (jit's cache key)
    same = jax.tree_util.tree_structure(dataclasses.replace(r, info=dict(r.info)))
    assert same == tree


# ------------------------------------------------------------ the other API functions


@pytest.mark.slow
def test_modes_are_the_calibrated_frequencies_and_compile_once():
    m = assert_no_recompile(api.modes, api.default_case(raw=True), api.default_case())
    assert m.frequencies_hz[:2] == pytest.approx([10.0, 17.8], rel=1e-9)
    assert m.labels[:2] == ["flap 1", "torsion 1"] and m.vectors.shape == (5, 5)


def test_modes_refuse_a_buckled_blade():
    c = api.default_case()
    soft = dataclasses.replace(c, blade=dataclasses.replace(c.blade, EI=1e-4))
    with pytest.raises(InputError, match="buckle"):
        api.modes(soft)


@pytest.mark.slow
def test_lift_compiles_once_and_names_bad_input():
    r = assert_no_recompile(lambda mu: api.lift(model="classical", mu=mu), 0.1, 0.2)
    assert r.model == "classical" and r.ratio.shape == r.t.shape and r.settle is None
    assert r.k_omega == pytest.approx(2 * math.pi * 5.0 * 0.0398780 / 20.0, rel=1e-4)
    for kw, name in ((dict(theta0=0.0), "theta0"), (dict(u0=-1.0), "u0"), (dict(model="x"), "model"),
                     (dict(n_steps=2), "n_steps"), (dict(omega=30.0, k_omega=0.1), "k_omega")):
        with pytest.raises(InputError) as e:
            api.lift(**kw)
        assert e.value.name == name


@pytest.mark.slow
def test_onera_lift_compiles_once():
    r = assert_no_recompile(lambda mu: api.lift(mu=mu, k_omega=0.3), 0.1, 0.2)
    assert r.settle["cycle_change"] < 1e-10 and abs(r.stats["mean"] - 1) < 0.2


@pytest.mark.slow
def test_flutter_compiles_once(case):
    run = lambda c: api.flutter(c, "onera", u_min=5.0, u_max=60.0, n_grid=8)  # noqa: E731
    r = assert_no_recompile(run, dataclasses.replace(case, onera=Onera(lam=0.2)), case)
    assert r.model == "onera"


@pytest.mark.slow
def test_fit_onera_compiles_once():
    run = lambda lam: api.fit_onera("theodorsen", start=Onera(lam=lam), max_iter=3, n_k=8)  # noqa: E731
    r = assert_no_recompile(run, 0.2, 0.25)
    assert r.target == "theodorsen" and set(r.values) == {"lam"}


def test_fit_onera_refuses_an_option_of_no_target():
    with pytest.raises(InputError) as e:
        api.fit_onera("lift", k_points=4)
    assert e.value.name == "k_points"


# sensitivity: tests/analysis/test_sensitivity.py (a second case of the same sizes compiles nothing)


def test_default_case_compiles_nothing_the_second_time():
    assert_no_recompile(lambda u0: api.default_case(u0=u0, **SMALL), 21.0, 22.0)


# ------------------------------------------------------------ the README's example


@pytest.mark.slow
def test_the_readme_example_runs(capsys):
    """The README's example as written (the paper's blade, 8 bins, 32 Monte Carlo
    realizations and a gradient through onera-exact): its sizes are the README's, not the
    test's (290 s in a CI-like run on a loaded 2-core machine, 2026-12-23)."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert len(blocks) == 1 and 5 <= len(blocks[0].strip().splitlines()) <= 14
    exec(compile(blocks[0], "README.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("[10.") and "17.8" in out[0]
    exact, mc = (float(x) for x in re.findall(r"(\d\.\d+) in", out[1]))
    assert mc == pytest.approx(exact, rel=0.25)  # 32 realizations of 4 s
    assert float(out[2]) > 0  # the peak flap variance grows with the speed


@pytest.mark.slow
def test_default_case_under_jit_is_the_concrete_case():
    """default_case(u0=...) under jax.jit: the blade's calibration (a constant of the
    sizes, host-side Newton) is computed outside the trace, the same bits as outside
    jit, never a tracer conversion error (issue 32). Sizes no other test calibrates,
    so that the first calibration of them runs under the trace."""
    small = dict(n_flap=1, n_torsion=2, n_elements=2, n_bins=2)
    EI, K_phi, u0 = jax.jit(lambda u: (lambda c: (c.blade.EI, c.blade.K_phi, c.flow.u0))(
        api.default_case(u0=u, **small)))(21.0)
    concrete = api.default_case(**small).blade
    assert (float(EI), float(K_phi), float(u0)) == (concrete.EI, concrete.K_phi, 21.0)


def test_host_side_entry_points_refuse_tracers_by_name():
    """modes and fan compute on the host: under jax.jit one InputError naming the case,
    never a tracer conversion error from inside NumPy (issue 32)."""
    case = api.default_case()
    for fn in (lambda c: api.modes(c).frequencies_hz, lambda c: api.fan(c, [0.0, 10.0]).frequencies_hz):
        with pytest.raises(InputError, match="cannot run under jax.jit") as e:
            jax.jit(lambda mu: fn(dataclasses.replace(case, flow=dataclasses.replace(case.flow, mu=mu))))(0.1)
        assert e.value.name == "case"


@pytest.mark.slow
def test_fan_refuses_a_tip_speed_past_any_material():
    """A rotation speed whose tip speed passes MAX_TIP_SPEED_M_S is named as the speed
    (not as the gravity whose buckling check the overflowed stiffening would trip)."""
    case = api.default_case()
    top = api.MAX_TIP_SPEED_M_S / float(case.blade.R)
    with pytest.raises(InputError) as e:
        api.fan(case, [0.0, 1e300])
    assert e.value.name == "speeds_rad_s" and e.value.value == 1e300
    assert api.fan(case, [0.99 * top]).frequencies_hz.shape[0] == 1
