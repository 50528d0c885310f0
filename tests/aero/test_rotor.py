"""The ONERA blade in forward flight (a Case with a Rotor; docs/model.md "Forward flight").

Checks: the paper's case untouched by the rotor machinery; the monomial expansion of the
load Jacobian exact; hover (mu_R = 0) gives a variance independent of azimuth; the
rigid-blade flap damping in hover against the Lock-number result; Floquet stability of
a forward-flight case by two integrators; the Monte Carlo within 3 standard errors of
the exact method in forward flight; gradients w.r.t. the rotor against finite
differences; the limits refused before any compile; the reversed-flow section
against its closed form, and the flap Floquet exponent with reversed flow (root on
the axis, mu_R = 0.1-0.5) against a single-mode flap model written here.
"""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import jaxblade as jb
from jaxblade.aero.rotor import MAX_ADVANCE_RATIO, element_speeds, element_time_speeds, inflow_ratio, rotor_flow
from jaxblade.systems.build import rotor_case
from jaxblade.errors import InputError
from jaxblade.mc.sums import bin_samples
from jaxblade.params import Flow, Gust, Rotor
from jaxblade.periodic.exact import classical_exact_variance, onera_multipliers
from jaxblade.periodic.floquet import multipliers_of_maps
from jaxblade.integrate.discretize import discretize_periodic
from jaxblade.structure.shapes import flap_roots, flap_shape, modal_basis
from jaxblade.aero.onera import onera_circulation_rate_normal, onera_loads_normal
from jaxblade.systems.onera import FF_UPWASH, forward_flight_jacobian, forward_flight_system
from jaxblade.systems.build import onera_system
from jaxblade.systems.strip import blade_strip
from jaxblade.turbulence.spectra import alpha_spectrum_fields

OMEGA_R = 2 * math.pi * 8.0  # rad/s: the paper's 8 Hz pulsation as a rotation
HUB = 0.25  # m: R_tip = 0.75 m for the paper's 0.5 m blade
#: the smallest blade that couples flap and torsion, for the checks whose fact is not
#: about the mode count (2 + 1 modes, 2 elements)
SMALL = dict(n_flap=2, n_torsion=1, n_elements=2)


def rotor_case_of(mu=0.2, **kw):
    c = jb.default_case(**kw.pop("case", {}))
    rot = Rotor(speed=OMEGA_R, hub_radius=HUB, advance_ratio=mu, inflow_ratio=0.03,
                collective=math.radians(4.0), **kw)
    return dataclasses.replace(c, rotor=rot)


def test_paper_case_is_untouched():
    # Case.rotor = None: no J4, the case as given, the input the last column as before
    c = jb.default_case()
    s = jax.eval_shape(onera_system, c)
    assert s.J4 is None and s.n_extra_inputs == 0
    assert rotor_case(c) is c
    assert s.J0.shape == (c.sizes.n_dof + c.sizes.n_elements, c.sizes.n_state + c.sizes.n_flap + 1)


