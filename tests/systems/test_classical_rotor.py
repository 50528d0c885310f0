"""The classical blade in forward flight (a Case with a Rotor; jaxblade.systems.classical,
docs/model.md "Forward flight: the classical blade").

Checks: the rotor section is the paper's classical section at the station's own stream
(same Jacobian columns; the collective's q_det is the paper's (u0 + u_r1) theta0); the
refusals before any compile; classical-exact against classical-tf in forward flight;
hover gives a variance independent of azimuth; far out on the hub (the span-varying part
of the stream negligible), the rotor is the nonrotating pulsating-stream result; beside
the ONERA forward flight on the paper's rotating blade; gradients w.r.t. the rotor
against central differences.
"""

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade as jb
from jaxblade.aero.classical import pulsation_through_c
from jaxblade.aero.functions import sears, theodorsen
from jaxblade.aero.rotor import pitch, rotor_flow
from jaxblade.systems.build import rotor_case
from jaxblade.api import ROTATIONAL_METHODS, ROTOR_METHODS
from jaxblade.errors import InputError
from jaxblade.params import Classical, Rotor
from jaxblade.periodic.exact import classical_variance_curves
from jaxblade.periodic.responses import bin_weights, variance_from_responses
from jaxblade.periodic.steady import periodic_steady_state
from jaxblade.periodic.stepcount import periodic_grid
from ..aero.test_rotor import assert_rotor_gradients
from jaxblade.systems.classical import (ROTOR_SECTION_INPUTS, SECTION_INPUTS, bin_table, rotor_section_jacobian,
                                        section_jacobian, station_radii)
from jaxblade.systems.build import bin_aero, classical_system

OMEGA_R = 2 * math.pi * 8.0  # rad/s: the paper's 8 Hz pulsation as a rotation
HUB = 0.25  # m: R_tip = 0.75 m for the paper's 0.5 m blade
SMALL = dict(n_flap=2, n_torsion=1, n_quad=24, n_bins=4, f_hi_hz=16.0)


@functools.lru_cache(maxsize=None)
def _base(**over):
    return jb.default_case(**{**SMALL, **over})


def rotor_case_of(mu=0.2, case=None, **kw):
    c = _base(**(case or {}))
    kw = {**dict(speed=OMEGA_R, hub_radius=HUB, advance_ratio=mu, inflow_ratio=0.03,
                 collective=math.radians(4.0)), **kw}
    return dataclasses.replace(c, rotor=Rotor(**kw))


@pytest.mark.slow
def test_section_is_the_paper_section_at_the_station_stream():
    # no pitch, no radial flow: the rotor section's columns are section_jacobian's at
    # u0 = a_s (the station's mean), U = U_s, the gust scaled by U_ref / a_s (w_G = U_ref alpha_G)
    b, a, rho = 0.04, -0.4, 1.225
    a_s = jnp.array([12.0, 20.0, 31.0])
    u_ref, us, Om = 18.0, 2.5, OMEGA_R
    t = 0.013
    U = u_ref + us * math.sin(Om * t)
    Ud = us * Om * math.cos(Om * t)
    C_Om, C, S = theodorsen(Om * b / a_s), theodorsen(60.0 * b / a_s), sears(60.0 * b / a_s)
    u_r2 = pulsation_through_c(u_ref, us / u_ref, Om, t, C_Om)
    J = jax.jit(rotor_section_jacobian)(b, a, rho, 2 * math.pi, a_s, u_ref, us, Om, U, Ud, u_r2, 0.0 * a_s, C, 60.0,
                                        S, 60.0, 0.0)
    sec = jax.jit(section_jacobian)
    Jp = sec(b, a, rho, a_s, a_s - u_ref + U, Ud, 0.0, u_r2, C, 60.0, S, 60.0)
    Jnc = sec(b, a, rho, a_s, a_s - u_ref + U, Ud, 0.0, u_r2, 0.0 * C, 60.0)  # C = 0: no circulation
    for k in ("w", "phi", "w_dot", "phi_dot", "w_ddot", "phi_ddot"):
        np.testing.assert_allclose(J[..., ROTOR_SECTION_INPUTS.index(k)], Jp[..., SECTION_INPUTS.index(k)],
                                   rtol=1e-14, atol=1e-14 * float(jnp.max(jnp.abs(Jp))))
    for k in ("alpha_g", "alpha_g_dot"):
        np.testing.assert_allclose(J[..., ROTOR_SECTION_INPUTS.index(k)],
                                   Jp[..., SECTION_INPUTS.index(k)] * u_ref / a_s, rtol=1e-14)
    # the pitch theta enters the apparent mass as phi does (a rigid rotation of the section)
    for kr, kp in (("theta_dot", "phi_dot"), ("theta_ddot", "phi_ddot")):
        np.testing.assert_allclose(J[..., ROTOR_SECTION_INPUTS.index(kr)], Jnc[..., SECTION_INPUTS.index(kp)],
                                   rtol=1e-14, atol=1e-14 * float(jnp.max(jnp.abs(Jnc))))


