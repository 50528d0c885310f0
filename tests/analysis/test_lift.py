"""The lift comparison (docs/model.md section 7; the paper's Figs. 2-6) and ``jaxblade lift``."""

import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.aero import lag_function, theodorsen
from jaxblade.analysis import lift as LF
from jaxblade.cli.main import main
from jaxblade.errors import InputError
from jaxblade.params import Onera

from ..compiles import compiles

B, RHO, U0, TH = LF.B_TABLE1, 1.225, 20.0, math.radians(3.0)


def _cycle(model, k, mu=0.1, onera=None, n_steps=None, theta0=TH, n_cycles=None):
    onera = onera or Onera()
    om = LF.omega_from_k(k, B, U0)
    if model == "classical":
        t, r = LF.classical_lift_cycle(onera, B, RHO, U0, mu, om, theta0, n_steps or 256)
        return np.asarray(om * t), np.asarray(r)
    d = LF.onera_lift_cycle(onera, B, RHO, U0, mu, om, theta0, n_steps, n_cycles=n_cycles)
    return np.asarray(om * d["t"]), np.asarray(d["ratio"])


@pytest.mark.slow
def test_steady_limits():
    # mu = 0: ONERA L/L0 = 1, classical 2 pi / a0 (L0 uses a0 = 5.9)
    _, r = _cycle("onera", 0.3, mu=0.0)
    np.testing.assert_allclose(r, 1.0, rtol=1e-13)
    _, r = _cycle("classical", 0.3, mu=0.0)
    np.testing.assert_allclose(r, 2 * math.pi / 5.9, rtol=1e-13)


def test_quasi_steady_limit_k_to_zero():
    # k -> 0: both become quasi-steady, L ~ U^2: ONERA (1 + mu sin)^2, classical (2 pi/a0) of that.
    # The departure is O(k) for ONERA (lag ~ i k/lam, apparent mass ~ k) and O(k log k) for
    # the classical model (Theodorsen's G ~ k log k): halving k divides it by 2, or by
    # 2 log(1/k)/log(2/k) ~ 1.8.
    for model, scale, rate in (("onera", 1.0, (1.9, 2.1)), ("classical", 2 * math.pi / 5.9, (1.7, 1.95))):
        e = []
        for k in (2e-3, 1e-3):
            psi, r = _cycle(model, k, mu=0.3)
            e.append(np.max(np.abs(r - scale * (1 + 0.3 * np.sin(psi)) ** 2)))
            assert e[-1] < 0.3 * 10 * k * math.log(1 / k)  # mu * O(k log k)
        assert rate[0] < e[0] / e[1] < rate[1]


@pytest.mark.parametrize("k", [0.063, 0.3, 1.2])
def test_onera_cycle_matches_closed_form_and_converges_at_fourth_order(k):
    on = Onera(lam=0.2)
    psi, r = _cycle("onera", k, mu=0.5, onera=on)
    err = np.max(np.abs(r - np.asarray(LF.onera_lift_closed_form(on, 0.5, k, psi))))
    assert err < 1e-7
    psi2, r2 = _cycle("onera", k, mu=0.5, onera=on, n_steps=128)
    err2 = np.max(np.abs(r2 - np.asarray(LF.onera_lift_closed_form(on, 0.5, k, psi2))))
    if err2 > 1e-12:  # above roundoff: RK4's order 4 shows
        assert 10 < err2 / err < 22


def test_classical_cycle_matches_closed_form():
    for k in (0.063, 0.3, 1.0):
        psi, r = _cycle("classical", k, mu=0.5)
        np.testing.assert_allclose(r, np.asarray(LF.classical_lift_closed_form(Onera(), 0.5, k, psi)),
                                   rtol=1e-13)


def test_from_rest_settles_to_the_periodic_start():
    for k, lam in ((0.3, 0.15), (1.0, 0.3)):
        n = LF.cycles_to_settle(lam, k, tol=1e-12)
        on = Onera(lam=lam)
        om = LF.omega_from_k(k, B, U0)
        d = LF.onera_lift_cycle(on, B, RHO, U0, 0.3, om, TH, 128, n_cycles=n)
        p = LF.onera_lift_cycle(on, B, RHO, U0, 0.3, om, TH, 128)
        assert float(d["cycle_change"]) < 1e-10 and float(p["cycle_change"]) < 1e-12
        np.testing.assert_allclose(np.asarray(d["ratio"]), np.asarray(p["ratio"]), atol=1e-11)
        # too few cycles: the transient is still there, and the change says so
        short = LF.onera_lift_cycle(on, B, RHO, U0, 0.3, om, TH, 128, n_cycles=2)
        assert float(short["cycle_change"]) > 1e-6


