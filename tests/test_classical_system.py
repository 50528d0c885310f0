"""The classical model's per-bin system (Eq. 16; jaxblade.systems.classical)."""

import math
from dataclasses import replace

import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.systems.classical import bin_aero, classical_system, section_coefficients
from jaxblade.params import Case, Flow, Gust, Sizes
from jaxblade.structure.calibrate import default_blade
from jaxblade.structure.galerkin import structural_matrices

SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2, n_quad=32)


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade(sizes=SIZES), gust=Gust(n_bins=8), sizes=SIZES)


def test_section_loads_reduce_to_theodorsen_for_a_steady_stream():
    """U = u0, Udot = 0, u_r = 0: the matrices are Theodorsen's (Bisplinghoff-Ashley-
    Halfman Eq. 5-308/309 with h = -w), C acting as F x + (G/omega) xdot."""
    rho, b, a, u0, om = 1.225, 0.04, -0.4, 23.0, 30.0
    C = 0.8 - 0.15j
    A2, A1, A0 = (np.asarray(x) for x in section_coefficients(rho, b, a, u0, u0, 0.0, 0.0, C, om))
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
    from jaxblade.structure.shapes import gauss_legendre, modal_basis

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
