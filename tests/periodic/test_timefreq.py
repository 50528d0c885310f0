"""The paper's time-frequency method (jaxblade.periodic.timefreq): from rest against the exact
steady state, convergence in bin width, random parametric excitation, the CLI."""

import json
from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.compiled import jitted
from jaxblade.errors import InputError
from jaxblade.periodic.exact import classical_exact_responses, classical_exact_variance, classical_variance_curves
from jaxblade.params import Case, Gust, Sizes
from jaxblade.structure.calibrate import default_blade
from jaxblade.periodic.responses import bin_weights, variance_from_responses
from jaxblade.systems.build import classical_parts
from jaxblade.periodic.timefreq import classical_tf_curves, classical_tf_u_eta, classical_tf_variance, contraction_cycles

#: the CLI's blade at --n-flap 2 --n-torsion 1 --n-elements 2 (n_quad its default): the
#: CLI test's run is the module's classical-exact programs
SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2)
N_AZ = 20
#: the u_eta runs (n_realizations, record_cycles: static sizes) that the tests share
U_ETA = dict(n_realizations=4, n_azimuth=N_AZ, tol=1e-6)


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade(sizes=SIZES), gust=Gust(n_bins=8), sizes=SIZES)


@pytest.mark.slow
def test_from_rest_agrees_with_the_exact_periodic_steady_state(case):
    tf = classical_tf_variance(case, n_azimuth=N_AZ, tol=1e-9)
    ex = classical_exact_variance(case, n_azimuth=N_AZ)
    assert tf.info["cycles_to_settle_max"] > 3
    for a, b in ((tf.var_w, ex.var_w), (tf.var_phi, ex.var_phi), (tf.var_wdot, ex.var_wdot)):
        # settling tolerance 1e-9 plus the RK4 error of the real-time run (~1e-8)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-6 * np.max(b))


@pytest.mark.slow
def test_variance_converges_in_bin_width(case):
    """Midpoint sums over 0-40 Hz with 10, 20, 40, 80 bins: the successive changes of
    the peak and mean tip variances shrink (second order once the bins resolve the
    aerodynamically damped resonances). Three successive changes need four bin counts,
    and the second order shows only once 40-80 bins resolve the resonances. The
    responses at all 150 bin centres come from one program (classical_exact_responses
    at f_hz), each grid's curves from its own bins' and weights as
    classical_variance_curves forms them (variance_from_responses, bin_weights): one
    compile, not one per bin count (measured changes d: 1.5e-1, 9.2e-3, 3.3e-4 in the
    peak var_w)."""
    grids = [replace(case, gust=Gust(n_bins=n)) for n in (10, 20, 40, 80)]
    f_hz = np.concatenate([c.gust.bin_centres_hz() for c in grids])
    y, _ = jitted(classical_exact_responses, n_azimuth=20)(case, f_hz=jnp.asarray(f_hz))
    vals, i = [], 0
    for c in grids:
        v = variance_from_responses(y[i:i + c.gust.n_bins], bin_weights(c))
        i += c.gust.n_bins
        vals.append([float(np.max(v["var_w"])), float(np.mean(v["var_w"])), float(np.max(v["var_phi"]))])
    vals = np.array(vals)
    d = np.abs(np.diff(vals, axis=0)) / vals[-1]
    assert np.all(d[1] < d[0]) and np.all(d[2] < 0.5 * d[1])
    assert np.all(d[2] < 2e-2)


@pytest.fixture(scope="module")
def u_eta_run(case):
    """classical_tf_u_eta of the case with u_eta rms 2 % of u0 (U_ETA, seed 5, 20 record
    cycles: classical_tf_variance's), run once for the module's tests."""
    c = replace(case, gust=Gust(n_bins=8, u_eta_rms_ratio=0.02))
    return c, classical_tf_u_eta(c, record_cycles=20, seed=5, **U_ETA)


@pytest.mark.slow
def test_random_parametric_excitation_raises_variance_a_little_with_a_standard_error(case, u_eta_run):
    _, r = u_eta_run
    ex = classical_exact_variance(case, n_azimuth=N_AZ)
    assert np.all(r.stderr_var_w > 0)
    ratio = np.mean(r.var_w) / np.mean(ex.var_w)
    # the paper: "not very significant" (u_eta rms 2 % of u0; measured 1.0006)
    assert 0.9 < ratio < 1.2
    # u_eta -> 0 recovers the periodic result (the same from-rest integration; the
    # program of the run above: measured 8.4e-8 relative, as at tol 1e-9 and 2 x 2 cycles)
    c0 = replace(case, gust=Gust(n_bins=8, u_eta_rms_ratio=1e-9))
    r0 = classical_tf_u_eta(c0, record_cycles=20, **U_ETA)
    np.testing.assert_allclose(r0.var_w, ex.var_w, rtol=1e-5)


@pytest.mark.slow
def test_cli_variance_json(capsys):
    from jaxblade.cli.main import main

    rc = main(["variance", "--method", "classical-exact", "--bins", "8", "--n-flap", "2", "--n-torsion", "1",
               "--n-elements", "2", "--azimuth-bins", str(N_AZ), "--json"])  # the module's case
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["method"] == "classical-exact" and len(d["sigma_w_tip_in"]) == N_AZ
    assert 0 < d["peak_sigma_w_tip_in"] < 1 and 0 <= d["peak_w_psi_over_pi"] < 2


