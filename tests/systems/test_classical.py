"""The classical model's per-bin system (Eq. 16; jaxblade.systems.classical)."""

import math
from dataclasses import replace

import jax
import numpy as np
import pytest

from jaxblade.aero.classical import classical_loads
from jaxblade.aero.functions import theodorsen
from jaxblade.systems.classical import (PulsatingStream, assemble_classical, first_order, section_jacobian,
                                       section_matrices, u_eta_components)
from jaxblade.systems.build import bin_aero, classical_system
from jaxblade.systems.strip import typical_section
from jaxblade.params import Case, Flow, Gust, Sizes
from jaxblade.structure.calibrate import default_blade
from jaxblade.structure.galerkin import structural_matrices
from jaxblade.structure.shapes import gauss_legendre, modal_basis
from jaxblade.turbulence.spectra import bins_from_gust

SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2, n_quad=32)


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade(sizes=SIZES), gust=Gust(n_bins=8), sizes=SIZES)


def test_section_loads_reduce_to_theodorsen_for_a_steady_stream():
    """U = u0, Udot = 0, u_r = 0: the matrices are Theodorsen's (Bisplinghoff-Ashley-
    Halfman Eq. 5-308/309 with h = -w), C acting as F x + (G/omega) xdot."""
    rho, b, a, u0, om = 1.225, 0.04, -0.4, 23.0, 30.0
    C = 0.8 - 0.15j
    A2, A1, A0 = (np.asarray(x) for x in section_matrices(b, a, rho, u0, u0, 0.0, 0.0, C, om))
    F, Gw = C.real, C.imag / om
    q = 2 * math.pi * rho * b * u0
    # steady lift on a pitch angle: L = 2 pi rho b u0^2 F phi, moment b(1/2 + a) L
    assert -A0[0, 1] == pytest.approx(q * F * u0)
    assert -A0[1, 1] == pytest.approx(b * (0.5 + a) * q * F * u0)
    assert A0[0, 0] == 0 and A0[1, 0] == 0  # no stiffness on plunge
    # plunge damping: 2 pi rho b u0 F (lift), apparent mass pi rho b^2 + q G/omega
    assert A1[0, 0] == pytest.approx(q * F)
    assert A2[0, 0] == pytest.approx(math.pi * rho * b**2 + q * Gw)
    # the noncirculatory pitch inertia b^2 (1/8 + a^2) pi rho b^2 in the moment
    assert A2[1, 1] == pytest.approx(math.pi * rho * b**4 * (0.125 + a**2) - b * (0.5 + a) * q * Gw * b * (0.5 - a))


@pytest.mark.slow
def test_mu_zero_system_is_constant_and_reduces_to_structure_in_vacuum(case):
    c0 = replace(case, flow=Flow(mu=0.0))
    sys = classical_system(c0)
    ba = bin_aero(c0)
    C, om = ba.C[3], ba.omega[3]
    A_a, A_b = np.asarray(sys.A(0.0, C, om)), np.asarray(sys.A(0.037, C, om))
    np.testing.assert_allclose(A_a, A_b, rtol=0, atol=1e-12 * np.abs(A_a).max())
    # rho -> 0: the structural natural frequencies
    sv = classical_system(replace(c0, flow=Flow(mu=0.0, rho=1e-12)))
    lam = np.linalg.eigvals(np.asarray(sv.A(0.0, C, om)))
    st = structural_matrices(case.blade, SIZES)
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(np.asarray(st.M), np.asarray(st.K))).real)
    np.testing.assert_allclose(np.sort(np.abs(lam.imag))[::2], np.sqrt(w2), rtol=1e-8)


def test_modal_projection_of_uniform_loads(case):
    """A uniform unit lift gives Q_W_j = R^2 int psi_j dxb and a uniform unit moment
    Q_Phi_j = R int Theta_j dxb (the Gram vectors s); a rigid unit flap/pitch has
    int dx = R (S entries)."""
    sys = classical_system(case)
    x, w = gauss_legendre(64)
    basis = modal_basis(case.blade, SIZES)
    R = case.blade.R
    np.testing.assert_allclose(np.asarray(sys.s[0, :2]), R**2 * np.asarray(basis.flap(x)).T @ w, rtol=1e-10)
    np.testing.assert_allclose(np.asarray(sys.s[1, 2:]), R * np.asarray(basis.torsion(x)).T @ w, rtol=1e-10)
    # orthonormal torsion shapes: S_pp = R I
    np.testing.assert_allclose(np.asarray(sys.S[1, 1, 2:, 2:]), R * np.eye(1), rtol=1e-10)


