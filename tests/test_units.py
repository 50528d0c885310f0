"""jaxblade.units against the definitions of the units (NIST SP 811, appendix B: the inch
is 0.0254 m exactly; the pound-force is the standard gravity 9.80665 m/s^2 times the
avoirdupois pound 0.45359237 kg exactly) and Table 1 of the paper converted by hand."""

import math

import pytest

from jaxblade import units

IN_M = 0.0254
LBF_N = 0.45359237 * 9.80665


def test_the_factors_are_the_definitions():
    assert units.INCH == IN_M
    assert units.LBF == pytest.approx(LBF_N, rel=1e-15)
    assert units.G_STANDARD == 9.80665
    # 1 lbf s^2/in^2 = 1 psi s^2 = 6894.757 kg/m (NIST: 1 psi = 6.894757e3 Pa)
    assert units.LBF_S2_PER_IN2 == pytest.approx(6894.757, rel=1e-7)
    assert units.LBF_IN2 == pytest.approx(LBF_N * IN_M**2, rel=1e-15)
    assert units.LBF_IN == pytest.approx(LBF_N * IN_M, rel=1e-15)
    assert units.DEG == math.radians(1.0)


def test_angle_psd_round_trip():
    g = 0.123
    assert units.deg2_per_hz_to_rad2_per_hz(g) == pytest.approx(g * (math.pi / 180.0) ** 2, rel=1e-15)
    assert units.rad2_per_hz_to_deg2_per_hz(units.deg2_per_hz_to_rad2_per_hz(g)) == pytest.approx(g, rel=1e-15)
    assert units.inch_to_m(19.68) == pytest.approx(19.68 * IN_M, rel=1e-15)


def test_table1_in_si():
    t = units.table1_si()
    assert t["R"] == pytest.approx(0.499872, rel=1e-12)  # 19.68 in
    assert t["b"] == pytest.approx(0.039878, rel=1e-12)  # 1.57 in
    assert t["e"] == pytest.approx(0.008001, rel=1e-12)  # 0.315 in
    assert t["K_m"] == pytest.approx(0.0291846, rel=1e-12)  # 1.149 in
    assert t["a"] == pytest.approx(-0.63 / 1.57, rel=1e-15)  # ab / b
    assert t["m"] == pytest.approx(0.47e-4 * LBF_N / IN_M**2, rel=1e-12)  # ~0.324 kg/m
    assert t["GJ"] == pytest.approx(0.25e4 * LBF_N * IN_M**2, rel=1e-12)  # ~7.17 N m^2
    assert t["K_phi"] == pytest.approx(18.62 * LBF_N * IN_M, rel=1e-12)  # ~2.10 N m/rad
    assert (t["omega_z_hz"], t["omega_x_hz"]) == (10.0, 17.8)
