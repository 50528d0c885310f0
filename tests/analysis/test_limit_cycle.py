"""The blade's stall-flutter limit cycle (analysis/limit_cycle.py), held to facts that do
not come from its time integration: the linear ONERA blade's eigenvalues (below the
linear flutter speed a small perturbation decays at the least-damped eigenvalue's rate
and frequency; above it, the limit cycle's frequency is the flutter branch's) and the
static curve (below stall the stall model is the linear one, so the onset against
theta0 is where the static equilibrium's largest element angle reaches alpha_s)."""

import dataclasses
import math

import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade
from jaxblade.aero.stall import stall_model
from jaxblade.analysis.flutter import flutter_search, onera_eigenvalues
from jaxblade.analysis.limit_cycle import (classify, cycle_windows, limit_cycle_histories, limit_cycle_table,
                                           window_stats)
from jaxblade.errors import InputError
from jaxblade.params import StallBreakPoint
from jaxblade.systems.onera import assemble_onera
from jaxblade.systems.strip import blade_strip
from jaxblade.systems.onera_stall import stall_system

DEG = math.pi / 180.0
ALPHA_S = 12.0 * DEG
#: (u0 m/s, theta0 deg): below the linear flutter speed (19.55 m/s) at a small angle, at
#: 17 m/s on either side of the stall onset, and above the flutter speed
POINTS = [(19.0, 2.0), (17.0, 10.5), (17.0, 11.5), (20.0, 10.0)]


@pytest.fixture(scope="module")
def case():
    c = jaxblade.default_case(mu=0.0, centroid="aft")
    return dataclasses.replace(c, blade=dataclasses.replace(c.blade, zeta=0.005))


@pytest.fixture(scope="module")
def stall(case):
    return stall_model(case.onera, StallBreakPoint(alpha_s=ALPHA_S, slope_post=0.0))


@pytest.fixture(scope="module")
def table(case, stall):
    u, th = zip(*POINTS)
    return limit_cycle_table(case, stall, u, np.radians(th), duration_s=6.0, settle_s=3.0, window_s=0.25)


def _least_damped(case, u0):
    lam = np.asarray(onera_eigenvalues(case, u0)[0])
    return lam[np.argmax(lam.real)]


def _equilibrium_max_angle(case, u0, theta0):
    """The largest element angle (rad) of the LINEAR static equilibrium at theta0:
    theta0 + the elastic twist at the element midpoints, from A x + B theta0 = 0."""
    strip = blade_strip(case)
    sys_ = assemble_onera(strip, case.onera, u0)
    A, B = (np.asarray(m) for m in sys_.AB(u0, 0.0))
    x = -np.linalg.solve(A, B * theta0)
    return float(np.max(theta0 + np.asarray(strip.theta_mid) @ x[sys_.layout.phi]))


@pytest.mark.slow
def test_below_the_linear_flutter_speed_the_perturbation_decays_at_the_eigenvalue(case, table):
    i = POINTS.index((19.0, 2.0))
    lam = _least_damped(case, 19.0)
    assert lam.real < 0
    assert table.status[i] == "decayed"
    assert table.growth_per_s[i] == pytest.approx(lam.real, rel=0.03)  # observed -1.769 against -1.766
    assert table.freq_hz[i] == pytest.approx(abs(lam.imag) / (2 * math.pi), rel=0.02)  # 12.58 Hz
    assert table.linear_max_re_per_s[i] == pytest.approx(lam.real, rel=1e-12)


@pytest.mark.slow
def test_the_onset_against_theta0_is_where_the_equilibrium_reaches_the_static_stall_angle(case, table):
    """At 17 m/s (linear blade stable) the decay holds while every element of the static
    equilibrium is below alpha_s; once the outer elements are past it, it does not."""
    below, above = POINTS.index((17.0, 10.5)), POINTS.index((17.0, 11.5))
    assert _equilibrium_max_angle(case, 17.0, 10.5 * DEG) < ALPHA_S < _equilibrium_max_angle(case, 17.0, 11.5 * DEG)
    assert table.status[below] == "decayed"
    lam = _least_damped(case, 17.0)  # -1.75 1/s at 63.3 Hz; a second mode at -2.7 1/s still beats with it
    assert table.freq_hz[below] == pytest.approx(abs(lam.imag) / (2 * math.pi), rel=0.02)
    assert lam.real * 1.1 < table.growth_per_s[below] < lam.real * 0.9
    assert table.status[above] == "diverged" and not table.settled[above]
    # stall flutter: a torsion mode, growing while the linear blade is stable there
    lam = np.asarray(onera_eigenvalues(case, 17.0)[0])
    torsion = lam[np.argmin(np.abs(np.abs(lam.imag) / (2 * math.pi) - 17.8))]  # the structural torsion, 17.8 Hz
    assert table.growth_per_s[above] > 0 > table.linear_max_re_per_s[above]
    assert table.freq_hz[above] == pytest.approx(abs(torsion.imag) / (2 * math.pi), rel=0.1)  # observed 15.8 Hz