@pytest.mark.slow
def test_collective_normal_velocity_is_the_papers():
    # collective only, no inflow: q_det = (a_s + u_r1) theta0 at every station, the
    # paper's (u0 + u_r1) theta0 with u_r1 = C(k_Om)[u_s sin psi] at the station's k_Om
    c = rotor_case_of(mu=0.2, inflow_ratio=0.0)
    sys = jax.jit(classical_system)(c)
    th0 = float(c.rotor.collective)
    ts = jnp.array([0.0, 0.01, 0.07])
    st = sys.stream
    u_r1 = pulsation_through_c(sys.u0, st.flow.mu, sys.Om, ts[:, None], sys.C_Om)
    np.testing.assert_allclose(jax.jit(jax.vmap(st.q_det))(ts), (st.a_s + u_r1) * th0, rtol=1e-14)
    np.testing.assert_allclose(st.a_s, OMEGA_R * station_radii(c), rtol=1e-15)
    # cyclic pitch: q_det is C, harmonic by harmonic, on U_s theta + b (1/2 - a) thetadot
    # formed on a grid (the product's 0, 1, 2 Omega_R harmonics by FFT), at the tip station
    c2 = rotor_case_of(mu=0.2, inflow_ratio=0.0, collective=0.01, cyclic_cos=0.02, cyclic_sin=-0.015)
    s2 = jax.jit(classical_system)(c2)
    n = 64
    ts = jnp.asarray(float(s2.T) * np.arange(n) / n)
    q = np.asarray(jax.jit(jax.vmap(s2.stream.q_det))(ts))[:, -1]
    th, thd = pitch(c2.rotor, ts)
    U_s = float(s2.stream.a_s[-1]) + float(s2.us) * np.sin(float(s2.Om) * np.asarray(ts))
    e = float(c2.blade.b) * (0.5 - float(c2.blade.a))
    x = np.fft.rfft(U_s * np.asarray(th) + e * np.asarray(thd))
    Cn = np.array([1.0, complex(s2.C_Om[-1]), complex(s2.stream.C_2Om[-1])])
    np.testing.assert_allclose(np.fft.rfft(q)[:3], Cn * x[:3], rtol=1e-12, atol=1e-12 * np.max(np.abs(x)))
    assert np.max(np.abs(x[3:])) < 1e-12 * np.max(np.abs(x))  # nothing above 2 Omega_R
    assert abs(x[2]) > 0.01 * abs(x[1])  # the second harmonic (u_s sin psi times the cyclic) is there


def test_rotor_methods_and_refusals():
    assert "classical-exact" in ROTOR_METHODS and "classical-tf" in ROTOR_METHODS
    c = rotor_case_of()
    with pytest.raises(InputError, match="Classical.gust_force.*u2"):
        jb.variance(dataclasses.replace(c, classical=Classical(gust_force="u2")), "classical-exact")
    # the rotationally sampled field is taken too (tests/periodic/test_classical_rotational.py)
    assert "classical-exact" in ROTATIONAL_METHODS and "classical-tf" in ROTATIONAL_METHODS
    with pytest.raises(InputError, match="u_eta_rms_ratio"):
        jb.variance(rotor_case_of(case=dict(u_eta_rms_ratio=0.05)), "classical-tf")
    with pytest.raises(InputError, match="Rotor.advance_ratio.*0.55"):
        jb.variance(rotor_case_of(mu=0.55), "classical-exact")


