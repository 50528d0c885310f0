"""Sensitivities of the exact variances (jaxblade.analysis.sensitivity), against finite differences."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.errors import InputError
from jaxblade.params import Case, Gust, Sizes
from jaxblade.analysis.sensitivity import sensitivities
from jaxblade.periodic.exact import classical_exact_variance, onera_exact_variance
from jaxblade.structure.calibrate import default_blade

from ..compiles import compiles


SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2, n_quad=32)


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade(sizes=SIZES), gust=Gust(n_bins=6), sizes=SIZES)


def summary_of_the_checked_variance(method, n_azimuth):
    """The four summaries written here from the checked variance ``sensitivities`` runs
    first (peak and cycle mean of var_w, var_phi on its azimuth grid): the central
    differences rerun that variance's programs and compile nothing of their own."""
    variance = {"classical-exact": classical_exact_variance, "onera-exact": onera_exact_variance}[method]

    def f(c):
        r = variance(c, n_azimuth=n_azimuth)
        vw, vp = np.asarray(r.var_w), np.asarray(r.var_phi)
        return np.array([vw.max(), vw.mean(), vp.max(), vp.mean()])

    return f


@pytest.mark.slow
@pytest.mark.parametrize("method", ["classical-exact", "onera-exact"])
def test_gradients_match_central_differences(case, method):
    """Reverse-mode derivatives of the four summaries against central differences of the
    checked variance. Over 60 s on 2 cores for classical-exact: its reverse-mode
    Jacobian through the periodic solve compiles once, at sizes already the smallest that
    couple flap and torsion (2 + 1 modes, 2 elements, 6 bins, 20 azimuth bins)."""
    s = sensitivities(case, method, n_azimuth=20)
    f = summary_of_the_checked_variance(method, 20)
    checks = [("blade", "EI"), ("blade", "e"), ("flow", "u0"), ("flow", "mu"), ("blade", "K_phi")]
    if method == "onera-exact":
        checks.append(("onera", "lam"))
    for grp, name in checks:
        obj = getattr(case, grp)
        p = float(getattr(obj, name))
        h = 1e-5 * abs(p)
        at = lambda x: replace(case, **{grp: replace(obj, **{name: x})})  # noqa: E731
        with compiles() as n:
            fd = (np.asarray(f(at(p + h))) - np.asarray(f(at(p - h)))) / (2 * h)
        assert n() == 0, f"{n()} compilation(s): the differences rerun the checked variance's programs"
        ad = np.array([s["derivatives"][k][f"{grp}.{name}"] for k in s["derivatives"]])
        # central difference error ~ h^2 f''' ~ 1e-10 relative; the peak's arg-max is fixed
        np.testing.assert_allclose(ad, fd, rtol=1e-5, atol=1e-7 * np.max(np.abs(fd)))
    # the variance is linear in the gust PSD level: elasticity exactly 1
    for k in s["elasticities"]:
        assert s["elasticities"][k]["gust.alpha_psd"] == pytest.approx(1.0, abs=1e-9)
    # classical ignores the ONERA coefficients; theta0 does not enter the variance
    assert s["derivatives"]["peak_var_w"]["flow.theta0"] == 0.0
    if method == "classical-exact":
        assert s["derivatives"]["peak_var_w"]["onera.a0"] == 0.0


def test_bad_input_is_refused(case):
    with pytest.raises(InputError, match="method"):
        sensitivities(case, "classical-tf", n_azimuth=20)
    with pytest.raises(InputError, match="n_azimuth"):
        sensitivities(case, "classical-exact", n_azimuth=2)


@pytest.mark.slow
def test_a_second_case_of_the_same_sizes_compiles_nothing(case):
    sensitivities(case, "classical-exact", n_azimuth=20)
    with compiles() as n:
        s = sensitivities(replace(case, flow=replace(case.flow, u0=21.0)), "classical-exact", n_azimuth=20)
    assert n() == 0, f"{n()} compilation(s) on the second call"
    assert s["parameters"]["flow.u0"] == 21.0


@pytest.mark.slow
def test_rotor_case_sensitivities_against_central_differences():
    # a rotor in forward flight: the rotor's leaves get derivatives like any other; the
    # case's own Flow is replaced by the rotor's reference stream (only rho is read), so
    # d/d flow.u0 is exactly zero. The hub radius against a central difference here; the
    # reverse-mode derivatives in speed and advance ratio through the same onera-exact
    # forward flight: tests/aero/test_rotor.py::test_gradients_against_finite_differences
    import math

    from jaxblade.params import Rotor

    rot = Rotor(speed=2 * math.pi * 8.0, hub_radius=0.25, advance_ratio=0.2, inflow_ratio=0.03,
                collective=math.radians(4.0))
    c = replace(Case(blade=default_blade(sizes=SIZES), gust=Gust(n_bins=6, f_hi_hz=12.0), sizes=SIZES), rotor=rot)
    s = sensitivities(c, "onera-exact", n_azimuth=20)
    f = summary_of_the_checked_variance("onera-exact", 20)
    for name, h in (("hub_radius", 1e-6),):
        p = float(getattr(rot, name))
        at = lambda x: replace(c, rotor=replace(rot, **{name: x}))  # noqa: E731
        with compiles() as n:
            fd = (np.asarray(f(at(p + h))) - np.asarray(f(at(p - h)))) / (2 * h)
        assert n() == 0, f"{n()} compilation(s): the differences rerun the checked variance's programs"
        ad = np.array([s["derivatives"][k][f"rotor.{name}"] for k in s["derivatives"]])
        np.testing.assert_allclose(ad, fd, rtol=1e-5, atol=1e-7 * np.max(np.abs(fd)))
    assert s["derivatives"]["peak_var_w"]["flow.u0"] == 0.0
    assert s["derivatives"]["peak_var_w"]["rotor.speed"] != 0.0