@pytest.mark.slow
def test_monomial_expansion_exact():
    # J(U, Udot) = J0 + U J1 + U^2 J2 + U Udot J3 + Udot J4 (+ the reversed-flow
    # correction) equals the load Jacobian evaluated directly at any stream (the
    # expansion of U_l = c_l + U is exact), also with elements in reversed flow
    rc = rotor_case(rotor_case_of(mu=0.25, cyclic_cos=0.01))

    @jax.jit
    def both(rc, U, Ud):
        strip = blade_strip(rc)
        NN = rc.sizes.n_elements
        slope = modal_basis(rc.blade, rc.sizes).flap((jnp.arange(NN) + 0.5) / NN, deriv=1)
        _, c_l = element_speeds(rc)
        t_T = strip.b / element_time_speeds(rc)
        direct = forward_flight_jacobian(strip, rc.onera, slope, c_l, t_T, rc.flow.u0, OMEGA_R, U, Ud)
        return forward_flight_system(rc).jacobian(U, Ud), direct

    c_l = np.asarray(element_speeds(rc)[1])
    for U, Ud in ((31.0, 0.0), (17.3, -250.0), (40.2, 400.0), (5.0, -250.0), (-3.0, 400.0)):
        J, direct = both(rc, U, Ud)
        rel = float(jnp.max(jnp.abs(J - direct)) / jnp.max(jnp.abs(direct)))
        assert rel < 1e-13, (U, Ud, rel)
        # the body-fixed gust column is U_ref times the sum of the element upwash columns
        # (the per-element hook a rotationally sampled field uses)
        n, nf, NN = rc.sizes.n_state, rc.sizes.n_flap, rc.sizes.n_elements
        up = J[:, n + nf + FF_UPWASH: n + nf + FF_UPWASH + NN].sum(axis=1)
        assert float(jnp.max(jnp.abs(J[:, -1] - rc.flow.u0 * up))) <= 1e-13 * float(jnp.max(jnp.abs(J[:, -1])))
    assert np.sum(c_l + 5.0 < 0) == 2 and np.sum(c_l - 3.0 < 0) == 3  # the streams above reverse 2 and 3 elements
    # at U_l = 0 (the reversed-flow circle's edge) the Jacobian is continuous and its
    # U-derivative finite: d|U_l|/dU_l = sgn(0) = 0 there, the mean of the one-sided slopes
    @jax.jit
    def edge(rc, U):
        s = forward_flight_system(rc)
        return jax.jacfwd(lambda U: s.jacobian(U, 100.0))(U), s.reversed_flow

    U0, h = -float(c_l[0]), 1e-4
    d0, rf = edge(rc, U0)
    d0 = np.asarray(d0)
    assert np.all(np.isfinite(d0))
    J0, Jp1, Jp2, Jm1, Jm2 = (np.asarray(both(rc, U0 + e * h, 100.0)[0]) for e in (0, 1, 2, -1, -2))
    s_r, s_l = (Jp2 - Jp1) / h, (Jm1 - Jm2) / h  # the one-sided slopes (J is quadratic on each side)
    scale = np.max(np.abs(s_r))
    # continuous: no jump of the lift's sign at U_l = 0
    assert np.max(np.abs(Jp1 - J0 - h * s_r)) < 1e-3 * h * scale
    assert np.max(np.abs(J0 - Jm1 - h * s_l)) < 1e-3 * h * scale
    # the kink: the innermost element's lift slope changes sign, s_r - s_l = 2 P_0 dL_+,0/dU
    dG0 = np.asarray(rf.G[1, 0] + 2 * U0 * rf.G[2, 0] + 100.0 * rf.G[3, 0])
    kink = 2 * np.outer(np.asarray(rf.P[:, 0]), dG0)
    assert np.max(np.abs(kink)) > 1e-3 * np.max(np.abs(s_r[: rc.sizes.n_dof]))
    np.testing.assert_allclose(s_r - s_l, kink, atol=1e-3 * np.max(np.abs(kink)))
    np.testing.assert_allclose(d0, 0.5 * (s_r + s_l), atol=1e-3 * scale)