def test_reversed_flow_station_closed_form():
    # a station in reversed flow (U_s < 0, sign -1) against the closed form of the
    # reversed-flow section (Johnson, Rotorcraft Aeromechanics, 2013, the section loads in
    # reversed flow; docs/model.md "The classical blade in reversed flow"): steady (C = 1,
    # Udot = 0), a pitch theta through q_det = U_s theta and a flap rate wdot, the lift
    # a_c rho b (U_s |U_s| theta - |U_s| wdot), acting at the three-quarter chord,
    # M_ea = b (a - 1/2) L; the forward station (sign 1) a_c rho b (U_s^2 theta - U_s wdot)
    # at the quarter chord, b (a + 1/2) L. The flap damping a_c rho b |U_s| is positive on both.
    b, a, rho, a_c = 0.04, -0.4, 1.225, 5.9
    a_s = jnp.array([3.0, 30.0])
    u_ref, us, Om, U = 18.0, 6.0, OMEGA_R, 12.5  # U_s = a_s - u_ref + U = -2.5, 24.5 m/s
    U_s = np.asarray(a_s) - u_ref + U
    sign = jnp.sign(jnp.asarray(U_s))
    one = jnp.ones(2, complex)
    J = jax.jit(rotor_section_jacobian)(b, a, rho, a_c, a_s, u_ref, us, Om, U, 0.0, 0.0 * a_s, 0.0 * a_s, one, 0.0,
                                        one, 0.0, 1.0, sign)
    th, wd = 0.05, 0.7
    L = np.asarray(J[0, :, ROTOR_SECTION_INPUTS.index("q_det")] * U_s * th + J[0, :, ROTOR_SECTION_INPUTS.index("w_dot")] * wd)
    M = np.asarray(J[1, :, ROTOR_SECTION_INPUTS.index("q_det")] * U_s * th + J[1, :, ROTOR_SECTION_INPUTS.index("w_dot")] * wd)
    L_cf = a_c * rho * b * (U_s * np.abs(U_s) * th - np.abs(U_s) * wd)
    np.testing.assert_allclose(L, L_cf, rtol=1e-14)
    np.testing.assert_allclose(M, b * (a + 0.5 * np.sign(U_s)) * L_cf, rtol=1e-14)
    assert np.all(np.asarray(J[0, :, ROTOR_SECTION_INPUTS.index("w_dot")]) < 0)  # damped in both directions
    # the forward formula at the reversed station would excite the flap (the linear U)
    Jf = jax.jit(rotor_section_jacobian)(b, a, rho, a_c, a_s, u_ref, us, Om, U, 0.0, 0.0 * a_s, 0.0 * a_s, one, 0.0,
                                         one, 0.0, 1.0, jnp.ones(2))
    assert float(Jf[0, 0, ROTOR_SECTION_INPUTS.index("w_dot")]) > 0