def test_onera_frequency_response_through_the_lift_path():
    # The circulation's first harmonic at Omega, per unit mu, is C1 = lam/(lam + i k)
    # (the stream's sin(Omega t) is Im(e^{i Omega t})).
    on = Onera(lam=0.25)
    for k in (0.1, 0.5, 2.0):
        om = LF.omega_from_k(k, B, U0)
        d = LF.onera_lift_cycle(on, B, RHO, U0, 0.1, om, TH, 512)
        g = np.asarray(d["gamma"]) / (on.a0 * U0 * TH) - 1.0
        c1_est = 2 * np.mean(g * np.exp(-1j * om * np.asarray(d["t"]))) * 1j / 0.1
        assert abs(c1_est - complex(lag_function(k, on.lam))) < 1e-8
        assert c1_est.imag < 0


def test_linear_in_theta0():
    # L scales with theta0 (L/L0 does not change), with and without pulsation
    for model in ("classical", "onera"):
        _, r1 = _cycle(model, 0.3, mu=0.2, theta0=math.radians(1.0))
        _, r5 = _cycle(model, 0.3, mu=0.2, theta0=math.radians(5.0))
        np.testing.assert_allclose(r1, r5, rtol=1e-12)


def test_unresolved_step_is_refused():
    om = LF.omega_from_k(1e-3, B, U0)
    with pytest.raises(InputError, match="n_steps"):
        LF.onera_lift_cycle(Onera(), B, RHO, U0, 0.1, om, TH, 256)


@pytest.mark.parametrize("lam", ["fast", None, float("nan"), 0.0, -0.1, [0.1, float("inf")]])
def test_step_and_cycle_counts_name_a_bad_lag(lam):
    for fn in (LF.required_steps, LF.cycles_to_settle):
        with pytest.raises(InputError) as e:
            fn(lam, 0.3)
        assert e.value.name == "lam"
    with pytest.raises(InputError) as e:
        LF.cycles_to_settle(0.15, float("nan"))
    assert e.value.name == "k_omega"


@pytest.mark.slow
def test_second_calls_with_new_values_compile_nothing():
    om = LF.omega_from_k(0.3, B, U0)
    runs = (lambda x: LF.onera_lift_cycle(Onera(lam=x), B, RHO, U0, 0.1, om, TH, 64)["ratio"],
            lambda x: LF.onera_lift_cycle(Onera(), B, RHO, U0, x, om, TH, 64, n_cycles=3)["ratio"],
            lambda x: LF.onera_step_response(10.0 * x, Onera(lam=x), "plunge", n=50)[1],
            lambda x: LF.lift_sweep(np.array([0.2, 0.3]), onera=Onera(lam=x), n_steps=64)["ratio"])
    for run in runs:
        first = np.asarray(run(0.2))
        with compiles() as n:
            second = np.asarray(run(0.25))
        assert n() == 0 and not np.array_equal(first, second)


def test_cycle_stats_of_a_sinusoid():
    psi = 2 * np.pi * np.arange(64) / 64
    st = LF.cycle_stats(jnp.asarray(1.5 + 0.2 * np.sin(psi + 0.3)))
    assert float(st["mean"]) == pytest.approx(1.5)
    assert float(st["rms"]) == pytest.approx(0.2 / math.sqrt(2), rel=1e-12)
    assert float(st["rms_total"]) == pytest.approx(math.sqrt(1.5**2 + 0.02), rel=1e-12)
    assert float(st["amplitude"]) == pytest.approx(0.2, rel=2e-3)  # sampled peaks: cos(pi/64) error


@pytest.mark.slow
def test_sweep_vmapped_matches_single_runs_and_limits():
    k = np.array([0.02, 0.3, 1.0, 1.5])
    sw = LF.lift_sweep(k, onera=Onera(lam=0.3), mu=0.1, n_steps=128)
    n = LF.required_steps(0.3, k, minimum=128)
    assert sw["ratio"].shape == (4, n) and n > 128  # raised for the smallest k
    for i, kk in enumerate(k):
        _, r = _cycle("onera", kk, onera=Onera(lam=0.3), n_steps=n)
        np.testing.assert_allclose(np.asarray(sw["ratio"][i]), r, rtol=1e-12)
    # mean: 1 + mu^2 F1/2 for ONERA -> 1; classical (2 pi/a0)(1 + mu^2 F/2)
    c1 = np.asarray(lag_function(k, 0.3))
    np.testing.assert_allclose(np.asarray(sw["mean"]), 1 + 0.01 * c1.real / 2, rtol=1e-8)
    cl = LF.lift_sweep(k, model="classical", mu=0.1, n_steps=128)
    c = np.asarray(theodorsen(k))
    np.testing.assert_allclose(np.asarray(cl["mean"]), 2 * math.pi / 5.9 * (1 + 0.01 * c.real / 2), rtol=1e-12)
    assert np.all(np.diff(np.asarray(sw["mean"])) < 0)
    with pytest.raises(InputError):
        LF.lift_sweep(k, model="potential")