def test_reversed_flow_section_closed_form():
    # the reversed-flow element (sign -1) against its closed form: steady circulation
    # Gamma = a0 w_n, lift rho b a0 |U| w_n = rho b a0 (U|U| theta - |U| wdot) (Johnson,
    # Rotorcraft Aeromechanics, 2013, the section loads in reversed flow: the lift
    # with U_T|U_T|), at the three-quarter chord: M_ea = b (a - 1/2) L (a semichords aft of
    # midchord); the forward element (sign 1) at the quarter chord, b (a + 1/2) L.
    on = jb.Onera()
    rho, b, a, t_T, th, wd = 1.2, 0.04, -0.4, 2e-3, 0.05, 0.7
    for U, sign in ((-11.0, -1.0), (11.0, 1.0)):
        w_n = U * th - wd
        gam = on.a0 * w_n
        assert abs(float(onera_circulation_rate_normal(on, t_T, U, w_n, 0.0, gam))) < 1e-12  # steady
        L, M = onera_loads_normal(on, b, a, rho, t_T, U, 0.0, gam, 0.0, sign)
        L_cf = rho * b * on.a0 * (U * abs(U) * th - abs(U) * wd)
        assert abs(float(L) / L_cf - 1) < 1e-14
        assert abs(float(M) / (b * (a + 0.5 * sign) * L_cf) - 1) < 1e-14
        mid = dataclasses.replace(on, apparent_mass_at="midchord")
        L2, M2 = onera_loads_normal(mid, b, a, rho, t_T, U, 0.0, gam, 0.0, sign)
        assert abs(float(L2) / L_cf - 1) < 1e-14 and abs(float(M2) / float(M) - 1) < 1e-14
    # reversed flow damps the flap motion (the linear U of forward flow would excite it)
    L, _ = onera_loads_normal(on, b, a, rho, t_T, -11.0, 0.0, on.a0 * (-wd), 0.0, -1.0)
    assert float(L) < 0.0
    # the apparent-mass lift keeps its sign: -rho b s t_T |U| wddot (udot_z = -wddot)
    L, _ = onera_loads_normal(on, b, a, rho, t_T, -11.0, -1.0, 0.0, 0.0, -1.0)
    assert abs(float(L) / (-rho * b * on.s * t_T * 11.0) - 1) < 1e-14


@pytest.mark.slow
def test_hover_variance_independent_of_azimuth():
    # mu_R = 0, body-fixed turbulence: the system is time-invariant, the variance constant
    rc = rotor_case_of(mu=0.0, case=dict(n_bins=4, f_hi_hz=20.0, **SMALL))
    r = jb.variance(rc, "onera-exact", n_azimuth=8)
    for v in (r.var_w, r.var_phi):
        assert np.all(v > 0)
        assert np.ptp(v) / np.mean(v) < 1e-10
    assert r.info["rotor"]["inflow_ratio"] == 0.03


def _lock_case(NN):
    # a very stiff blade in torsion, no mass offset, no gravity; quasi-steady lift
    # (lam large, no apparent mass): the first flap mode's aerodynamic damping
    c = jb.default_case(n_flap=1, n_torsion=1, n_elements=NN, lam=1e3, s=0.0, s_m=0.0, delta=0.0)
    bl = dataclasses.replace(c.blade, e=0.0, GJ=c.blade.GJ * 1e4, K_phi=c.blade.K_phi * 1e4, g=0.0)
    return rotor_case(dataclasses.replace(c, blade=bl, rotor=Rotor(speed=OMEGA_R, hub_radius=HUB)))


@jax.jit
def _hover_A(rc):
    return onera_system(rc).AB(rc.flow.u0, 0.0)[0]  # hover: A constant


def _flap_damping(rc):
    A = _hover_A(rc)
    ev = np.linalg.eigvals(np.asarray(A))
    ev = ev[np.abs(ev.imag) > 1.0]
    lam = ev[np.argmin(np.abs(ev))]
    return -lam.real / abs(lam), abs(lam)


