"""Structural model: mode shapes, Galerkin matrices, frequencies, calibration."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade import units
from jaxblade.compiled import jitted
from jaxblade.errors import InputError
from jaxblade.params import Sizes, raw_blade
from jaxblade.structure.calibrate import calibrate, calibrated_blade
from jaxblade.structure.shapes import (
    flap_roots,
    flap_shape,
    gauss_legendre,
    tip_vectors,
    torsion_roots,
    torsion_shape,
)
from jaxblade.structure.galerkin import mode_labels, natural_frequencies, structural_matrices

from ..reference_values import CLAMPED_FREE_ROOTS, SELF_WEIGHT_BUCKLING


def test_flap_roots_match_table():
    np.testing.assert_allclose(flap_roots(4), CLAMPED_FREE_ROOTS, rtol=1e-9)
    lam = flap_roots(12)
    assert np.all(np.abs(np.cos(lam) * np.cosh(lam) + 1) / np.cosh(lam) < 1e-13)


@pytest.mark.slow
@pytest.mark.parametrize("n", [3, 10])
def test_flap_shapes_orthonormal_and_tip_value(n):
    x, w = gauss_legendre(128)
    lam = flap_roots(n)
    psi = np.asarray(flap_shape(x, lam))
    np.testing.assert_allclose(psi.T @ (w[:, None] * psi), np.eye(n), atol=1e-11)
    np.testing.assert_allclose(np.abs(np.asarray(flap_shape(1.0, lam))), 2.0, rtol=1e-10)
    # clamped root: psi(0) = psi'(0) = 0; free tip: psi''(1) = psi'''(1) = 0
    for d in (0, 1):
        np.testing.assert_allclose(flap_shape(0.0, lam, d), 0.0, atol=1e-9 * lam.max() ** d)
    for d in (2, 3):
        np.testing.assert_allclose(flap_shape(1.0, lam, d) / lam**d, 0.0, atol=1e-9)
    # psi'''' = lam^4 psi, and int psi''^2 = lam^4 (by parts with the boundary conditions)
    p4 = np.asarray(flap_shape(x, lam, 4))
    np.testing.assert_allclose(p4, psi * lam**4, rtol=1e-8, atol=1e-8 * lam.max() ** 4)
    p2 = np.asarray(flap_shape(x, lam, 2))
    np.testing.assert_allclose(p2.T @ (w[:, None] * p2), np.diag(lam**4), rtol=1e-9, atol=1e-8 * lam.max() ** 4)


@pytest.mark.slow
def test_flap_shape_derivative_is_consistent_with_autodiff():
    lam = flap_roots(3)
    for d in range(3):
        g = jax.vmap(jax.jacfwd(lambda x: flap_shape(x, lam, d)))(jnp.linspace(0, 1, 7))
        np.testing.assert_allclose(g, flap_shape(jnp.linspace(0, 1, 7), lam, d + 1), rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("kappa", [0.0, 0.1466, 2.0, 1e3])
def test_torsion_roots_solve_the_characteristic_equation(kappa):
    z = np.asarray(torsion_roots(kappa, 6))
    np.testing.assert_allclose(z * np.sin(z) - kappa * np.cos(z), 0.0, atol=1e-10 * max(1, kappa))
    j = np.arange(1, 7)
    assert np.all(z >= (j - 1) * np.pi - 1e-12) and np.all(z <= (j - 0.5) * np.pi + 1e-12)


def test_torsion_root_table1_value_and_clamped_limit():
    t = units.table1_si()
    kappa = t["K_phi"] * t["R"] / t["GJ"]
    assert kappa == pytest.approx(0.1466, abs=2e-4)
    assert float(torsion_roots(kappa, 1)[0]) == pytest.approx(0.3737, abs=2e-4)
    # K_phi -> infinity: the clamped shaft's (2j - 1) pi / 2
    z = np.asarray(torsion_roots(1e9, 4))
    np.testing.assert_allclose(z, (2 * np.arange(1, 5) - 1) * np.pi / 2, rtol=1e-8)


def test_torsion_root_derivative_is_implicit():
    k = 0.3
    d = jax.jacfwd(lambda k: torsion_roots(k, 3))(k)
    h = 1e-6
    fd = (torsion_roots(k + h, 3) - torsion_roots(k - h, 3)) / (2 * h)
    np.testing.assert_allclose(d, fd, rtol=1e-7)


def test_torsion_shapes_orthonormal():
    x, w = gauss_legendre(128)
    z = torsion_roots(0.5, 5)
    th = np.asarray(torsion_shape(x, z))
    np.testing.assert_allclose(th.T @ (w[:, None] * th), np.eye(5), atol=1e-12)
    np.testing.assert_allclose(torsion_shape(1.0, z, 1), 0.0, atol=1e-14)  # free tip


def _no_gravity(b, **kw):
    return replace(b, g=0.0, **kw)


@pytest.mark.slow
def test_clamped_free_frequency_ratios_without_gravity_and_coupling():
    b = _no_gravity(raw_blade(), e=0.0)
    s = Sizes(n_flap=4, n_torsion=2)
    f, _ = jitted(natural_frequencies)(b, s)
    labels = mode_labels(b, s)
    ff = np.array([fr for fr, lab in zip(np.asarray(f), labels) if lab.startswith("flap")])
    lam = flap_roots(4)  # checked against the table above
    np.testing.assert_allclose(ff / ff[0], (lam / lam[0]) ** 2, rtol=1e-10)
    # and EI from omega_z puts the first exactly at Table 1's 10 Hz
    assert ff[0] == pytest.approx(10.0, rel=1e-9)


@pytest.mark.slow
def test_torsion_frequencies_match_closed_form():
    b = _no_gravity(raw_blade(), e=0.0)
    s = Sizes(n_flap=2, n_torsion=3)
    f, _ = jitted(natural_frequencies)(b, s)
    labels = mode_labels(b, s)
    ft = np.array([fr for fr, lab in zip(np.asarray(f), labels) if lab.startswith("torsion")])
    z = np.asarray(torsion_roots(b.K_phi * b.R / b.GJ, 3))
    closed = z / b.R * np.sqrt(b.GJ / (b.m * b.K_m**2)) / (2 * np.pi)
    np.testing.assert_allclose(ft, closed, rtol=1e-10)
    assert ft[0] == pytest.approx(19.2, abs=0.05)  # docs/model.md section 2


def test_zero_offset_decouples_flap_and_torsion():
    b = replace(raw_blade(), e=0.0)
    s = jitted(structural_matrices)(b, Sizes())
    nf = 3
    np.testing.assert_allclose(s.M[:nf, nf:], 0.0, atol=0)
    np.testing.assert_allclose(s.K[:nf, nf:], 0.0, atol=0)
    # with an offset the coupling is there, symmetric, and changes the frequencies
    b2 = raw_blade()
    s2 = jitted(structural_matrices)(b2, Sizes())
    assert np.max(np.abs(np.asarray(s2.M[:nf, nf:]))) > 0
    np.testing.assert_allclose(s2.M, s2.M.T, atol=1e-15)
    f0, _ = jitted(natural_frequencies)(b, Sizes())
    f1, _ = jitted(natural_frequencies)(b2, Sizes())
    assert not np.allclose(f0, f1, rtol=1e-4)


def test_offset_side_symmetry():
    """Mirroring the centroid (e -> -e) with the torsion coordinates flipped is the
    same structure: the frequencies cannot depend on the side."""
    b = raw_blade()
    f1, _ = jitted(natural_frequencies)(b, Sizes())
    f2, _ = jitted(natural_frequencies)(replace(b, e=-b.e), Sizes())
    np.testing.assert_allclose(f1, f2, rtol=1e-12)


@pytest.mark.slow
def test_gravity_softens_by_the_expected_amount():
    b = replace(raw_blade(), e=0.0)
    s = Sizes(n_flap=6, n_torsion=1)
    f_g, _ = jitted(natural_frequencies)(b, s)
    f_0, _ = jitted(natural_frequencies)(replace(b, g=0.0), s)
    assert float(f_g[0]) < float(f_0[0])  # weight above a station compresses it
    # Rayleigh: omega^2 drops by m g R^2 int (1-x) psi1'^2 / (EI lam^4 / R)
    x, w = gauss_legendre(96)
    p1 = np.asarray(flap_shape(x, flap_roots(1), 1))[:, 0]
    drop = b.m * b.g * b.R**3 * np.sum(w * (1 - x) * p1**2) / (b.EI * flap_roots(1)[0] ** 4)
    assert 1 - (float(f_g[0]) / float(f_0[0])) ** 2 == pytest.approx(drop, rel=2e-3)
    assert 0.003 < 1 - float(f_g[0]) / float(f_0[0]) < 0.005  # "about 0.4 % on omega_z"


@pytest.mark.slow
def test_self_weight_buckling_load():
    """The first flap frequency vanishes at q R^3 / EI = 7.837 (Greenhill)."""
    b = replace(raw_blade(), e=0.0)
    s = Sizes(n_flap=8, n_torsion=1)

    def w2(g):
        st = jitted(structural_matrices)(replace(b, g=g), s)
        M, K = np.asarray(st.M[:8, :8]), np.asarray(st.K[:8, :8])
        return np.min(np.linalg.eigvals(np.linalg.solve(M, K)).real)

    g_cr = SELF_WEIGHT_BUCKLING * b.EI / (b.m * b.R**3)
    assert w2(0.99 * g_cr) > 0 > w2(1.01 * g_cr)


@pytest.mark.slow
def test_calibration_hits_its_targets():
    s = Sizes()
    b = calibrated_blade(s)
    f, _ = jitted(natural_frequencies)(b, s)
    labels = mode_labels(b, s)
    assert labels[:2] == ["flap 1", "torsion 1"]
    np.testing.assert_allclose(np.asarray(f[:2]), [10.0, 17.8], rtol=1e-10)
    # K_phi drops below Table 1's 18.62 lb*in/rad to reach 17.8 Hz; EI rises a little
    assert b.K_phi < raw_blade().K_phi
    assert b.EI == pytest.approx(raw_blade().EI, rel=0.06)
    b2 = calibrate(raw_blade(), s, 9.0, 18.5)
    f2, _ = jitted(natural_frequencies)(b2, s)
    np.testing.assert_allclose(np.asarray(f2[:2]), [9.0, 18.5], rtol=1e-10)


@pytest.mark.slow
def test_calibration_reports_unreachable_target():
    with pytest.raises(InputError, match="f_torsion_hz"):
        calibrate(raw_blade(), Sizes(), 10.0, 300.0)  # above the clamped shaft's ~80 Hz


@pytest.mark.parametrize("f_flap,f_torsion,name", [(0.0, 17.8, "f_flap_hz"), (10.0, float("nan"), "f_torsion_hz"),
                                                   ("10", 17.8, "f_flap_hz"), (10.0, True, "f_torsion_hz")])
def test_calibration_refuses_bad_targets(f_flap, f_torsion, name):
    with pytest.raises(InputError, match=name):
        calibrate(raw_blade(), Sizes(), f_flap, f_torsion)


@pytest.mark.slow
def test_first_frequencies_converge_as_modes_are_added():
    b = raw_blade()
    fs = [np.asarray(jitted(natural_frequencies)(b, Sizes(n_flap=n, n_torsion=n))[0][:2]) for n in (2, 3, 5, 8)]
    d = [np.max(np.abs(fs[i] - fs[-1])) for i in range(3)]
    assert d[0] > d[1] > d[2]  # monotone convergence
    assert d[2] < 1e-3  # Hz


def test_tip_vectors():
    b, s = raw_blade(), Sizes()
    cw, cp = tip_vectors(b, s)
    np.testing.assert_allclose(np.abs(np.asarray(cw[:3])), 2 * b.R, rtol=1e-10)
    np.testing.assert_allclose(cp[:3], 0.0)
    assert np.all(np.asarray(cp[3:]) > 0)


@pytest.mark.slow
def test_frequencies_are_differentiable_in_every_parameter():
    b, s = raw_blade(), Sizes()
    f1 = jax.jit(lambda b: natural_frequencies(b, s)[0][0])  # one program for the ten differences
    g = jax.jit(jax.grad(f1))(b)
    for name in ("EI", "m", "R", "e", "g"):
        h = 1e-6 * max(abs(getattr(b, name)), 1e-3)
        fp = f1(replace(b, **{name: getattr(b, name) + h}))
        fm = f1(replace(b, **{name: getattr(b, name) - h}))
        assert getattr(g, name) == pytest.approx(float((fp - fm) / (2 * h)), rel=1e-5, abs=1e-9), name


@pytest.mark.slow
def test_jit_and_vmap_over_blades():
    b, s = raw_blade(), Sizes()
    EIs = jnp.array([5.0, 6.0, 7.0])
    f = jax.jit(jax.vmap(lambda EI: natural_frequencies(replace(b, EI=EI), s)[0][0]))(EIs)
    assert np.all(np.diff(np.asarray(f)) > 0)