@pytest.mark.slow
def test_bin_tables_with_reversed_stations():
    """The classical system, its bin tables and the direct A(t), B(t) compiled once each, at
    the smallest sizes (2+1 modes, 2 bins): 15 s alone (45 compiles; 33 s and 447 compiles
    when the set-up ran eagerly)."""
    # the root on the axis at mu_R = 0.3: inboard stations in reversed flow near psi = 270
    # deg. bin_table's projected reversed-flow part against the system evaluated directly
    # (sys.A, sys.b_gust: every station's sign taken in its own Jacobian)
    # (each step below under jit: called eagerly, its operations compiled one by one)
    c = rotor_case_of(mu=0.3, hub_radius=0.0)
    sys = classical_system(c)
    bins = jax.jit(bin_aero)(c, jnp.array([3.0, 11.0]))
    T = float(sys.T)
    ts = T * jnp.array([0.0, 0.25, 0.7, 0.75, 0.8])
    n_rev = [int(n) for n in jax.jit(jax.vmap(lambda t: jnp.sum(sys.stream.at(t)[-1] < 0)))(ts)]
    assert n_rev[0] == n_rev[1] == 0 and min(n_rev[2:]) > 0, n_rev
    A, bg = jax.jit(lambda s, b, t: jax.vmap(bin_table(s, b, t))(b))(sys, bins, ts)
    A_of = jax.jit(lambda t, bi: sys.A(t, bi.C, bi.omega))
    b_of = jax.jit(lambda t, bi: sys.b_gust(t, bi))
    for i in range(bins.omega.shape[0]):
        bi = jax.tree_util.tree_map(lambda x: x[i], bins)
        for j, t in enumerate(ts):
            Ad, bd = A_of(t, bi), b_of(t, bi)
            np.testing.assert_allclose(A[i, j], Ad, rtol=0, atol=1e-13 * float(jnp.max(jnp.abs(Ad))))
            np.testing.assert_allclose(bg[i, j], bd, rtol=0, atol=1e-13 * float(jnp.max(jnp.abs(bd))))
    # and the reversed flow is in them: the forward-flow formula at t = 0.75 T differs
    J = jax.jit(lambda s, t, C, om: s.section(t, C, om))(sys, ts[3], bins.C[0], bins.omega[0])
    Jf = jax.jit(lambda s, t, C, om: s.section_at(s.stream.forward(s.stream.at(t)), C, om))(
        sys, ts[3], bins.C[0], bins.omega[0])
    assert float(jnp.max(jnp.abs(J - Jf))) > 0.1 * float(jnp.max(jnp.abs(J[:, 0])))


@pytest.mark.slow
def test_reversed_flow_exact_against_time_frequency_and_onera():
    """About 3 min on 2 cores under load: classical-exact, classical-tf and onera-exact at 2+1
    modes, 4 bins, 400 steps a period (the step count the forward-flight check needs for its
    bound); classical-exact and classical-tf (tol 1e-9) are the programs that check compiles."""
    # the root on the axis at mu_R = 0.3 (the reversed-flow circle reaches 0.3 R): two
    # methods of ours on the same classical system, as at mu_R = 0.25 above (measured: 2.4e-8
    # (var_w), 7.6e-8 (var_phi) of the peak at 400 steps), and beside the ONERA forward flight
    # (the same stream and reversed-flow treatment, the other section model): measured peak
    # sigma_w^2 classical 2.486e-7, ONERA 2.808e-7 (ONERA / classical 1.13), peak sigma_phi^2
    # 6.07e-7 and 8.61e-7 (1.42), as the two models differ on the nonrotating blade
    # (docs/model.md "Classical beside ONERA": 1.09 / 1.35 on the paper's case)
    c = rotor_case_of(mu=0.3, hub_radius=0.0)
    ex = jb.variance(c, "classical-exact", n_azimuth=10, steps_per_azimuth=40)
    tf = jb.variance(c, "classical-tf", n_azimuth=10, tol=1e-9, steps_per_azimuth=40)
    for a, b in ((tf.var_w, ex.var_w), (tf.var_phi, ex.var_phi), (tf.var_wdot, ex.var_wdot)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-6 * np.max(b))
    on = jb.variance(c, "onera-exact", n_azimuth=10, steps_per_azimuth=40)
    rw = np.max(on.var_w) / np.max(ex.var_w)
    rp = np.max(on.var_phi) / np.max(ex.var_phi)
    print("ONERA / classical peak var_w, var_phi:", rw, rp, "Floquet growth (1/s):",
          ex.info["floquet_growth_rate_per_s"], on.info["floquet_growth_rate_per_s"])
    assert 1.0 < rw < 1.3 and 1.2 < rp < 1.6
    assert ex.info["floquet_growth_rate_per_s"] < 0 and on.info["floquet_growth_rate_per_s"] < 0


