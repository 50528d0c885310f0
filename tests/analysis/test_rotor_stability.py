"""The rotor's stability against its rotation speed (jaxblade.rotor_stability, `jaxblade
flutter --case ROTOR`): the Floquet sweep's boundary in hover against a second method
(the eigenvalues of the time-invariant hover system), a forward-flight boundary that the
exact variance method's own stability verdict agrees with on both sides, and the CLI's
output convention."""

import dataclasses
import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq

import jaxblade as jb
from jaxblade.systems.build import rotor_case
from jaxblade.cli.output import KEYS
from jaxblade.errors import InputError, UnstableSystemError
from jaxblade.params import Rotor
from jaxblade.systems.onera import forward_flight_system


def _case(mu):
    c = jb.default_case(n_flap=2, n_torsion=1, n_elements=2, n_bins=6, f_hi_hz=12.0)
    return dataclasses.replace(c, rotor=Rotor(speed=50.0, advance_ratio=mu))


@jax.jit
def _hover_max_re(case):
    rc = rotor_case(case)
    A, _ = forward_flight_system(rc).AB(rc.flow.u0, 0.0)
    return jnp.max(jnp.real(jnp.linalg.eigvals(A)))


@pytest.mark.slow
def test_hover_boundary_equals_the_eigenvalue_crossing():
    # hover is time-invariant: the Floquet boundary must be where max Re(eig A) = 0
    c = _case(0.0)
    r = jb.rotor_stability(c, 120.0, 240.0, n_grid=10)
    assert r.instability_speed_rad_s is not None, r.note
    at = lambda w: float(_hover_max_re(dataclasses.replace(c, rotor=dataclasses.replace(c.rotor, speed=w))))  # noqa: E731
    w_eig = brentq(at, 0.9 * r.instability_speed_rad_s, 1.1 * r.instability_speed_rad_s, xtol=1e-10)
    # measured 1.3e-7 (the bisection's xtol 1e-6 and RK4's error in the multiplier)
    assert abs(r.instability_speed_rad_s / w_eig - 1) < 2e-6, (r.instability_speed_rad_s, w_eig)
    assert r.instability_speed_check_rad_s is not None
    assert abs(r.instability_speed_check_rad_s / w_eig - 1) < 2e-6
    # off the boundary the grid's growth rates are the eigenvalues' (hover: sigma = max Re
    # lambda) to RK4's error, which falls at least 16-fold with half the step (order >= 4)
    from jaxblade.periodic.exact import onera_multipliers

    assert r.steps_per_period == 200
    for w, s in zip(r.speeds_rad_s[::4], r.growth_rate_per_s[::4]):
        exact = at(float(w))
        cw = dataclasses.replace(c, rotor=dataclasses.replace(c.rotor, speed=float(w)))
        half = math.log(float(np.max(np.abs(jax.jit(onera_multipliers, static_argnames="n_steps")(
            cw, n_steps=400))))) * float(w) / (2 * math.pi)
        assert abs(s - exact) < 1e-3 * abs(exact), (w, s, exact)
        assert abs(half - exact) < abs(s - exact) / 16, (w, s, half, exact)


@pytest.mark.slow
def test_forward_flight_boundary_agrees_with_the_variance_methods_verdict():
    c = _case(0.2)
    r = jb.rotor_stability(c, 120.0, 240.0, n_grid=10)
    w = r.instability_speed_rad_s
    assert w is not None and r.instability_speed_check_rad_s is not None, r.note
    assert abs(r.instability_speed_check_rad_s / w - 1) < 1e-5
    below = dataclasses.replace(c, rotor=dataclasses.replace(c.rotor, speed=0.98 * w))
    above = dataclasses.replace(c, rotor=dataclasses.replace(c.rotor, speed=1.02 * w))
    v = jb.variance(below, "onera-exact", n_azimuth=8)
    assert np.all(np.isfinite(v.var_w))
    with pytest.raises(UnstableSystemError):
        jb.variance(above, "onera-exact", n_azimuth=8)


def test_bad_input_and_the_nonrotating_flutter_refuse_clearly():
    c = _case(0.1)
    with pytest.raises(InputError, match="speed_max"):
        jb.rotor_stability(c, 100.0, 50.0)
    with pytest.raises(InputError, match="n_grid"):
        jb.rotor_stability(c, 10.0, 50.0, n_grid=1)
    with pytest.raises(InputError, match="Case.rotor"):
        jb.rotor_stability(jb.default_case(), 10.0, 50.0)
    with pytest.raises(InputError, match="Case.rotor"):
        jb.flutter(c)
    with pytest.raises(InputError, match=r"advance_ratio.*0.55.*\[0, 0.5\]"):  # the limits, before any compile
        jb.rotor_stability(dataclasses.replace(c, rotor=dataclasses.replace(c.rotor, advance_ratio=0.55)), 10.0, 50.0)


@pytest.mark.slow
def test_cli_flutter_with_a_rotor_case(tmp_path, capsys):
    from jaxblade.cli.main import main

    f = tmp_path / "rotor.toml"
    f.write_text('[blade]\npreset = "tang-dowell-1995"\nn_flap = 2\nn_torsion = 1\nn_elements = 2\n\n'
                 '[rotor]\nspeed_rad_s = 60.0\nadvance_ratio = 0.0\n')
    assert main(["flutter", "--case", str(f), "--speed-min", "150", "--speed-max", "200", "--grid", "4",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert not set(out) - set(KEYS["flutter"]) - {"case", "options"}
    assert out["kind"] == "rotor stability" and out["case"]["rotor"]["speed_rad_s"] == 60.0
    assert 150 < out["instability_speed_rad_s"] < 200
    assert out["instability_speed_rpm"] == pytest.approx(out["instability_speed_rad_s"] * 30 / math.pi)
    assert main(["flutter", "--speed-min", "10"]) == 2  # a rotor option without a rotor case
    assert "--speed-min" in capsys.readouterr().err