@pytest.mark.slow
def test_hover_flap_damping_lock_number():
    # Lock-number result (Johnson, Helicopter Theory, 1980, sec. 9.2; Rotorcraft
    # Aeromechanics, 2013, ch. 5): a rigid hinged blade in hover flaps by
    # beta'' + (gamma/8) Omega beta' + nu^2 Omega^2 beta = 0, zeta = gamma/16 / nu,
    # gamma = rho a0 c R_tip^4 / I_b. For the cantilever's first flap mode psi(x) at
    # omega_1 (quasi-steady lift, L = -rho b a0 Omega r wdot) the same balance gives
    # zeta = (gamma/16) (Omega/omega_1) F, F = 4 I_b int r psi^2 dx / (R_tip^4 m int psi^2 dx)
    # (F = 1 for the hinged rigid blade psi = r/R_tip, hub 0).
    rc = _lock_case(32)
    bl, R = rc.blade, float(rc.blade.R)
    x = np.linspace(0.0, 1.0, 20001)
    w = np.full_like(x, 1.0 / 20000)
    w[[0, -1]] *= 0.5
    psi = np.asarray(flap_shape(x, flap_roots(1)))[:, 0]
    r = HUB + R * x
    m = float(bl.m)
    Ib = R * np.sum(w * m * r**2)
    Rt = HUB + R
    gamma = float(rc.flow.rho) * float(rc.onera.a0) * 2 * float(bl.b) * Rt**4 / Ib
    F = 4 * Ib * R * np.sum(w * r * psi**2) / (Rt**4 * m * R * np.sum(w * psi**2))
    z32, om = _flap_damping(rc)
    z_lock = gamma / 16 * F * OMEGA_R / om
    assert abs(z32 / z_lock - 1) < 1e-3, (z32, z_lock)
    # the elements' midpoint rule converges to it at second order
    e8 = abs(_flap_damping(_lock_case(8))[0] / z_lock - 1)
    e16 = abs(_flap_damping(_lock_case(16))[0] / z_lock - 1)
    assert 3.5 < e8 / e16 < 4.5


@pytest.mark.slow
def test_forward_flight_floquet_two_integrators():
    # the multipliers of the forward-flight system (mu_R = 0.3): the RK4
    # monodromy (1600 steps a period) against the Monte Carlo's exact step maps
    # (Magnus-4, 100 steps of 8 substeps); stable, and the two agree
    rc = rotor_case(rotor_case_of(mu=0.3, cyclic_sin=math.radians(-2)))
    mult = jax.jit(onera_multipliers, static_argnames=("n_steps",))
    r_rk4 = np.max(np.abs(np.asarray(mult(rc, n_steps=1600))))
    pm = jax.jit(discretize_periodic, static_argnums=(2, 3))(jax.jit(onera_system)(rc), rc.flow, 1.0 / 800, 100)
    r_mag = np.max(np.abs(multipliers_of_maps(pm.Phi)))
    assert r_rk4 < 1.0
    assert abs(r_rk4 - r_mag) < 1e-7, (r_rk4, r_mag)
    # forward flight changes them (the periodic coefficients act): against hover
    r_hover = np.max(np.abs(np.asarray(mult(rotor_case(rotor_case_of(mu=0.0)), n_steps=1600))))
    assert abs(r_rk4 - r_hover) > 1e-3, (r_rk4, r_hover)


@pytest.mark.slow
def test_mc_within_standard_error_of_exact():
    # forward flight, mu_R = 0.25: the Monte Carlo (exact step maps) against the exact
    # periodic variance of its own discretization, per azimuth bin, within 3 sigma
    rc = rotor_case_of(mu=0.25, cyclic_sin=math.radians(-2), case=dict(n_bins=10, f_hi_hz=20.0, **SMALL))
    ex = jb.variance(rc, "onera-exact", discrete_dt=1.0 / 800)
    mc = jb.variance(rc, "onera-mc", realizations=128, duration=5.0, azimuth_bins=5)
    for k in ("var_w", "var_phi"):
        e = bin_samples(getattr(ex, k), 5)
        m, se = getattr(mc, k), getattr(mc, "stderr_" + k)
        assert np.all(np.abs(m - e) < 3 * se), (k, (m - e) / se)
        assert np.ptp(e) / np.mean(e) > 0.1  # the variance does vary with azimuth here
    assert "deterministic" in mc.info["rotor"]["mean"]
    # onera-superposed: the same estimate by superposition of deterministic runs, to rounding
    sp = jb.variance(rc, "onera-superposed", realizations=128, duration=5.0, azimuth_bins=5)
    for k in ("var_w", "var_phi"):
        np.testing.assert_allclose(getattr(sp, k), getattr(mc, k), rtol=1e-9)
    assert "deterministic" in sp.info["rotor"]["mean"]


