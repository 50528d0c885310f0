"""Exact periodic steady-state variances (jaxblade.periodic.exact): step convergence, the ONERA
continuous- vs discrete-time difference, the Monte Carlo cross-check, instability."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.errors import InputError, UnstableSystemError
from jaxblade.periodic.exact import (
    classical_exact_variance,
    classical_variance_curves,
    onera_discrete_variance_curves,
    onera_exact_variance,
    onera_variance_curves,
)
from jaxblade.params import Case, Flow, Gust, Rotor, Sizes
from jaxblade.periodic.timefreq import classical_tf_variance
from jaxblade.structure.calibrate import default_blade

SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2, n_quad=32)


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade(sizes=SIZES), gust=Gust(n_bins=8), sizes=SIZES)


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(np.asarray(b))))


@pytest.mark.slow
def test_classical_exact_converges_under_step_doubling(case):
    """Defaults (RK4, 200 steps a period) are accurate to ~1e-6 relative: the change on
    doubling the steps of a fourth-order scheme is 15/16 of the error."""
    v1 = classical_variance_curves(case, n_azimuth=20, steps_per_azimuth=10)
    v2 = classical_variance_curves(case, n_azimuth=20, steps_per_azimuth=20)
    for k in ("var_w", "var_phi", "var_wdot", "var_phidot"):
        assert _rel(v1[k], v2[k]) < 1e-6, k


@pytest.mark.slow
def test_onera_exact_converges_and_discrete_differs_little(case):
    v1 = onera_variance_curves(case, n_azimuth=20, steps_per_azimuth=10)
    v2 = onera_variance_curves(case, n_azimuth=20, steps_per_azimuth=20)
    assert _rel(v1["var_w"], v2["var_w"]) < 1e-6
    # the MC's discretization (dt = 1/800 s, first-order hold) against the harmonic input:
    # a small O(dt^2) difference (measured 7e-4 on w, 1.6e-3 on phi at the full size)
    vd = onera_discrete_variance_curves(case, 1.0 / 800.0)
    P = vd["var_w"].shape[0]
    assert P == 100
    d_w = _rel(vd["var_w"][::5], v2["var_w"])
    d_p = _rel(vd["var_phi"][::5], v2["var_phi"])
    assert 1e-6 < d_w < 1e-2 and 1e-6 < d_p < 1e-2
    # and it shrinks like dt^2 (FOH input and sampled outputs): dt/2 cuts it by ~4
    T = 1.0 / 8.0
    vd2 = onera_discrete_variance_curves(case, T / 200)
    d_w2 = _rel(vd2["var_w"][::10], v2["var_w"])
    assert 2.5 < d_w / d_w2 < 6.0


@pytest.mark.slow
def test_monte_carlo_is_within_its_standard_error_of_the_discrete_exact_variance(case):
    from jaxblade.mc.driver import onera_mc_variance

    mc = onera_mc_variance(case, realizations=64, seed=3, duration=6.0)
    ex = onera_exact_variance(case, discrete_dt=1.0 / 800.0)
    for var, se, e in ((mc.var_w, mc.stderr_var_w, ex.var_w), (mc.var_phi, mc.stderr_var_phi, ex.var_phi)):
        z = (np.asarray(var) - np.asarray(e)) / np.asarray(se)
        # per-azimuth z-scores of a 64-member ensemble: |z| < 4.5 everywhere, and the
        # cycle mean of z (correlated across azimuth) within 3 of zero
        assert np.max(np.abs(z)) < 4.5
        assert abs(np.mean(z)) < 3.0


def test_unstable_case_is_refused_with_its_multiplier(case):
    aft = replace(case, blade=replace(case.blade, e=-case.blade.e), flow=Flow(u0=40.0))
    with pytest.raises(UnstableSystemError) as ei:
        classical_exact_variance(aft, n_azimuth=20)
    assert abs(ei.value.multiplier) > 1 and ei.value.growth_rate > 0
    with pytest.raises(UnstableSystemError):
        onera_exact_variance(aft, n_azimuth=20)


def test_classical_and_onera_exact_are_close_at_the_paper_case(case):
    """Model difference, not method difference: the two aerodynamic models give tip
    variances of the same size (the paper: 'reasonably good' agreement)."""
    c = classical_exact_variance(case, n_azimuth=20)
    o = onera_exact_variance(case, n_azimuth=20)
    r = float(np.max(o.var_w) / np.max(c.var_w))
    assert 0.5 < r < 2.0


def _peak_var_w(curves, case, leaf, **kw):
    """p -> peak over azimuth of var_w with blade.<leaf> = p (the arg-max held, envelope)."""
    def f(p):
        c = replace(case, blade=replace(case.blade, **{leaf: p}))
        return jnp.max(curves(c, **kw)["var_w"])

    return f


@pytest.mark.slow
@pytest.mark.parametrize("curves,leaf", [(classical_variance_curves, "e"), (onera_variance_curves, "EI")])
def test_exact_curves_differentiate_in_both_modes_like_central_differences(case, curves, leaf):
    small = replace(case, gust=Gust(n_bins=3))
    f = _peak_var_w(curves, small, leaf, n_azimuth=8)
    p = float(getattr(small.blade, leaf))
    h = 1e-5 * abs(p)
    fj = jax.jit(f)
    fd = (float(fj(p + h)) - float(fj(p - h))) / (2 * h)
    # central difference error ~ h^2 f''' / 6, ~1e-10 relative (measured 5e-10 to 2e-9)
    assert float(jax.jit(jax.grad(f))(p)) == pytest.approx(fd, rel=1e-7)
    assert float(jax.jit(jax.jacfwd(f))(p)) == pytest.approx(fd, rel=1e-7)


def test_bad_input_is_refused_before_any_work(case):
    for kw in (dict(n_azimuth=2), dict(n_azimuth=20.0), dict(n_azimuth=20, steps_per_azimuth=0),
               dict(n_azimuth=True)):
        with pytest.raises(InputError, match="n_azimuth|steps_per_azimuth"):
            classical_exact_variance(case, **kw)
        with pytest.raises(InputError, match="n_azimuth|steps_per_azimuth"):
            onera_exact_variance(case, **kw)
    with pytest.raises(InputError, match="dt"):
        onera_exact_variance(case, discrete_dt=1.0 / 799.5)
    with pytest.raises(InputError, match="method"):
        classical_exact_variance(case, n_azimuth=20, method="euler")
    with pytest.raises(InputError, match="u_eta_rms_ratio"):
        onera_exact_variance(replace(case, gust=Gust(n_bins=8, u_eta_rms_ratio=0.02)))


def test_the_body_fixed_functions_refuse_the_rotationally_sampled_field(case):
    """exact's and timefreq's variances are the body-fixed gust bins' methods; the
    rotationally sampled field has its own (jaxblade.variance chooses it, issue 28): a
    rotational case given to them directly is an InputError naming Rotor.turbulence,
    raised host-side before any compile, not a body-fixed answer."""
    rot = replace(case, rotor=Rotor(speed=2 * np.pi * 8.0, advance_ratio=0.1, turbulence="rotational",
                                    sigma_w=0.5, length_scale=30.0))
    assert rot.rotationally_sampled and not case.rotationally_sampled
    for fn in (onera_exact_variance, classical_exact_variance, classical_tf_variance):
        with pytest.raises(InputError, match="Rotor.turbulence"):
            fn(rot, n_azimuth=20)


def test_an_unstable_bin_is_named_with_what_changes_it():
    """Issue 29 (3): multipliers per gust bin (n_bins, n): the message names the bin of
    the largest |rho|, the span of unstable bins and the cause given."""
    from jaxblade.periodic.floquet import check_stable

    mult = np.array([[1.5, 0.2], [1.1, 0.3], [0.9, 0.1], [0.5, 0.4]])
    with pytest.raises(UnstableSystemError) as e:
        check_stable(mult, 0.125, "the classical system", bins_hz=[0.5, 1.5, 2.5, 3.5], cause="a higher band")
    msg = str(e.value)
    assert "gust bin f = 0.5 Hz (bin 1 of 4)" in msg and "2 of 4 bins unstable, 0.5-1.5 Hz" in msg
    assert msg.endswith("; a higher band")
    assert check_stable(mult[2:], 0.125, bins_hz=[2.5, 3.5]) == pytest.approx(0.9)


@pytest.mark.slow
def test_aft_blade_at_19_m_s_names_the_unstable_low_bins(capsys):
    """Issue 32 / issue 29 (3): the aft-centroid blade at 19 m/s, classical-exact, is
    refused (exit 3) although p-k puts its flutter above 19 m/s (20.07 m/s,
    tests/test_flutter.py): the message names the unstable low bins and what avoids
    them. Slow: a full classical-exact Floquet check of 40 bins (about 25 s of CPU)."""
    from jaxblade.cli.main import main

    rc = main(["variance", "--method", "classical-exact", "--centroid", "aft", "--u0", "19", "--n-flap", "2",
               "--n-torsion", "1", "--azimuth-bins", "4"])
    err = capsys.readouterr().err
    assert rc == 3
    assert "the largest at the gust bin f = 0.5 Hz (bin 1 of 40)" in err and "bins unstable, 0.5-" in err
    assert "frequency-matched" in err and "--band-hz" in err
