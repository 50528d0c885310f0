"""The superposition method (jaxblade.mc.superposed, "onera-superposed"): onera-mc's
estimate to rounding for the same arguments (linear from rest: every realization is
H a_r), a batch-means standard error of the same size as onera-mc's, zero input gives
zero response, bad input refused. Small sizes: an 8-state blade, 1 s."""

from dataclasses import replace

import numpy as np
import pytest

from jaxblade.errors import InputError
from jaxblade.mc.driver import onera_mc_variance
from jaxblade.mc.superposed import default_groups, superposed_variance
from jaxblade.params import Case, Gust, Sizes
from jaxblade.structure.calibrate import default_blade

SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2)
# 8 cycles of 0.125 s, statistics from cycle 2 on; 256 realizations = 2 lane batches
KW = dict(realizations=256, seed=6, duration=1.0, settle_time=0.25)


@pytest.fixture(scope="module")
def case():
    c = Case(blade=default_blade(sizes=SIZES), sizes=SIZES)
    # theta0 != 0: the mean is one more deterministic run (the last basis column)
    return replace(c, flow=replace(c.flow, theta0=np.deg2rad(3.0)))


@pytest.fixture(scope="module")
def pair(case):
    return onera_mc_variance(case, **KW), superposed_variance(case, **KW)


@pytest.mark.slow
@pytest.mark.parametrize("field", ["var_w", "var_phi", "var_wdot", "var_phidot", "mean_w", "mean_phi"])
def test_equals_onera_mc_to_rounding(pair, field):
    mc, sp = pair
    a, b = getattr(sp, field), getattr(mc, field)
    assert np.max(np.abs(b)) > 0
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * np.max(np.abs(b)))


@pytest.mark.slow
def test_same_grid_and_transient(pair):
    mc, sp = pair
    assert sp.method == "onera-superposed"
    assert np.array_equal(sp.psi_over_pi, mc.psi_over_pi)
    for k in ("realizations", "seed", "steps_per_cycle", "cycles", "settle_cycles", "stat_cycles"):
        assert sp.info[k] == mc.info[k], k
    assert sp.info["groups"] == 64 and "batch means" in sp.info["stderr"]


def test_batch_means_error_is_the_size_of_the_delta_method_one(pair):
    """Both estimate the same standard error: equal in expectation, here (64 groups
    of 4) within 30 % at the median azimuth."""
    mc, sp = pair
    for f in ("stderr_var_w", "stderr_var_phi"):
        ratio = np.median(getattr(sp, f) / getattr(mc, f))
        assert 0.7 < ratio < 1.3, (f, ratio)


@pytest.mark.slow
def test_default_transient_and_azimuth_bins_as_onera_mc(case):
    """Default settle time (from the Floquet rate) and 20 azimuth bins: still onera-mc's
    estimate (the bins average the same samples)."""
    kw = dict(realizations=8, seed=1, duration=5.0, azimuth_bins=20)
    mc, sp = onera_mc_variance(case, **kw), superposed_variance(case, **kw)
    assert sp.info["settle_cycles"] == mc.info["settle_cycles"] > 2
    assert np.array_equal(sp.psi_over_pi, mc.psi_over_pi) and sp.var_w.shape == (20,)
    np.testing.assert_allclose(sp.var_w, mc.var_w, rtol=1e-9)
    np.testing.assert_allclose(sp.var_phi, mc.var_phi, rtol=1e-9)


@pytest.mark.slow
def test_no_input_no_response(case):
    quiet = replace(case, gust=Gust(alpha_psd=0.0), flow=replace(case.flow, theta0=0.0))
    r = superposed_variance(quiet, realizations=4, duration=0.5, settle_time=0.125)
    assert np.all(r.var_w == 0) and np.all(r.var_phi == 0) and np.all(r.mean_w == 0)


@pytest.mark.slow
def test_variance_scales_with_psd(case):
    """Linear system: four times the PSD gives four times the variance (same phases)."""
    kw = dict(realizations=6, seed=4, duration=1.0, settle_time=0.25)
    c0 = replace(case, flow=replace(case.flow, theta0=0.0))
    a = superposed_variance(c0, **kw)
    b = superposed_variance(replace(c0, gust=replace(c0.gust, alpha_psd=4.0 * c0.gust.alpha_psd)), **kw)
    np.testing.assert_allclose(b.var_w, 4.0 * a.var_w, rtol=1e-10)


@pytest.mark.slow
def test_groups(case):
    assert default_groups(256) == 64 and default_groups(24) == 24 and default_groups(67) == 1
    kw = dict(realizations=8, seed=7, duration=1.0, settle_time=0.25)
    one = superposed_variance(case, groups=1, **kw)
    four = superposed_variance(case, groups=4, **kw)
    assert one.stderr_var_w is None and one.info["stderr"] is None
    assert np.all(four.stderr_var_w > 0)
    np.testing.assert_allclose(one.var_w, four.var_w, rtol=1e-12)


@pytest.mark.parametrize("kw, name", [
    (dict(groups=3), "groups"),
    (dict(groups=0), "groups"),
    (dict(realizations=0), "realizations"),
    (dict(seed=2**31), "seed"),
    (dict(seed=-1), "seed"),
    (dict(dt=1.0 / 801.0), "dt"),
    (dict(duration=0.2), "duration"),
    (dict(azimuth_bins=7), "azimuth_bins"),
    (dict(settle_time=-1.0), "settle_time"),
])
def test_bad_input(case, kw, name):
    args = dict(realizations=8, duration=1.0, settle_time=0.25)
    args.update(kw)
    with pytest.raises(InputError, match=name):
        superposed_variance(case, **args)


def test_u_eta_is_refused(case):
    with pytest.raises(InputError, match="u_eta"):
        superposed_variance(replace(case, gust=Gust(u_eta_rms_ratio=0.02)), realizations=8, duration=1.0)
