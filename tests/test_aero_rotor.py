"""The ONERA blade in forward flight (a Case with a Rotor; docs/model.md "Forward flight").

Checks: the paper's case untouched by the rotor machinery; the monomial expansion of the
load Jacobian exact; hover (mu_R = 0) gives a variance independent of azimuth; the
rigid-blade flap damping in hover against the Lock-number result; Floquet stability of
a forward-flight case by two integrators; the Monte Carlo within 3 standard errors of
the exact method in forward flight; gradients w.r.t. the rotor against finite
differences; the limits refused before any compile.
"""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade as jb
from jaxblade.aero.rotor import MAX_ADVANCE_RATIO, element_speeds, inflow_ratio, rotor_case, rotor_flow
from jaxblade.errors import InputError
from jaxblade.mc.sums import bin_samples
from jaxblade.params import Rotor
from jaxblade.periodic.exact import classical_exact_variance, onera_multipliers
from jaxblade.periodic.floquet import multipliers_of_maps
from jaxblade.integrate.discretize import discretize_periodic
from jaxblade.structure.shapes import flap_roots, flap_shape, modal_basis
from jaxblade.systems.onera import FF_UPWASH, forward_flight_jacobian, forward_flight_system, onera_system
from jaxblade.systems.strip import blade_strip

OMEGA_R = 2 * math.pi * 8.0  # rad/s: the paper's 8 Hz pulsation as a rotation
HUB = 0.25  # m: R_tip = 0.75 m for the paper's 0.5 m blade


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


def test_monomial_expansion_exact():
    # J(U, Udot) = J0 + U J1 + U^2 J2 + U Udot J3 + Udot J4 equals the load Jacobian
    # evaluated directly at any stream (the expansion of U_l = c_l + U is exact)
    rc = rotor_case(rotor_case_of(mu=0.25, cyclic_cos=0.01))

    @jax.jit
    def both(rc, U, Ud):
        strip = blade_strip(rc)
        NN = rc.sizes.n_elements
        slope = modal_basis(rc.blade, rc.sizes).flap((jnp.arange(NN) + 0.5) / NN, deriv=1)
        a_l, c_l = element_speeds(rc)
        direct = forward_flight_jacobian(strip, rc.onera, slope, c_l, strip.b / a_l, rc.flow.u0, OMEGA_R, U, Ud)
        return forward_flight_system(rc).jacobian(U, Ud), direct

    for U, Ud in ((31.0, 0.0), (17.3, -250.0), (40.2, 400.0)):
        J, direct = both(rc, U, Ud)
        rel = float(jnp.max(jnp.abs(J - direct)) / jnp.max(jnp.abs(direct)))
        assert rel < 1e-13, (U, Ud, rel)
        # the body-fixed gust column is U_ref times the sum of the element upwash columns
        # (the per-element hook a rotationally sampled field uses)
        n, nf, NN = rc.sizes.n_state, rc.sizes.n_flap, rc.sizes.n_elements
        up = J[:, n + nf + FF_UPWASH: n + nf + FF_UPWASH + NN].sum(axis=1)
        assert float(jnp.max(jnp.abs(J[:, -1] - rc.flow.u0 * up))) <= 1e-13 * float(jnp.max(jnp.abs(J[:, -1])))


def test_hover_variance_independent_of_azimuth():
    # mu_R = 0, body-fixed turbulence: the system is time-invariant, the variance constant
    rc = rotor_case_of(mu=0.0, case=dict(n_bins=4, f_hi_hz=20.0))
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
    # the multipliers of the forward-flight system (mu_R = 0.3, the limit): the RK4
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
    rc = rotor_case_of(mu=0.25, cyclic_sin=math.radians(-2), case=dict(n_bins=10, f_hi_hz=20.0))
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
    # api.variance, against central differences
    c = rotor_case_of(mu=0.2, case=dict(n_bins=6, f_hi_hz=12.0))

    def peak(speed, mu):
        rot = dataclasses.replace(c.rotor, speed=speed, advance_ratio=mu)
        r = jb.variance(dataclasses.replace(c, rotor=rot), "onera-exact", n_azimuth=8, steps_per_azimuth=25)
        return jnp.max(r.var_w)

    g = jax.grad(peak, argnums=(0, 1))(OMEGA_R, 0.2)
    f = jax.jit(peak)
    for i, (x0, h) in enumerate(((OMEGA_R, 1e-3), (0.2, 1e-5))):
        args = [OMEGA_R, 0.2]
        args[i] = x0 + h
        fp = float(f(*args))
        args[i] = x0 - h
        fm = float(f(*args))
        fd = (fp - fm) / (2 * h)
        assert abs(float(g[i]) / fd - 1) < 1e-5, (i, float(g[i]), fd)


def test_momentum_inflow():
    # hover: lambda = sqrt(C_T/2); forward flight: lambda = C_T / (2 sqrt(mu^2 + lambda^2))
    assert abs(float(inflow_ratio(Rotor(speed=1.0, thrust_coefficient=0.008))) - math.sqrt(0.004)) < 1e-15
    lam = float(inflow_ratio(Rotor(speed=1.0, advance_ratio=0.2, thrust_coefficient=0.008)))
    assert abs(lam - 0.008 / (2 * math.hypot(0.2, lam))) < 1e-15
    assert 0.008 / (2 * 0.2) > lam > 0.0


def test_limits_refused_before_compile():
    # reversed flow at an element: mu_R R_tip >= r of the innermost element midpoint
    c = jb.default_case()
    rc = dataclasses.replace(c, rotor=Rotor(speed=OMEGA_R, hub_radius=0.0, advance_ratio=0.2))
    with pytest.raises(InputError, match="Rotor.advance_ratio.*0.2.*reverses"):
        jb.variance(rc, "onera-exact")
    with pytest.raises(InputError, match=f"Rotor.advance_ratio.*0.35.*<= {MAX_ADVANCE_RATIO}"):
        jb.variance(rotor_case_of(mu=0.35), "onera-exact")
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