@pytest.mark.slow
def test_exact_against_time_frequency_in_forward_flight():
    # two methods of ours on the same forward-flight system (mu_R = 0.25, collective,
    # cyclic pitch and inflow): the settling tolerance 1e-9 plus the error of the
    # time-frequency method's real-time RK4. Measured: at the default 200 steps a
    # period the largest difference is 2.8e-7 (var_w), 1.5e-6 (var_phi) of the peak; at
    # 400 steps 1.9e-8 and 9.4e-8 (15.4 times less: RK4's fourth order), where the exact
    # method moves by 4e-9. So at 400 steps, the bound of the nonrotating check (1e-6).
    c = rotor_case_of(mu=0.25, cyclic_cos=0.01, cyclic_sin=-0.02)
    ex = jb.variance(c, "classical-exact", n_azimuth=10, steps_per_azimuth=40)
    tf = jb.variance(c, "classical-tf", n_azimuth=10, tol=1e-9, steps_per_azimuth=40)
    assert tf.info["cycles_to_settle_max"] > 3 and ex.info["rotor"]["inflow_ratio"] == 0.03
    for a, b in ((tf.var_w, ex.var_w), (tf.var_phi, ex.var_phi), (tf.var_wdot, ex.var_wdot)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-6 * np.max(b))
    assert np.ptp(ex.var_w) / np.mean(ex.var_w) > 0.05  # the variance does vary with azimuth here
    np.testing.assert_array_equal(tf.mean_w, ex.mean_w)  # one mean response
    assert np.ptp(ex.mean_w) > 0.1 * np.mean(np.abs(ex.mean_w)) > 0  # the cyclic pitch and stream move it


@pytest.mark.slow
def test_hover_variance_independent_of_azimuth():
    # mu_R = 0, body-fixed turbulence: the gust system is time-invariant (the cyclic
    # pitch is an input only), the variance constant; the mean follows the pitch. (The
    # forward-flight checks' sizes: their compiled program.)
    c = rotor_case_of(mu=0.0, cyclic_cos=0.02)
    r = jb.variance(c, "classical-exact", n_azimuth=10, steps_per_azimuth=40)
    for v in (r.var_w, r.var_phi):
        assert np.all(v > 0)
        assert np.ptp(v) / np.mean(v) < 1e-10
    assert np.ptp(r.mean_w) > 0.05 * np.mean(np.abs(r.mean_w))


def _radial_free_curves(case, n_azimuth, spa):
    """classical_exact_responses' steady state, on the rotor system without its radial
    flow (radial=False, not a user option), or on the nonrotating system."""
    case = rotor_case(case)
    sys = classical_system(case, radial=False)  # (radial: a rotor stream's only)

    def one(bi):
        ss = periodic_steady_state(lambda t: sys.A(t, bi.C, bi.omega), lambda t: sys.b_gust(t, bi), bi.omega, sys.T,
                                   n_azimuth * spa, n_out=n_azimuth, t0=0.0)
        ts = sys.T * jnp.arange(n_azimuth) / n_azimuth
        return (ss.p @ sys.outputs.T.astype(ss.p.dtype)) * jnp.exp(1j * bi.omega * ts)[:, None]

    return variance_from_responses(jax.vmap(one)(bin_aero(case)), bin_weights(case))