@pytest.mark.slow
def test_tf_curves_differentiate_forward_like_central_differences_and_refuse_reverse(case):
    """classical_tf_curves is pure; its settling loop (lax.while_loop) has forward-mode
    derivatives only. Settled to 1e-12, the stopping cycle's jump between p +- h is
    below the central difference's error."""
    small = replace(case, gust=Gust(n_bins=3))
    kw = dict(n_azimuth=10, steps_per_azimuth=20, tol=1e-12, max_cycles=2000)

    def f(p):
        c = replace(small, blade=replace(small.blade, e=p))
        return jnp.max(classical_tf_curves(c, **kw)["var_w"])

    p = float(small.blade.e)
    h = 1e-5 * abs(p)
    fwd = jax.jit(lambda x: (f(x), jax.jacfwd(f)(x)))  # f and its derivative: one compile for both
    fd = (float(fwd(p + h)[0]) - float(fwd(p - h)[0])) / (2 * h)
    assert float(fwd(p)[1]) == pytest.approx(fd, rel=1e-7)  # measured 5e-10
    with pytest.raises(ValueError, match="Reverse-mode differentiation does not work for lax.while_loop"):
        jax.jit(jax.grad(f))(p)  # refused while tracing: nothing runs op by op


@pytest.mark.slow
def test_tf_curves_hold_the_checks_results(case):
    v = jitted(classical_tf_curves, n_azimuth=N_AZ, tol=1e-9)(case)  # one program, not op by op
    assert v["multipliers"].shape == (8, 2 * SIZES.n_dof) and v["settled"].shape == (8,)
    assert bool(np.all(np.asarray(v["settled"])))
    assert float(np.max(np.abs(np.asarray(v["multipliers"])))) < 1
    # the program classical_exact_variance(case, n_azimuth=N_AZ) runs (10 steps an azimuth bin there)
    ex = jitted(classical_variance_curves, n_azimuth=N_AZ, steps_per_azimuth=10, method="rk4")(
        case, classical_parts(case))
    np.testing.assert_allclose(v["var_w"], ex["var_w"], rtol=0, atol=1e-6 * float(np.max(ex["var_w"])))


def test_bad_input_is_refused_before_any_work(case):
    ueta = replace(case, gust=Gust(n_bins=8, u_eta_rms_ratio=0.02))
    for kw, name in ((dict(n_realizations=1), "n_realizations"), (dict(n_realizations=65), "n_realizations"),
                     (dict(n_realizations=4.0), "n_realizations"), (dict(seed=-1), "seed"),
                     (dict(n_azimuth=3), "n_azimuth"), (dict(tol=0.0), "tol"), (dict(max_cycles=0), "max_cycles")):
        with pytest.raises(InputError, match=name):
            classical_tf_variance(ueta, **kw)
    with pytest.raises(InputError, match="tol"):
        classical_tf_variance(case, tol=float("nan"))
    with pytest.raises(InputError, match="record_cycles"):
        classical_tf_u_eta(ueta, record_cycles=0)


@pytest.mark.slow
def test_tf_variance_is_the_one_entry_for_u_eta(u_eta_run):
    c, b = u_eta_run  # classical_tf_u_eta(c, record_cycles=20, seed=5, **U_ETA)
    a = classical_tf_variance(c, seed=5, **U_ETA)
    assert a.info["u_eta"] and a.info["seed"] == 5 and a.info["realizations"] == U_ETA["n_realizations"]
    np.testing.assert_array_equal(a.var_w, b.var_w)
    np.testing.assert_array_equal(a.stderr_var_phi, b.stderr_var_phi)


@pytest.mark.slow
def test_growing_bins_of_a_stable_blade_are_the_methods_limit_not_an_instability():
    """Issue 29 (5): classical-tf integrates each bin's frequency-matched system from
    rest, so it needs them to decay; where they grow while p-k has the blade stable
    (the UAV wing at mu = 0, bins at 0.25 and 0.75 Hz) the refusal is an InputError
    naming the method and classical-exact, not an 'unstable' verdict. Slow: the 5-mode
    wing's p-k sweep and its bins' Floquet check compile (tens of seconds of CPU)."""
    from tests.periodic.test_exact import uav_case

    with pytest.raises(InputError, match="classical-tf integrates each bin's frequency-matched system") as e:
        classical_tf_variance(uav_case(mu=0.0), n_azimuth=8)
    assert "classical-exact solves such bins" in str(e.value) and "p-k" in str(e.value)


def test_contraction_cycles_is_the_first_cycle_below_tol():
    """ceil(ln tol / ln rho): the fewest whole cycles c with rho^c <= tol (checked by the
    power itself), inf where the transient does not contract."""
    rho = np.array([0.1, 0.5, 0.9, 0.99, 0.999999])
    for tol in (1e-8, 1e-3):
        c = contraction_cycles(rho, tol)
        assert np.all(rho ** c <= tol * (1 + 1e-12)) and np.all(rho ** (c - 1) > tol)
    assert np.all(np.isinf(contraction_cycles([1.0, 1.5], 1e-8)))