@pytest.mark.slow
def test_gradients_against_finite_differences():
    # d(peak var_w)/d(Rotor.speed) and /d(Rotor.advance_ratio) by jax.grad through
    # api.variance, against central differences; the smallest blade that couples flap and
    # torsion (2 + 1 modes, 2 elements: the sizes do not enter the fact)
    assert_rotor_gradients(rotor_case_of(mu=0.2, case=dict(n_bins=6, f_hi_hz=12.0, **SMALL)), "onera-exact")


def assert_rotor_gradients(c, method):
    """d(peak var_w)/d(Rotor.speed) (at OMEGA_R) and /d(Rotor.advance_ratio) (at 0.2) by
    jax.grad through api.variance(method) against central differences (h = 1e-3 rad/s,
    1e-5), within 1e-5 relative."""
    def peak(speed, mu):
        rot = dataclasses.replace(c.rotor, speed=speed, advance_ratio=mu)
        r = jb.variance(dataclasses.replace(c, rotor=rot), method, n_azimuth=8, steps_per_azimuth=25)
        return jnp.max(r.var_w)

    # one compiled program: the values of the central differences are its value part
    vg = jax.jit(jax.value_and_grad(peak, argnums=(0, 1)))
    _, g = vg(OMEGA_R, 0.2)
    for i, (x0, h) in enumerate(((OMEGA_R, 1e-3), (0.2, 1e-5))):
        args = [OMEGA_R, 0.2]
        args[i] = x0 + h
        fp = float(vg(*args)[0])
        args[i] = x0 - h
        fm = float(vg(*args)[0])
        fd = (fp - fm) / (2 * h)
        assert abs(float(g[i]) / fd - 1) < 1e-5, (i, float(g[i]), fd)


def _cantilever(x, deriv=0):
    # the clamped-free beam's first mode, cosh - cos - sigma (sinh - sin), and its slope
    lam = brentq(lambda z: np.cos(z) + 1 / np.cosh(z), 1.0, 3.0, xtol=1e-15)
    sig = (np.sinh(lam) - np.sin(lam)) / (np.cosh(lam) + np.cos(lam))
    lx = lam * x
    if deriv == 0:
        return np.cosh(lx) - np.cos(lx) - sig * (np.sinh(lx) - np.sin(lx))
    return lam * (np.sinh(lx) + np.sin(lx) - sig * (np.cosh(lx) - np.cos(lx)))


def _own_flap_multipliers(mu, Om, R, rho, b, a0, m_g, c_g, k_g, reversed_flow=True):
    # One flap mode w = R W psi(x), root on the axis (r = R x, R_tip = R), quasi-steady
    # lift L = rho b a0 |U_T| w_n, U_T = Om R (x + mu sin az), w_n = -wdot - V_r w'
    # (radial flow V_r = mu Om R cos az; w' = W psi'): the flap equation
    #   m_g W'' + (c_g + c_a) W' + (k_g + k_a) W = 0,
    #   c_a = rho b a0 R^3 int |U_T| psi^2 dx,  k_a = rho b a0 R^2 V_r int |U_T| psi' psi dx,
    # integrated on either side of the reversal point x = -mu sin az. For the hinged
    # rigid blade (psi = x) with U_T in place of |U_T| these are rotor theory's
    # (gamma/8)(1 + (4/3) mu sin az) and (gamma/8)((4/3) mu cos az + mu^2 sin 2az)
    # (Johnson, Helicopter Theory, 1980, sec. 5.2). Monodromy by scipy's DOP853.
    xg, wg = np.polynomial.legendre.leggauss(24)
    sec = np.abs if reversed_flow else (lambda u: u)

    def integral(f, xs):
        out = 0.0
        for lo, hi in ((0.0, xs), (xs, 1.0)):
            x = 0.5 * (hi - lo) * xg + 0.5 * (hi + lo)
            out += 0.5 * (hi - lo) * np.sum(wg * f(x))
        return out

    def rhs(t, y):
        az = Om * t
        u_t = lambda x: Om * R * (x + mu * np.sin(az))  # noqa: E731
        xs = min(max(-mu * np.sin(az), 0.0), 1.0)
        c_a = rho * b * a0 * R**3 * integral(lambda x: sec(u_t(x)) * _cantilever(x) ** 2, xs)
        k_a = rho * b * a0 * R**2 * mu * Om * R * np.cos(az) * integral(
            lambda x: sec(u_t(x)) * _cantilever(x, 1) * _cantilever(x), xs)
        Y = y.reshape(2, 2)
        return np.array([Y[1], -((c_g + c_a) * Y[1] + (k_g + k_a) * Y[0]) / m_g]).ravel()

    sol = solve_ivp(rhs, (0.0, 2 * np.pi / Om), np.eye(2).ravel(), rtol=1e-11, atol=1e-13, method="DOP853")
    return np.linalg.eigvals(sol.y[:, -1].reshape(2, 2))