@pytest.mark.slow
def test_rotational_field_sensitivities_against_central_differences():
    """The reverse-mode Jacobian through the rotationally sampled field's plan compiles
    once, at sizes already the smallest (2 flap + 1 torsion modes, 2 elements, 8 azimuth
    bins, 6 bins); the plan's shells are what it is about. Length scale 100 m: 1200
    components, 11 harmonics, 200 steps a period (at 10 m: 1508, 113 and 2000, 52 s of
    CPU against 25 s; the checks agree to 3e-9 at either)."""
    # the rotationally sampled field: d/d sigma_w is exactly 2 var / sigma_w (the variance
    # is quadratic in it); d/d length_scale against a central difference through the same plan
    import math

    from jaxblade.params import Rotor
    from jaxblade.periodic.rotational import onera_rotational_variance

    L = 100.0
    rot = Rotor(speed=2 * math.pi * 8.0, hub_radius=0.25, advance_ratio=0.2, inflow_ratio=0.03, sigma_w=1.0,
                length_scale=L, turbulence="rotational")
    c = replace(Case(blade=default_blade(sizes=SIZES), gust=Gust(n_bins=6, f_hi_hz=12.0), sizes=SIZES), rotor=rot)
    s = sensitivities(c, "onera-exact", n_azimuth=8)
    direct = onera_rotational_variance(c, n_azimuth=8)
    assert s["values"]["peak_var_w"] == pytest.approx(float(np.max(direct.var_w)), rel=1e-12)
    for k, v in s["values"].items():
        assert s["derivatives"][k]["rotor.sigma_w"] == pytest.approx(2 * v / 1.0, rel=1e-9)
        assert s["elasticities"][k]["rotor.sigma_w"] == pytest.approx(2.0, rel=1e-9)
    # the length scale: the same grid geometry on both sides (the plan's shells are fixed;
    # the table's radial term H + dH (r - r0) is zero in value), by the summary's program
    # on the plan and grid of ``sensitivities`` (index 0: the peak var_w), compiled once
    from jaxblade.analysis.sensitivity import rotational_summary_program
    from jaxblade.systems.build import rotor_case
    from jaxblade.periodic.rotational import rotational_plan

    plan = rotational_plan(rotor_case(c), memory_time_s=direct.info["rotational"]["memory_time_s"])
    spa = direct.info["steps_per_cycle"] // 8
    run = rotational_summary_program(plan, 8, spa)
    H, dH = jnp.asarray(plan.H), jnp.asarray(plan.dH)
    f = lambda cc: np.asarray(run(jax.tree.map(lambda x: jnp.asarray(x, dtype=jnp.float64), cc), H, dH))[0]  # noqa: E731
    h = 1e-5 * L
    at = lambda x: rotor_case(replace(c, rotor=replace(rot, length_scale=x)))  # noqa: E731
    assert float(f(at(L))) == pytest.approx(s["values"]["peak_var_w"], rel=1e-12)
    with compiles() as n:
        fd = (float(f(at(L + h))) - float(f(at(L - h)))) / (2 * h)
    assert n() == 0, f"{n()} compilation(s): the differences rerun the summary's program"
    assert s["derivatives"]["peak_var_w"]["rotor.length_scale"] == pytest.approx(fd, rel=1e-5)


@pytest.mark.slow
def test_sensitivity_refuses_what_its_derivatives_would_not_fit(capsys, monkeypatch):
    """Issue 29 (7): `sensitivity --case` a UAV wing at 2000 bins took 20 GB of 24 GiB
    with no refusal. The reverse-mode Jacobian's memory is DERIVATIVE_FACTOR times the
    variance's own estimate (measured, see its comment): on a 24 GiB machine 2000 bins
    (about 56 GB) are refused (exit 2, naming the size) before anything compiles; the
    variance alone (2.3 GB) is not."""
    from jaxblade import limits
    from jaxblade.cli.main import main

    monkeypatch.setattr(limits, "machine_memory_bytes", lambda: 24 * 1024**3)
    assert main(["sensitivity", "--method", "classical-exact", "--bins", "2000"]) == 2
    err = capsys.readouterr().err
    assert "bins" in err and "for the derivatives" in err and "memory" in err
