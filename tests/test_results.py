"""jaxblade.results: the result types' derived numbers (sigma in SI and the paper's units,
peaks, standard errors by the delta method, per-rev frequencies) from their stored
fields, worked here by hand, and VarianceResult as a pytree (through jit and back)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.results import Fan, VarianceResult, frozen

IN_M, DEG_RAD = 0.0254, math.pi / 180.0


def result(**kw):
    psi = np.array([0.0, 0.5, 1.0, 1.5])
    return VarianceResult(method="onera-mc", psi_over_pi=psi, var_w=np.array([1e-6, 4e-6, 9e-6, 0.0]),
                          var_phi=np.array([4e-4, 1e-4, 0.0, 1e-4]), stderr_var_w=np.array([2e-8, 4e-8, 6e-8, 0.0]),
                          stderr_var_phi=np.array([4e-6, 2e-6, 0.0, 2e-6]), info={"n_realizations": 8}, **kw)


def test_to_json_sigmas_peaks_and_standard_errors():
    d = result(mean_w=np.array([0.01, 0.02, 0.03, 0.04])).to_json()
    np.testing.assert_allclose(d["sigma_w_tip_m"], [1e-3, 2e-3, 3e-3, 0.0], rtol=1e-15)
    np.testing.assert_allclose(d["sigma_w_tip_in"], np.array([1e-3, 2e-3, 3e-3, 0.0]) / IN_M, rtol=1e-15)
    np.testing.assert_allclose(d["sigma_phi_tip_deg"], np.array([2e-2, 1e-2, 0.0, 1e-2]) / DEG_RAD, rtol=1e-15)
    assert (d["peak_sigma_w_tip_m"], d["peak_w_psi_over_pi"]) == (pytest.approx(3e-3, rel=1e-15), 1.0)
    assert (d["peak_sigma_phi_tip_rad"], d["peak_phi_psi_over_pi"]) == (pytest.approx(2e-2, rel=1e-15), 0.0)
    # se(sigma) = se(var) / (2 sigma); 0 where sigma is 0
    np.testing.assert_allclose(d["stderr_sigma_w_tip_m"], [1e-5, 1e-5, 1e-5, 0.0], rtol=1e-12)
    np.testing.assert_allclose(d["stderr_sigma_phi_tip_deg"], np.array([1e-4, 1e-4, 0.0, 1e-4]) / DEG_RAD, rtol=1e-12)
    np.testing.assert_allclose(d["mean_w_tip_in"], np.array([0.01, 0.02, 0.03, 0.04]) / IN_M, rtol=1e-15)
    assert "var_wdot_tip_m2_per_s2" not in d and "mean_phi_tip_rad" not in d
    assert d["info"] == {"n_realizations": 8} and d["method"] == "onera-mc"


def test_an_exact_result_has_no_standard_errors():
    r = VarianceResult(method="onera-exact", psi_over_pi=np.zeros(2), var_w=np.ones(2), var_phi=np.ones(2))
    d = r.to_json()
    assert d["stderr_sigma_w_tip_m"] is None and d["stderr_var_phi_tip_rad2"] is None


def test_variance_result_is_a_pytree_through_jit():
    r = result()
    leaves, treedef = jax.tree_util.tree_flatten(r)
    assert len(leaves) == 5  # psi, var_w, var_phi and their standard errors; None fields, method, info: none
    doubled = jax.jit(lambda x: jax.tree_util.tree_map(lambda a: 2.0 * a, x))(
        jax.tree_util.tree_map(jnp.asarray, r))
    assert doubled.method == "onera-mc" and doubled.info == {"n_realizations": 8}
    np.testing.assert_array_equal(np.asarray(doubled.var_w), 2.0 * r.var_w)
    assert doubled.var_wdot is None
    # equal info dicts are equal static metadata (one compile), different ones are not
    same = VarianceResult(**{**r.__dict__, "info": {"n_realizations": 8}})
    other = VarianceResult(**{**r.__dict__, "info": {"n_realizations": 9}})
    assert jax.tree_util.tree_structure(same) == treedef != jax.tree_util.tree_structure(other)


def test_frozen_is_hashable_and_equal_for_equal_contents():
    a = frozen({"b": [1, 2, np.float64(3.0)], "a": np.array([1.0, 2.0])})
    b = frozen({"a": [1.0, 2.0], "b": (1, 2, 3.0)})
    assert hash(a) == hash(b) and a == b


def test_fan_per_rev_is_the_frequency_over_the_rotation_frequency():
    speeds = np.array([10.0, 20.0])  # rad/s
    f = np.array([[5.0, 12.0], [6.0, 13.0]])  # Hz
    fan = Fan(speeds_rad_s=speeds, frequencies_hz=f, labels=["flap 1", "torsion 1"], hub_radius_m=0.1)
    np.testing.assert_allclose(fan.per_rev(), f / (speeds[:, None] / (2.0 * math.pi)), rtol=1e-15)