def _one_flap_mode_case(mu, NN):
    # the paper's blade rotating, root on the axis, reduced to its first flap mode: a
    # torsion 1e4 times stiffer, no mass offset, no gravity; quasi-steady-like ONERA
    # elements (lam = 1e3: Gamma follows a0 w_n within t_T / lam; no apparent mass)
    c = jb.default_case(n_flap=1, n_torsion=1, n_elements=NN, lam=1e3, s=0.0, s_m=0.0, delta=0.0)
    bl = dataclasses.replace(c.blade, e=0.0, GJ=c.blade.GJ * 1e4, K_phi=c.blade.K_phi * 1e4, g=0.0)
    return rotor_case(dataclasses.replace(c, blade=bl, rotor=Rotor(speed=OMEGA_R, hub_radius=0.0, advance_ratio=mu)))


@jax.jit
def _monodromy(rc):
    s = onera_system(rc)
    pm = discretize_periodic(s, rc.flow, 1.0 / 800, 100)
    E, _ = jax.lax.scan(lambda E, P: (P @ E, None), jnp.eye(s.layout.n), pm.Phi)
    return E, s.M[0, 0], s.C[0, 0], s.K[0, 0]


def _flap_exponent(rc):
    # the flap pair: the multipliers whose eigenvectors have a part in [Wdot, W] (the
    # others, torsion and Gamma, have none to 1e-10; Gamma's m/s dominate the norm); and
    # the flap's structural m, c, k
    E, m, c, k = _monodromy(rc)
    w, V = np.linalg.eig(np.asarray(E))
    weight = np.sum(np.abs(V[:2]) ** 2, axis=0) / np.sum(np.abs(V) ** 2, axis=0)
    pair = w[np.argsort(-weight)[:2]]
    assert np.sort(weight)[-2] > 1e6 * np.sort(weight)[-3]
    return pair, float(m), float(c), float(k)