def test_gust_forcing_is_linear_in_sears_and_vanishes_at_zero_stream(case):
    sys = classical_system(case)
    ba = bin_aero(case)
    bi = type(ba)(omega=ba.omega[2], C=ba.C[2], S=ba.S[2])
    b1 = np.asarray(sys.b_gust(0.01, bi))
    b2 = np.asarray(sys.b_gust(0.01, type(ba)(omega=bi.omega, C=bi.C, S=2j * bi.S)))
    np.testing.assert_allclose(b2, 2j * b1, rtol=1e-12)
    assert np.all(b1[:3] == 0)  # forces act on the rates only


def test_section_jacobian_reproduces_the_loads():
    """The loads are linear in the kinematics, theta0 and alpha_G: the Jacobian times
    any input vector is classical_loads itself (a pulsating stream, a gust bin)."""
    b, a, rho, u0, U, Ud, ur1, ur2, om, om_g = 0.04, -0.4, 1.225, 23.0, 25.1, 130.0, 0.7, -0.3, 30.0, 60.0
    C, S = 0.8 - 0.15j, 0.6 - 0.3j
    J = np.asarray(section_jacobian(b, a, rho, u0, U, Ud, ur1, ur2, C, om, S, om_g))
    v = np.random.default_rng(0).normal(size=9)
    L, M = classical_loads(b, a, rho, u0, U, Ud, v[6], ur1, ur2, v[1], v[3], v[5], v[2], v[4], C, om, v[7], v[8],
                           S, om_g)
    np.testing.assert_allclose(J @ v, [float(L), float(M)], rtol=1e-13)
    assert np.all(J[:, 0] == 0)  # no load on the plunge displacement


def test_typical_section_is_the_section_itself():
    """A unit-span typical section (one station, unit shapes) has span Gram matrices
    S_ab = e_a e_b^T: its generalized matrices are the structure plus the 2x2 section
    matrices, and its first-order form is the same function's."""
    sec = typical_section(a=-0.2, x_theta=0.1, mu_mass=20.0, r2=0.24, sigma=0.4)
    u0, om = 1.3, 0.6
    sys = assemble_classical(sec, PulsatingStream.of(sec.b, Flow(u0=u0, mu=0.0, rho=sec.rho)))
    C = theodorsen(om * sec.b / u0)
    M, Cm, K = (np.asarray(x) for x in sys.matrices(0.0, C, om))
    A2, A1, A0 = (np.asarray(x) for x in section_matrices(sec.b, sec.a, sec.rho, u0, u0, 0.0, 0.0, C, om))
    np.testing.assert_allclose(M, np.asarray(sec.M) + A2, rtol=1e-14)
    np.testing.assert_allclose(Cm, A1, rtol=1e-14)
    np.testing.assert_allclose(K, np.asarray(sec.K) + A0, rtol=1e-14, atol=1e-15)
    np.testing.assert_array_equal(np.asarray(sys.A(0.0, C, om)), np.asarray(first_order(*sys.matrices(0.0, C, om))))


@pytest.mark.slow
def test_u_eta_components_take_the_amplitudes_of_the_gust_bins(case):
    """u_eta's Shinozuka amplitudes are those of turbulence.spectra.bins_from_gust (the
    Monte Carlo's), on the bins with a part in the band."""
    c = replace(case, gust=Gust(n_bins=8, u_eta_rms_ratio=0.02))
    ue = u_eta_components(c, jax.random.PRNGKey(0), 3)
    _, bins = bins_from_gust(c.gust, c.flow.u0)
    n_on = int(round(c.gust.u_eta_f_hi_hz / bins.df_hz))
    np.testing.assert_array_equal(np.asarray(ue.amp), np.asarray(bins.amplitudes())[:n_on])
    np.testing.assert_array_equal(np.asarray(ue.nu), 2 * np.pi * bins.f_hz[:n_on])
    assert np.all(np.asarray(bins.psd)[n_on:] == 0)