@pytest.mark.slow
def test_far_hub_limit_is_the_pulsating_stream():
    # The hub h = 20 and 40 blade lengths out, the structure at rest (stiffening False),
    # the blade's midspan meeting u_mid = 20 m/s on average and u_s = 0.2 u_mid: the
    # stations' streams are u_mid (1 + O(R/h)) + u_s sin psi, so without the radial
    # flow the rotor is the nonrotating pulsating stream (u0 = u_mid, mu = 0.2, Omega
    # = Omega_R) to O(R/h), its gust input in the ratio U_ref / u_mid (the rotor's
    # body-fixed gust lift a_c rho b U_s U_ref S alpha_G against the paper's
    # a_c rho b U u0 S alpha_G). (rotor_flow's 0.75 R_tip lies far inboard of the blade
    # out there, at 0.75 of its speed, so the stream is matched at the midspan.)
    c0 = _base(n_bins=3, f_hi_hz=12.0)
    R = float(c0.blade.R)
    u_mid = 20.0

    def rotor_at(ratio):
        hub = ratio * R
        speed = u_mid / (hub + R / 2)
        mu_R = 0.2 * u_mid / (speed * (hub + R))
        return dataclasses.replace(c0, rotor=Rotor(speed=speed, hub_radius=hub, advance_ratio=mu_R, stiffening=False))

    # one step count for both hubs, the finer one's (the farther hub's longer period):
    # each program compiled once
    spa = max(periodic_grid(rotor_case(rotor_at(ratio)), 8) for ratio in (20.0, 40.0))
    f = jax.jit(_radial_free_curves, static_argnums=(1, 2))
    errs, radial = [], []
    for ratio in (20.0, 40.0):
        rc = rotor_at(ratio)
        sim = dataclasses.replace(c0, flow=dataclasses.replace(rotor_flow(rc), u0=u_mid, mu=0.2))
        vr, vs = f(rc, 8, spa), f(sim, 8, spa)
        g2 = (float(rotor_flow(rc).u0) / u_mid) ** 2
        e = [np.max(np.abs(np.asarray(vr[k]) - g2 * np.asarray(vs[k]))) / np.max(g2 * np.asarray(vs[k]))
             for k in ("var_w", "var_phi")]
        errs.append(e)
        full = jax.jit(classical_variance_curves, static_argnames=("n_azimuth", "steps_per_azimuth"))(
            rc, n_azimuth=8, steps_per_azimuth=spa)
        radial.append(np.max(np.abs(np.asarray(full["var_w"]) / np.asarray(vr["var_w"]) - 1)))
    errs = np.array(errs)
    print("far hub: rel. difference (var_w, var_phi) at h/R = 20, 40:", errs.tolist(),
          "; radial flow's effect on var_w:", radial)
    assert np.all(errs[0] < 0.1)
    # first order in R/h: doubling h halves the difference
    assert np.all((errs[0] / errs[1] > 1.6) & (errs[0] / errs[1] < 2.4)), errs
    # the radial flow u_s cos psi w' does not vanish out there (u_s = 0.2 u_mid on the flap slope)
    assert min(radial) > 10 * np.max(errs[1])


@pytest.mark.slow
def test_gradients_against_finite_differences():
    # d(peak var_w)/d(Rotor.speed) and /d(Rotor.advance_ratio) by jax.grad through
    # api.variance (classical-exact, traced), against central differences
    assert_rotor_gradients(rotor_case_of(mu=0.2, case=dict(n_bins=3, f_hi_hz=12.0)), "classical-exact")


