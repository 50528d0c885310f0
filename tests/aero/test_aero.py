"""Aerodynamics: Theodorsen/Sears accuracy and limits, indicial functions, the ONERA
element and the classical section loads (docs/model.md sections 5-7)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.special import hankel2, jv

from jaxblade.aero import (
    apparent_mass_loads,
    apply_transfer,
    bessel01,
    circulatory_velocity,
    classical_loads,
    hankel2_01,
    kussner_exact,
    kussner_sears_sparks,
    lag_function,
    onera_circulation_rate,
    onera_loads,
    sears,
    theodorsen,
    wagner_exact,
    wagner_jones,
)
from jaxblade.errors import InputError
from jaxblade.params import Onera

from ..reference_values import INDICIAL_EXACT, SEARS_TABLE, THEODORSEN_TABLE

K_GRID = np.geomspace(1e-3, 10.0, 401)
B, A, RHO, U0 = 0.039878, -0.40127, 1.225, 20.0


def _c_scipy(k):
    h0, h1 = hankel2(0, k), hankel2(1, k)
    return h1 / (h1 + 1j * h0)


def _s_scipy(k):
    return (jv(0, k) - 1j * jv(1, k)) * _c_scipy(k) + 1j * jv(1, k)


# --- Theodorsen and Sears ---------------------------------------------------------------

def test_theodorsen_sears_match_scipy_1e10():
    c = np.asarray(jax.jit(theodorsen)(K_GRID))
    s = np.asarray(jax.jit(sears)(K_GRID))
    assert np.max(np.abs(c - _c_scipy(K_GRID)) / np.abs(_c_scipy(K_GRID))) < 1e-10
    assert np.max(np.abs(s - _s_scipy(K_GRID)) / np.abs(_s_scipy(K_GRID))) < 1e-10


def test_bessel_functions_over_the_whole_range_and_at_the_branch_seams():
    # pure-jnp J0, J1, Y0, Y1 against SciPy, error relative to |H_n| (the scale C and S see);
    # the seams at 4 and 30 (series / Miller / asymptotic) are sampled densely.
    from scipy.special import j0, j1, y0, y1

    x = np.concatenate([np.geomspace(1e-200, 1e-3, 30), np.geomspace(1e-3, 1e4, 3001),
                        4 + np.linspace(-1e-3, 1e-3, 21), 30 + np.linspace(-1e-3, 1e-3, 21)])
    got = [np.asarray(v) for v in jax.jit(bessel01)(x)]
    for n, (g, ref) in enumerate(zip(got, (j0(x), j1(x), y0(x), y1(x)))):
        scale = np.abs(hankel2(n % 2, x))
        assert np.all(np.isfinite(g))
        assert np.max(np.abs(g - ref) / scale) < 1e-12
    # C over the extended range too
    k = np.geomspace(1e-3, 1e4, 2001)
    assert np.max(np.abs(np.asarray(theodorsen(k)) - _c_scipy(k)) / np.abs(_c_scipy(k))) < 1e-11


def test_sears_equals_hankel_closed_form():
    # S = 2 / (pi k (H0 - i H1)) (Sears 1941): a second, independent formula.
    k = K_GRID
    closed = 2.0 / (math.pi * k * (hankel2(0, k) - 1j * hankel2(1, k)))
    np.testing.assert_allclose(np.asarray(sears(k)), closed, rtol=1e-10)


@pytest.mark.parametrize("k", sorted(THEODORSEN_TABLE))
def test_theodorsen_table(k):
    f, g = THEODORSEN_TABLE[k]
    c = complex(theodorsen(k))
    assert abs(c.real - f) < 6e-6 and abs(c.imag - g) < 6e-6  # table rounded to 5 decimals


@pytest.mark.parametrize("k", sorted(SEARS_TABLE))
def test_sears_table(k):
    mag, arg = SEARS_TABLE[k]
    s = complex(sears(k))
    assert abs(abs(s) - mag) < 6e-6 and abs(math.degrees(math.atan2(s.imag, s.real)) - arg) < 6e-3


def test_limits():
    small, large = np.array([1e-8, 1e-12]), np.array([1e5, 1e7])
    c0, cinf = np.asarray(theodorsen(small)), np.asarray(theodorsen(large))
    # C = 1 - (pi/2) k + O(k^2 log k)... near 0: |C - 1| ~ k |log k|
    assert np.all(np.abs(c0 - 1) < 10 * small * np.abs(np.log(small)))
    # C - 1/2 ~ -i/(8k) at large k
    assert np.all(np.abs(cinf - 0.5) < 1.0 / large)
    assert np.all(np.abs(np.asarray(sears(small)) - 1) < 10 * small * np.abs(np.log(small)))
    assert np.all(np.abs(np.asarray(sears(large))) < 1.0 / np.sqrt(large))
    # the lag: G < 0 everywhere
    assert np.all(np.imag(np.asarray(theodorsen(K_GRID))) < 0)


@pytest.mark.slow
def test_vmap_jit_grad_and_higher_derivatives():
    k = jnp.array([0.05, 0.3, 2.0, 7.0])
    np.testing.assert_allclose(np.asarray(jax.vmap(theodorsen)(k)), np.asarray(theodorsen(k)), rtol=1e-14)
    np.testing.assert_allclose(np.asarray(jax.vmap(jax.vmap(sears))(k.reshape(2, 2))).ravel(),
                               np.asarray(sears(k)), rtol=1e-14)
    for fn in (theodorsen, sears):
        for part in (jnp.real, jnp.imag):
            f = lambda x, fn=fn, part=part: part(fn(x))  # noqa: E731
            d1 = np.asarray(jax.vmap(jax.grad(f))(k))
            d2 = np.asarray(jax.vmap(jax.grad(jax.grad(f)))(k))
            h = 1e-4 * np.asarray(k)
            fd1 = (np.asarray(f(k + h)) - np.asarray(f(k - h))) / (2 * h)
            fd2 = (np.asarray(f(k + h)) - 2 * np.asarray(f(k)) + np.asarray(f(k - h))) / h**2
            # central differences: O(h^2) truncation, 1e-16/h^2 roundoff in fd2
            np.testing.assert_allclose(d1, fd1, rtol=1e-6, atol=1e-9)
            np.testing.assert_allclose(d2, fd2, rtol=1e-4, atol=1e-5)
    # forward mode agrees with reverse mode
    g_fwd = jax.jacfwd(lambda x: jnp.real(theodorsen(x)))(k)
    g_rev = jax.jacrev(lambda x: jnp.real(theodorsen(x)))(k)
    np.testing.assert_allclose(np.asarray(g_fwd), np.asarray(g_rev), rtol=1e-12)


def test_hankel_identities():
    # Wronskian J1 Y0 - J0 Y1 = 2/(pi k), with J = Re H, Y = -Im H
    h0, h1 = (np.asarray(x) for x in hankel2_01(K_GRID))
    wr = h1.real * (-h0.imag) - h0.real * (-h1.imag)
    np.testing.assert_allclose(wr, 2 / (math.pi * K_GRID), rtol=1e-12)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), [0.1, -0.2]])
def test_bad_k_is_refused(bad):
    with pytest.raises(InputError, match="k"):
        theodorsen(bad)
    with pytest.raises(InputError):
        sears(bad)


# --- indicial functions ----------------------------------------------------------------

def test_exact_indicial_functions_match_tables_and_limits():
    s = np.array(sorted(INDICIAL_EXACT), dtype=float)
    w, kus = wagner_exact(s), kussner_exact(s)
    np.testing.assert_allclose(w, [INDICIAL_EXACT[x][0] for x in s], atol=6e-5)  # 4-decimal table
    np.testing.assert_allclose(kus, [INDICIAL_EXACT[x][1] for x in s], atol=6e-5)
    # Wagner starts at 1/2, Kussner at 0; both tend to 1
    # (Kussner rises like sqrt(s) from 0)
    assert abs(wagner_exact([1e-4])[0] - 0.5) < 1e-3 and abs(kussner_exact([1e-6])[0]) < 2e-3
    s_up = np.linspace(1, 100, 40)
    for f in (wagner_exact, kussner_exact):
        v = f(s_up)
        assert np.all(np.diff(v) > 0) and 0.98 < v[-1] < 1.0


def test_jones_exponents_fit_exact_wagner():
    # Jones' 0.0455 (not the OCR's 0.462) is what fits the exact function.
    s = np.linspace(0.5, 40, 80)
    exact = wagner_exact(s)
    err_jones = np.max(np.abs(np.asarray(wagner_jones(s)) - exact))
    err_ocr = np.max(np.abs(np.asarray(wagner_jones(s, ((0.165, 0.462), (0.335, 0.3)))) - exact))
    assert err_jones < 0.01 < err_ocr
    # Sears-Sparks is a rougher fit: 0.04 off at s = 1 and 0.03 at s = 20 (the table)
    s1 = s[s >= 1]
    assert np.max(np.abs(np.asarray(kussner_sears_sparks(s1)) - kussner_exact(s1))) < 0.05
    # the approximations have the right limits
    assert float(wagner_jones(0.0)) == pytest.approx(0.5) and float(kussner_sears_sparks(0.0)) == 0.0


# --- ONERA element ---------------------------------------------------------------------

def test_onera_steady_lift():
    on = Onera()
    U, alpha = 23.0, 0.04
    gamma_ss = on.a0 * U * alpha  # zero circulation rate there
    assert float(onera_circulation_rate(on, B, U0, U, alpha, 0.0, gamma_ss)) == pytest.approx(0.0, abs=1e-12)
    lift, m = onera_loads(on, B, A, RHO, U0, U, 0.0, alpha, 0.0, gamma_ss)
    assert float(lift) == pytest.approx(RHO * B * U**2 * on.a0 * alpha, rel=1e-14)
    assert float(m) == pytest.approx(B * (0.5 + A) * float(lift), rel=1e-14)


def test_onera_frequency_response_is_the_lag():
    # Feed alpha = cos(omega t) at U = u0, integrate from the exact periodic start
    # and compare the settled Gamma with Re(a0 u0 C1 e^{i omega t}).
    on = Onera(lam=0.2)
    t_t = B / U0
    for k in (0.05, 0.4, 2.0):
        omega = k / t_t
        n = 400
        h = 2 * math.pi / omega / n

        def rate(t, g):
            return onera_circulation_rate(on, B, U0, U0, jnp.cos(omega * t), 0.0, g)

        def step(g, t):
            k1 = rate(t, g)
            k2 = rate(t + h / 2, g + h / 2 * k1)
            k3 = rate(t + h / 2, g + h / 2 * k2)
            k4 = rate(t + h, g + h * k3)
            return g + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), g

        ts = jnp.arange(n) * h
        g_end, _ = jax.lax.scan(step, 0.0, ts)
        z = -on.lam * h / t_t
        g0 = g_end / (1 - (1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) ** n)
        _, gs = jax.lax.scan(step, g0, ts)
        expect = np.real(on.a0 * U0 * complex(lag_function(k, on.lam)) * np.exp(1j * omega * np.asarray(ts)))
        # RK4, 400 steps per cycle: error ~ (2 pi/400)^4
        np.testing.assert_allclose(np.asarray(gs), expect, atol=1e-6 * on.a0 * U0)
        assert complex(lag_function(k, on.lam)).imag < 0  # a lag


def test_onera_apparent_mass_reduces_to_classical_at_s_pi():
    on = Onera(s=math.pi)
    U, w_ddot, phi_ddot = U0, 3.0, 40.0
    # alpha_dot = phidot - wddot/u0; only the acceleration terms: phidot = Udot = 0
    l_on, m_on = onera_loads(on, B, A, RHO, U0, U, 0.0, 0.0, -w_ddot / U0, 0.0)
    l_cl, m_cl = apparent_mass_loads(B, A, RHO, U, 0.0, 0.0, w_ddot, 0.0, 0.0)
    assert float(l_on) == pytest.approx(float(l_cl), rel=1e-13)
    assert float(m_on) == pytest.approx(float(m_cl), rel=1e-13)
    # the pulsating-stream term Udot alpha: ONERA's s t_T U Udot alpha with s = pi at U = u0
    l_on, _ = onera_loads(on, B, A, RHO, U0, U0, 5.0, 0.1, 0.0, 0.0)
    l_cl, _ = apparent_mass_loads(B, A, RHO, U0, 5.0, 0.1, 0.0, 0.0, 0.0)
    assert float(l_on) == pytest.approx(float(l_cl), rel=1e-13)
    del phi_ddot


@pytest.mark.slow
def test_onera_is_linear_in_its_states():
    on = Onera()
    f = lambda x: jnp.stack(onera_loads(on, B, A, RHO, U0, 21.0, 3.0, x[0], x[1], x[2]))  # noqa: E731
    g = lambda x: onera_circulation_rate(on, B, U0, 21.0, x[0], x[1], x[2])  # noqa: E731
    x1, x2 = jnp.array([0.1, -2.0, 3.0]), jnp.array([-0.3, 0.5, 1.0])
    for fn in (f, g):
        np.testing.assert_allclose(np.asarray(fn(2 * x1 - 3 * x2)), np.asarray(2 * fn(x1) - 3 * fn(x2)),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.asarray(fn(jnp.zeros(3))), 0.0, atol=0)
    # the state-space assembly takes coefficients by jacfwd: that of Gamma in the rate is -lam/t_T
    assert float(jax.jacfwd(g)(x1)[2]) == pytest.approx(-on.lam * U0 / B, rel=1e-14)


# --- classical loads -------------------------------------------------------------------

def test_classical_steady_and_quasi_steady():
    # steady: 2 pi rho b U^2 alpha, moment b(1/2 + a) L
    theta0, phi = 0.03, 0.01
    lift, mom = classical_loads(B, A, RHO, U0, U0, 0.0, theta0, 0.0, 0.0, phi, 0.0, 0.0, 0.0, 0.0,
                                theodorsen(1e-9), 0.0)
    assert float(lift) == pytest.approx(2 * math.pi * RHO * B * U0**2 * (theta0 + phi), rel=1e-8)
    assert float(mom) == pytest.approx(B * (0.5 + A) * float(lift), rel=1e-8)
    # a plunge velocity acts as an angle -wdot/U
    lift_w, _ = classical_loads(B, A, RHO, U0, U0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -U0 * 0.02, 0.0,
                                1.0 + 0j, 0.0)
    assert float(lift_w) == pytest.approx(2 * math.pi * RHO * B * U0**2 * 0.02, rel=1e-14)


def test_apply_transfer_is_exact_for_a_harmonic():
    omega, x_hat = 30.0, 0.7 - 0.2j
    h = complex(theodorsen(omega * B / U0))
    t = np.linspace(0, 1, 50)
    x = np.real(x_hat * np.exp(1j * omega * t))
    xd = np.real(1j * omega * x_hat * np.exp(1j * omega * t))
    np.testing.assert_allclose(np.asarray(apply_transfer(h, x, xd, omega)),
                               np.real(h * x_hat * np.exp(1j * omega * t)), rtol=1e-13, atol=1e-15)
    assert float(apply_transfer(h, 2.0, 1e9, 0.0)) == pytest.approx(2 * h.real)


def test_classical_harmonic_pitch_matches_theodorsen_phasor():
    # phi = Re(phi_hat e^{i w t}) at U = u0: lift = Theodorsen's complex lift.
    omega = 80.0
    k = omega * B / U0
    c = complex(theodorsen(k))
    ph = 0.01
    t = np.linspace(0, 0.1, 7)
    e = np.exp(1j * omega * t)
    phi, phid, phidd = np.real(ph * e), np.real(1j * omega * ph * e), np.real(-omega**2 * ph * e)
    lift, mom = classical_loads(B, A, RHO, U0, U0, 0.0, 0.0, 0.0, 0.0, phi, phid, phidd, 0.0, 0.0, c, omega)
    iw = 1j * omega
    l_hat = (math.pi * RHO * B**2 * (U0 * iw - B * A * iw**2) * ph
             + 2 * math.pi * RHO * B * U0 * c * (U0 + B * (0.5 - A) * iw) * ph)
    np.testing.assert_allclose(np.asarray(lift), np.real(l_hat * e), rtol=1e-12)
    m_hat = (math.pi * RHO * B**2 * (-U0 * B * (0.5 - A) * iw - B**2 * (0.125 + A**2) * iw**2) * ph
             + B * (0.5 + A) * 2 * math.pi * RHO * B * U0 * c * (U0 + B * (0.5 - A) * iw) * ph)
    np.testing.assert_allclose(np.asarray(mom), np.real(m_hat * e), rtol=1e-12)


def test_classical_gust_term_through_sears():
    omega = 50.0
    s = complex(sears(omega * B / U0))
    t = np.linspace(0, 0.2, 9)
    ag, agd = np.cos(omega * t), -omega * np.sin(omega * t)
    q = circulatory_velocity(B, A, U0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0 + 0j, 0.0,
                             ag, agd, s, omega)
    np.testing.assert_allclose(np.asarray(q), U0 * np.real(s * np.exp(1j * omega * t)), rtol=1e-12)


def test_classical_loads_linear_in_theta0_and_kinematics():
    c = complex(theodorsen(0.2))
    args = lambda th, p, wd: (B, A, RHO, U0, 22.0, 4.0, th, 1.5, 1.2, p, 2 * p, 3 * p, wd, 5 * wd, c, 60.0)  # noqa: E731
    l1 = np.asarray(classical_loads(*args(0.05, 0.0, 0.0)))
    l2 = np.asarray(classical_loads(*args(0.10, 0.0, 0.0)))
    np.testing.assert_allclose(l2, 2 * l1, rtol=1e-14)
    la = np.asarray(classical_loads(*args(0.0, 0.02, 0.1)))
    lb = np.asarray(classical_loads(*args(0.0, 0.04, 0.2)))
    np.testing.assert_allclose(lb, 2 * la, rtol=1e-14)