def test_step_responses_match_closed_forms():
    for kind in ("pitch", "plunge"):
        for lam, delta in ((0.15, 3.245), (0.3, 0.0)):
            on = Onera(lam=lam, delta=delta)
            tau, g = LF.onera_step_response(40.0, on, kind, n=400)
            expect = LF.onera_step_closed_form(tau, lam, on.a0, delta, kind)
            np.testing.assert_allclose(np.asarray(g), np.asarray(expect), atol=1e-9)
    _, g = LF.onera_step_response(10.0, Onera(), "pitch", n=10)
    assert float(g[0]) == pytest.approx(3.245 / 5.9)  # starts at delta/a0; Wagner starts at 1/2


@pytest.mark.slow
def test_lift_ratio_is_differentiable_through_the_scan():
    # d(rms)/d(lambda) by reverse mode through lax.scan, against central differences
    om = LF.omega_from_k(0.3, B, U0)

    def rms(lam):
        d = LF.onera_lift_cycle(Onera(lam=lam), B, RHO, U0, 0.1, om, TH, 64, n_cycles=3)
        return LF.cycle_stats(d["ratio"])["rms"]

    g = float(jax.grad(rms)(0.2))
    h = 1e-5
    fd = (float(rms(0.2 + h)) - float(rms(0.2 - h))) / (2 * h)
    assert g == pytest.approx(fd, rel=1e-6)


def test_cli_lift_json(capsys):
    assert main(["lift", "--model", "onera", "--k-omega", "0.3", "--lambda", "0.3", "--n-steps", "64",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("t_s", "lift_ratio", "mean", "rms", "amplitude", "settle"):
        assert key in out
    assert len(out["t_s"]) == len(out["lift_ratio"]) == 64
    assert out["k_omega"] == pytest.approx(0.3)
    assert out["settle"]["cycle_change"] < 1e-10
    assert main(["lift", "--model", "classical", "--mu", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mean"] == pytest.approx(2 * math.pi / 5.9) and out["rms"] < 1e-12


@pytest.mark.parametrize("argv", [["--theta0-deg", "0"], ["--k-omega", "0"], ["--mu", "1.5"], ["--u0", "-1"],
                                  ["--lambda", "-0.1"], ["--n-steps", "3"]])
def test_cli_lift_bad_input(argv, capsys):
    assert main(["lift", *argv]) == 2
    assert "not allowed" in capsys.readouterr().err


def test_lift_of_a_rotor_case_is_its_reference_station(tmp_path, capsys):
    # `lift --case ROTOR`: the rotor's reference stream (aero.rotor.rotor_flow), the pitch
    # from the collective or --theta0-deg; the stream's own options are refused
    import json
    import math

    from jaxblade.cli.main import main

    f = tmp_path / "rotor.toml"
    f.write_text('[blade]\npreset = "tang-dowell-1995"\n\n[rotor]\nspeed_rad_s = 40.0\nhub_radius_m = 0.1\n'
                 'advance_ratio = 0.1\ncollective_deg = 4.0\n')
    assert main(["lift", "--case", str(f), "--n-steps", "64", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    R_tip = 0.1 + 0.5  # the paper's blade, R = 0.5 m (to rounding of the preset's span)
    assert r["flow_of"].startswith("the rotor's reference station")
    assert r["omega_hz"] == pytest.approx(40.0 / (2 * math.pi), rel=1e-12)
    assert r["case"]["flow"]["u0_m_s"] == pytest.approx(40.0 * 0.75 * R_tip, rel=1e-3)
    assert r["case"]["flow"]["mu"] == pytest.approx(0.1 / 0.75, rel=1e-12)
    assert r["case"]["flow"]["theta0_deg"] == pytest.approx(4.0, rel=1e-12)
    assert main(["lift", "--case", str(f), "--u0", "3"]) == 2
    assert "--u0" in capsys.readouterr().err