@pytest.mark.slow
def test_above_the_linear_flutter_speed_stall_bounds_a_limit_cycle_at_the_flutter_frequency(case, table):
    i = POINTS.index((20.0, 10.0))
    f = flutter_search("onera", case=case, u_min=15.0, u_max=25.0, n_grid=11)
    assert 19.0 < f.flutter_speed_m_s < 20.0  # observed 19.551 m/s, 12.90 Hz
    assert _least_damped(case, 20.0).real > 0  # the linear blade grows here
    assert table.status[i] == "limit cycle" and table.drift[i] <= 1e-3
    assert table.freq_hz[i] == pytest.approx(f.flutter_frequency_hz, rel=0.05)  # observed 13.22 Hz
    # the cycle takes the tip past the static stall angle (what bounds it), not far past
    tip_max = 10.0 * DEG + table.mean_phi[i] + table.amp_phi[i]
    assert ALPHA_S < tip_max < ALPHA_S + 2 * DEG
    assert table.rms_phi[i] == pytest.approx(table.amp_phi[i] / math.sqrt(2), rel=0.05)  # near-sinusoidal


@pytest.mark.slow
def test_one_vmapped_run_is_the_single_point_runs(case, stall):
    sys_ = stall_system(case, stall)
    u, th = jnp.array([17.0, 20.0]), jnp.array([2.0, 11.0]) * DEG
    both = np.asarray(limit_cycle_histories(sys_, u, th, 1.0 / 3200, 1e-3, n_steps=200))
    for k in range(2):
        one = np.asarray(limit_cycle_histories(sys_, u[k:k + 1], th[k:k + 1], 1.0 / 3200, 1e-3, n_steps=200))[0]
        np.testing.assert_allclose(both[k], one, rtol=1e-12, atol=1e-15)


def test_window_stats_of_a_sine():
    dt, f, a = 1e-3, 13.0, 0.2
    t = np.arange(4000) * dt
    amp, rms, mean, freq = window_stats(0.05 + a * np.sin(2 * math.pi * f * t + 0.3), dt)
    assert amp == pytest.approx(a, rel=1e-4) and rms == pytest.approx(a / math.sqrt(2), rel=1e-3)
    assert mean == pytest.approx(0.05, abs=1e-3) and freq == pytest.approx(f, rel=1e-4)
    assert cycle_windows(np.arange(10.0), 1.0, 2.0, 3.0).tolist() == [[4, 5, 6], [7, 8, 9]]


def test_classify():
    assert classify([1.0, 1.0005], 1.0, True) == ("limit cycle", pytest.approx(0.0005 / 1.0005))
    assert classify([1.0, 1.1], 1.1, True)[0] == "unsettled"
    assert classify([2e-4, 1e-4], 1.0, True)[0] == "decayed"
    assert classify([1e-4, 2e-4], 1.0, True)[0] == "unsettled"  # small but growing
    assert classify([1.0, 1.0], 1.0, False)[0] == "diverged"


@pytest.mark.parametrize("kw, name", [
    (dict(u0s=[0.0], theta0s=[0.0]), "u0"),
    (dict(u0s=[20.0, 21.0], theta0s=[0.0]), "theta0"),
    (dict(u0s=[20.0], theta0s=[1.0]), "theta0"),
    (dict(u0s=[20.0], theta0s=[0.0], dt=1e-3), "dt"),
    (dict(u0s=[20.0], theta0s=[0.0], window_s=5.0), "window_s"),
    (dict(u0s=[20.0], theta0s=[0.0], perturbation_rad=0.0), "perturbation_rad"),
    (dict(u0s=[20.0], theta0s=[0.0], duration_s=float("nan")), "duration_s"),
])
def test_bad_input_is_refused_by_name(case, stall, kw, name):
    with pytest.raises(InputError) as e:
        limit_cycle_table(case, stall, **kw)
    assert e.value.name == name