@pytest.mark.slow
def test_flap_floquet_with_reversed_flow_against_own_model():
    """The first flap mode's Floquet exponent with the root on the axis at mu_R = 0.1,
    0.2, 0.3, 0.4, 0.5 (the reversed-flow circle up to half the blade) against the single-mode
    model above. Match conditions: one flap mode, torsion frozen, quasi-steady lift;
    the structural m, c, k are jaxblade's (the rotating structure is checked
    elsewhere; m is checked here against m R^3 int psi^2). jaxblade's elements carry the
    midpoint rule (second order in 1/NN, the sign switching at the midpoints), so the
    exponent at NN = 8 and 16 is Richardson-extrapolated: the extrapolation matches the
    own model to 2e-4 (seen: 5e-5 at NN 16/32), the errors fall 3.5-4.5 fold from 8 to
    16, and the own model without the reversed-flow section (U_T for |U_T|) is off by
    more than the tolerance at mu_R = 0.4 (seen: 5e-4) and more than 1e-3 at 0.5 (1.8e-3)
    -- so the test tells the two apart. Slow: two monodromy compiles (NN = 8, 16) and
    five advance ratios (a few seconds each once compiled)."""
    T = 2 * np.pi / OMEGA_R
    for mu in (0.1, 0.2, 0.3, 0.4, 0.5):
        ex = {}
        for NN in (8, 16):
            rc = _one_flap_mode_case(mu, NN)
            pair, m, c, k = _flap_exponent(rc)
            ex[NN] = np.log(np.abs(pair[0])) / T
        bl, R = rc.blade, float(rc.blade.R)
        x, w = np.polynomial.legendre.leggauss(40)
        assert abs(float(bl.m) * R**3 * np.sum(0.5 * w * _cantilever(0.5 * x + 0.5) ** 2) / m - 1) < 1e-12
        args = (mu, OMEGA_R, R, float(rc.flow.rho), float(bl.b), float(rc.onera.a0), m, c, k)
        own = np.log(np.abs(_own_flap_multipliers(*args)[0])) / T
        rich = (4 * ex[16] - ex[8]) / 3
        assert abs(rich / own - 1) < 2e-4, (mu, ex, rich, own)
        assert 3.5 < (ex[8] - own) / (ex[16] - own) < 4.5, (mu, ex, own)
        if mu >= 0.4:
            lin = np.log(np.abs(_own_flap_multipliers(*args, reversed_flow=False)[0])) / T
            assert abs(lin / own - 1) > (1e-3 if mu == 0.5 else 2e-4), (mu, lin, own)


def test_momentum_inflow():
    # hover: lambda = sqrt(C_T/2); forward flight: lambda = C_T / (2 sqrt(mu^2 + lambda^2))
    assert abs(float(inflow_ratio(Rotor(speed=1.0, thrust_coefficient=0.008))) - math.sqrt(0.004)) < 1e-15
    lam = float(inflow_ratio(Rotor(speed=1.0, advance_ratio=0.2, thrust_coefficient=0.008)))
    assert abs(lam - 0.008 / (2 * math.hypot(0.2, lam))) < 1e-15
    assert 0.008 / (2 * 0.2) > lam > 0.0


def test_limits_refused_before_compile():
    # every rotor method models reversed flow (the classical ones too: tests/systems/test_classical_rotor.py)
    # up to mu_R = MAX_ADVANCE_RATIO and refuses above, naming the range
    c = jb.default_case()
    rc = dataclasses.replace(c, rotor=Rotor(speed=OMEGA_R, hub_radius=0.0, advance_ratio=0.2))
    with pytest.raises(InputError, match=r"Rotor.advance_ratio.*0.55.*\[0, 0.5\]"):
        classical_exact_variance(dataclasses.replace(rc, rotor=dataclasses.replace(rc.rotor, advance_ratio=0.55)))
    assert MAX_ADVANCE_RATIO == 0.5
    for method in jb.api.ROTOR_METHODS:
        with pytest.raises(InputError, match=r"Rotor.advance_ratio.*0.55.*\[0, 0.5\]"):
            jb.variance(dataclasses.replace(rc, rotor=dataclasses.replace(rc.rotor, advance_ratio=0.55)), method)
    with pytest.raises(InputError, match="Rotor.speed"):
        jb.variance(dataclasses.replace(c, rotor=Rotor(speed=0.0)), "onera-exact")
    assert set(jb.api.ROTATIONAL_METHODS) == set(jb.api.ROTOR_METHODS)  # every method takes the field
    with pytest.raises(InputError, match="Classical.gust_force"):  # the classical forward flight's own limit
        classical_exact_variance(dataclasses.replace(rotor_case_of(), classical=jb.Classical(gust_force="u2")))
    with pytest.raises(InputError, match="discrete_dt"):  # the rotational field: onera-exact's continuous route
        jb.variance(rotor_case_of(turbulence="rotational"), "onera-exact", discrete_dt=1 / 800)
    with pytest.raises(InputError, match="u_eta_rms_ratio"):
        jb.variance(rotor_case_of(case=dict(u_eta_rms_ratio=0.05)), "onera-mc")
    # the reference stream of the matched nonrotating simulation
    f = rotor_flow(rotor_case_of(mu=0.2))
    assert abs(float(f.u0) - OMEGA_R * 0.75 * (HUB + float(c.blade.R))) < 1e-12
    assert abs(float(f.mu) - 0.2 / 0.75) < 1e-15