@pytest.mark.slow
def test_beside_onera_on_the_paper_rotating_blade():
    """Over 60 s on 2 cores: four exact runs of the example at its own mode count, 25 bins
    (the comment below says why coarser bins do not show the fact)."""
    # The paper's blade rotating (examples/rotating_paper_blade.toml, mu_R = 0.1) and its
    # matched nonrotating simulation (rotor_flow), each by both models. The ONERA
    # coefficients were fitted to the classical lift of the nonrotating section, and the
    # forward-flight machinery (stream, radial flow, rotating structure, body-fixed gust)
    # is the same for both models; so the rotor's effect on each variance (rotor over
    # simulation) must agree between the models to within the models' own gap on the
    # nonrotating simulation (ONERA over classical, minus 1), measured here, not chosen.
    # (Full size, 40 bins: docs/model.md "The classical blade in forward flight".)
    from jaxblade.casefile import load_case, to_case
    from jaxblade.report.rotor_comparison import EXAMPLES, matched_simulation

    c = to_case(load_case(EXAMPLES / "rotating_paper_blade.toml", figure=False))
    # 1 Hz bins (the paper's) on 0-25 Hz: the first flap and torsion resonances resolved
    # (with 4 Hz bins the bins' own error dominates: the simulation's gap grows to 0.5-0.9)
    c = dataclasses.replace(c, gust=dataclasses.replace(c.gust, n_bins=25, f_hi_hz=25.0))
    runs = {(k, m): jb.variance(cc, m, n_azimuth=20) for k, cc in (("rotor", c), ("sim", matched_simulation(c)))
            for m in ("classical-exact", "onera-exact")}
    rows = []
    for q in ("var_w", "var_phi"):
        for stat in (np.max, np.mean):
            v = {key: float(stat(getattr(r, q))) for key, r in runs.items()}
            gap_sim = v["sim", "onera-exact"] / v["sim", "classical-exact"] - 1
            effect = [v["rotor", m] / v["sim", m] for m in ("classical-exact", "onera-exact")]
            rows.append((q, stat.__name__, v["rotor", "classical-exact"], v["rotor", "onera-exact"], gap_sim, effect))
            assert abs(effect[0] / effect[1] - 1) < abs(gap_sim), rows[-1]
    print(*rows, sep="\n")


@pytest.mark.slow
@pytest.mark.parametrize("method", ["classical-exact", "classical-tf"])
def test_cli_rotor_case(method, capsys):
    # jaxblade variance --case examples/rotating_paper_blade.toml --method classical-*: the
    # command's exit code and JSON at the smallest sizes (the physics: the API checks above)
    import json

    from jaxblade.cli.main import main
    from jaxblade.report.rotor_comparison import EXAMPLES

    rc = main(["variance", "--case", str(EXAMPLES / "rotating_paper_blade.toml"), "--method", method, "--bins", "2",
               "--n-flap", "2", "--n-torsion", "1", "--azimuth-bins", "4", "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["method"] == method and len(d["sigma_w_tip_in"]) == 4
    assert 0 < d["peak_sigma_w_tip_in"] < 1


@pytest.mark.slow
def test_hover_mean_beside_onera_static():
    # Hover, collective 4 deg and inflow lambda = 0.03, torsion 100 times stiffer and
    # e = 0 (the twist's feedback small), Classical.lift_slope = Onera.a0 = 5.9: the
    # mean response is static, and both models' static lift is a0 rho b U (U theta0 -
    # lambda Omega_R R_tip) (ONERA: Gamma = a0 w_n; classical: C(0) = 1 on q_det). So
    # the classical mean tip flap (96 Gauss stations) is the ONERA one's limit in its
    # elements' midpoint rule (second order in NN). Measured: 8.9e-3 (NN = 8),
    # 2.0e-3 (16), 3.4e-4 (32) relative.
    from jaxblade.periodic.exact import classical_mean_response, onera_mean_response

    jit = functools.partial(jax.jit, static_argnames=("n_azimuth", "steps_per_azimuth"))
    d, wc = [], None
    for NN in (16, 32):
        c = jb.default_case(n_flap=2, n_torsion=1, n_elements=NN, lift_slope=5.9)
        bl = dataclasses.replace(c.blade, GJ=c.blade.GJ * 100, K_phi=c.blade.K_phi * 100, e=0.0)
        rc = rotor_case(dataclasses.replace(c, blade=bl, rotor=Rotor(speed=OMEGA_R, hub_radius=HUB, inflow_ratio=0.03,
                                                                      collective=math.radians(4.0))))
        if wc is None:  # the classical stations do not see NN: one run (seen: the same bits at NN = 16 and 32)
            wc = np.asarray(jit(classical_mean_response)(rc, n_azimuth=4, steps_per_azimuth=50)[0])
            assert np.ptp(wc) < 1e-12 * abs(wc[0]) and wc[0] > 0  # static, up
        wo = np.asarray(jit(onera_mean_response)(rc, n_azimuth=4, steps_per_azimuth=50)[0])
        d.append(abs(wc[0] / wo[0] - 1))
    assert d[1] < 1e-3 and d[1] < d[0] / 3, d
