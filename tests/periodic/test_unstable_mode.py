"""The unstable Floquet modes named in an unstable verdict (jaxblade.periodic.unstable_mode)."""

import math

import numpy as np

from jaxblade.periodic.unstable_mode import rounding_modulus, unstable_modes, unstable_mode_clause

# a 2-dof structure (flap, torsion): M = I, K = diag(1, 4); the classical state [q, qd]
M, K, T = np.eye(2), np.diag([1.0, 4.0]), 0.5


def _monodromy(rho, seed=0):
    """Q diag(rho) Q^T with Q a random orthogonal matrix: a normal matrix whose
    eigenvalues are rho, each computed to eps |rho|_max (written here, not from the package)."""
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(len(rho), len(rho))))
    return q @ np.diag(rho) @ q.T


def test_every_resolved_multiplier_outside_the_circle_is_listed():
    modes = unstable_modes(_monodromy([5.0, 3.0, 0.5, 0.1]), T, M, K, 1, np.arange(2))
    np.testing.assert_allclose([abs(m["multiplier"]) for m in modes], [5.0, 3.0], rtol=1e-13)
    for m, r in zip(modes, (5.0, 3.0)):
        assert m["growth_rate_per_s"] == math.log(abs(m["multiplier"])) / T
        assert abs(m["growth_rate_per_s"] - math.log(r) / T) < 1e-12
        assert m["mode"] in ("flap 1", "torsion 1") and 0 < m["share"] <= 1


def test_a_multiplier_at_the_rounding_of_a_huge_one_is_not_named():
    # beside |rho| = 1e16, eig's rounding is n eps ||mono|| = 4 * 2.2e-16 * 1e16 = 8.9 (a
    # normal matrix: balancing leaves its norm): the multiplier 3 is not resolved (its
    # computed value is 3 +- a few), 1e3 is
    mono = _monodromy([1e16, 1e3, 3.0, 0.5])
    floor = rounding_modulus(mono)
    assert 8.0 < floor < 10.0
    modes = unstable_modes(mono, T, M, K, 1, np.arange(2))
    assert len(modes) == 2
    assert abs(abs(modes[0]["multiplier"]) / 1e16 - 1) < 1e-12
    assert abs(abs(modes[1]["multiplier"]) - 1e3) < floor  # a normal matrix: the error is under the backward error
    clause = unstable_mode_clause(modes)
    assert "1 more unstable" in clause and clause.count("1/s") == 2