SHAPED_BINS, SHAPED_F_HI = 2, 20.0
#: a table of the gust velocity's PSD, (Hz, (m/s)^2/Hz), linear: exact at the bin centres
W_TABLE = (np.array([0.0, SHAPED_F_HI]), np.array([0.02, 0.06]))


def _shaped_base():
    return rotor_case_of(mu=0.2, case=dict(n_flap=1, n_torsion=1, n_elements=2, n_bins=SHAPED_BINS,
                                           f_hi_hz=SHAPED_F_HI))


def _table_gust(u0):
    return Gust(**alpha_spectrum_fields("table", u0=u0, f_hi_hz=SHAPED_F_HI, n_bins=SHAPED_BINS, table=W_TABLE))


def test_body_fixed_gust_angle_is_w_G_over_U_ref():
    """rotor_case's Gust: alpha_G = w_G / U_ref per bin (U_ref = Omega_R 0.75 R_tip computed
    here), from a table of w_G turned into alpha_G at any Flow u0; a flat angle spectrum
    kept as given; a second rotor_case changes nothing."""
    base = _shaped_base()
    u_ref = OMEGA_R * 0.75 * (HUB + float(base.blade.R))
    f_i = (np.arange(SHAPED_BINS) + 0.5) * SHAPED_F_HI / SHAPED_BINS
    for u0 in (10.0, 40.0):
        rc = rotor_case(dataclasses.replace(base, flow=Flow(u0=u0), gust=_table_gust(u0)))
        np.testing.assert_allclose(np.asarray(rc.gust.alpha_psd), np.interp(f_i, *W_TABLE) / u_ref**2, rtol=1e-14)
        again = rotor_case(rc).gust
        np.testing.assert_array_equal(np.asarray(again.alpha_psd), np.asarray(rc.gust.alpha_psd))
        assert again.alpha_band_variance == rc.gust.alpha_band_variance
    flat = rotor_case(dataclasses.replace(base, flow=Flow(u0=10.0)))
    assert flat.gust is base.gust


@pytest.mark.slow
def test_body_fixed_shaped_gust_is_the_given_w_G():
    """A body-fixed rotor case with a tabulated spectrum of the gust velocity w_G: the
    blade meets w_G itself (w_G = U_ref alpha_G in the load), whatever the Flow's u0 at
    which the table was turned into alpha_G = w_G / u0 (before: the w_G spectrum scaled
    by (U_ref / u0)^2, 16x apart between u0 = 10 and 40 m/s). Against an independent
    case: the flat angle spectrum alpha_G = G_w(f_i) / U_ref^2 per bin, U_ref = Omega_R
    0.75 R_tip computed here. Slow: two compiles of the rotor's onera-exact (the
    spectrum's name is static), 130 s on the loaded 2-core machine (2026-12-24)."""
    base = _shaped_base()
    f_i = (np.arange(SHAPED_BINS) + 0.5) * SHAPED_F_HI / SHAPED_BINS

    def run(gust, u0):
        return jb.variance(dataclasses.replace(base, flow=Flow(u0=u0), gust=gust), "onera-exact", n_azimuth=8)

    shaped = [run(_table_gust(u0), u0) for u0 in (10.0, 40.0)]
    u_ref = OMEGA_R * 0.75 * (HUB + float(base.blade.R))
    ref = run(Gust(alpha_psd=np.interp(f_i, *W_TABLE) / u_ref**2, f_hi_hz=SHAPED_F_HI, n_bins=SHAPED_BINS), 23.0)
    for r in shaped:
        for k in ("var_w", "var_phi"):
            np.testing.assert_allclose(getattr(r, k), getattr(ref, k), rtol=1e-12, atol=0, err_msg=k)
