"""Where the ONERA apparent-mass lift acts (Onera.apparent_mass_at), and the section's
pitch damping under both models (docs/model.md section 6.1)."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade import Blade
from jaxblade.analysis.flutter import flutter_search, onera_eigenvalues
from jaxblade.analysis.pitch_damping import pitch_damping, section_response
from jaxblade.casefile import parse_case, to_case
from jaxblade.errors import InputError
from jaxblade.params import Case, Flow, Onera, Sizes
from jaxblade.systems.onera import assemble_onera
from jaxblade.systems.strip import typical_section
from jaxblade.api import default_case

from ..reference_values import GOLAND_FLUTTER, HALE_FLUTTER

#: the flat plate in ONERA's form: Theodorsen's slope and apparent mass, and delta = a0/2
#: so that the pitch step starts at Wagner's 1/2 (docs/model.md section 6)
FLAT = dict(a0=2 * math.pi, s=math.pi, delta=math.pi)
KS = np.array([1e-3, 0.05, 0.3, 1.0, 3.0, 30.0])
#: elastic axes (semichords aft of midchord), a column: every function broadcasts over (a, k)
A = np.array([-0.4, -0.2, 0.0, 0.3])[:, None]
# Hodges & Pierce's section (tests/analysis/test_flutter.py): classical U_F/(b omega_theta) = 2.184
HP = dict(a=-0.2, x_theta=0.1, mu_mass=20.0, r2=6 / 25, sigma=0.4)


@pytest.mark.slow
def test_flat_plate_midchord_reading_has_theodorsens_noncirculatory_moment_at_every_k():
    """Pitch: the moment per unit phidot (Theodorsen -pi (1/2 - a)); plunge: the whole
    noncirculatory lift and moment (-pi wddot, -pi a wddot). ONERA has no phiddot
    terms, so in pitch only the phidot (imaginary) part is compared."""
    a = A
    on = Onera(**FLAT, apparent_mass_at="midchord")
    _, nc = pitch_damping("onera", KS, a=a, onera=on)
    _, nc_th = pitch_damping("classical", KS, a=a)
    want = np.broadcast_to(-math.pi * (0.5 - a), nc.shape)
    np.testing.assert_allclose(nc, want, rtol=1e-13)
    np.testing.assert_allclose(nc_th, want, rtol=1e-13)
    o = section_response("onera", KS, a=a, motion="plunge", onera=on)
    c = section_response("classical", KS, a=a, motion="plunge")
    for part in ("lift_nc", "moment_nc"):
        want = np.asarray(c[part])
        np.testing.assert_allclose(np.broadcast_to(np.asarray(o[part]), want.shape), want, rtol=1e-13, atol=1e-12)


def test_quarter_chord_reading_pitch_rate_moment_is_the_issues_algebra():
    """(s_l (1/2 + a) - pi/2) rho b^3 U phidot: the flat plate's is Theodorsen's + pi/2
    (the missing couple), the NACA 0012's feeds the pitch motion for a > -0.196."""
    a = A
    for kw in (FLAT, {}):
        on = Onera(**kw)
        _, nc = pitch_damping("onera", KS, a=a, onera=on)
        np.testing.assert_allclose(nc, np.broadcast_to(on.s * (0.5 + a) + 2 * on.s_m, nc.shape),
                                   rtol=1e-12, atol=1e-13)
    _, nc_fp = pitch_damping("onera", KS, a=a, onera=Onera(**FLAT))
    np.testing.assert_allclose(nc_fp - (-math.pi * (0.5 - a)), math.pi / 2, rtol=1e-12)
    _, nc_naca = pitch_damping("onera", KS, a=a, onera=Onera())
    np.testing.assert_array_equal(np.asarray(nc_naca[:, 0] > 0), A[:, 0] > math.pi / (2 * 5.16) - 0.5)


@pytest.mark.slow
@pytest.mark.parametrize("reading", ["quarter-chord", "midchord"])
def test_flat_plate_tends_to_theodorsens_quasi_steady_loads(reading):
    """k -> 0: pitch lift and moment per phi tend to 2 pi and 2 pi (1/2 + a) (both
    models, C -> 1), and the plunge lift per unit wdot to Theodorsen's quasi-steady
    -2 pi rho b U (the one-pole lag and C(k) agree to first order there only in plunge:
    ONERA's pitch-rate circulation is (delta - a0)/lam, not Theodorsen's)."""
    a = A
    on = Onera(**FLAT, apparent_mass_at=reading)
    k = np.array([1e-3, 1e-5])
    for model, kw in (("onera", dict(onera=on)), ("classical", {})):
        p = section_response(model, k, a=a, motion="pitch", **kw)
        h = section_response(model, k, a=a, motion="plunge", **kw)
        shape = (A.shape[0], k.size)
        err = np.abs(np.real(np.broadcast_to(np.asarray(p["lift"]), shape)) / (2 * math.pi) - 1)
        assert np.all(err[:, 1] < 1e-3) and np.all(err[:, 1] < err[:, 0])  # converging
        np.testing.assert_allclose(np.real(p["moment"])[:, 1], 2 * math.pi * (0.5 + A[:, 0]), rtol=1e-3)
        np.testing.assert_allclose(np.imag(np.broadcast_to(np.asarray(h["lift"]), shape))[:, 1] / k[1],
                                   -2 * math.pi, rtol=2e-3)


@pytest.mark.slow
def test_midchord_reading_damps_pitch_at_high_k_and_the_paper_reading_does_not():
    """The issue's numbers: at a = 0, k = 3 the NACA 0012 section feeds pitch in the
    paper's reading and damps it in the midchord reading, like Theodorsen."""
    k = np.array([3.0])
    qc, _ = pitch_damping("onera", k, a=0.0, onera=Onera())
    mid, _ = pitch_damping("onera", k, a=0.0, onera=Onera(apparent_mass_at="midchord"))
    th, _ = pitch_damping("classical", k, a=0.0)
    assert qc[0] > 0.9 and mid[0] < -1.5 and th[0] < -0.8


@pytest.mark.slow
def test_default_reading_is_the_papers_and_the_midchord_reading_changes_only_moments():
    """Quarter-chord is the default (the paper's cases unchanged); the midchord reading
    leaves every lift (flap rows, circulation rows) as it was and moves the torsion rows."""
    assert Onera().apparent_mass_at == "quarter-chord"
    sec = typical_section(**HP)
    sq = assemble_onera(sec, Onera(), 1.0)
    sm = assemble_onera(sec, Onera(apparent_mass_at="midchord"), 1.0)
    nf, nt = sec.n_flap, sec.n_torsion
    for J, K in ((sq.J0, sm.J0), (sq.J1, sm.J1), (sq.J2, sm.J2), (sq.J3, sm.J3)):
        np.testing.assert_array_equal(np.asarray(J[:nf]), np.asarray(K[:nf]))
        np.testing.assert_array_equal(np.asarray(J[nf + nt:]), np.asarray(K[nf + nt:]))
    assert float(jnp.max(jnp.abs(sq.J2[nf:nf + nt] - sm.J2[nf:nf + nt]))) > 0


def test_bad_reading_is_an_input_error_naming_it():
    with pytest.raises(InputError, match="apparent_mass_at"):
        Onera(apparent_mass_at="three-quarter")
    with pytest.raises(InputError, match="apparent_mass_at"):
        default_case(apparent_mass_at=1)


def test_case_file_key():
    base = {"figure": {"kind": "variance", "number": 1}}
    assert to_case(parse_case(base)).onera.apparent_mass_at == "quarter-chord"
    c = to_case(parse_case({**base, "onera": {"apparent_mass_at": "midchord"}}))
    assert c.onera.apparent_mass_at == "midchord"
    with pytest.raises(InputError, match="onera.apparent_mass_at"):
        parse_case({**base, "onera": {"apparent_mass_at": "tip"}})


def test_cli_option_on_every_onera_command():
    from jaxblade.cli.main import build_parser

    parser = build_parser()
    for cmd in ("variance", "flutter", "lift", "sensitivity", "fit-onera"):
        args = parser.parse_args([cmd, "--apparent-mass-at", "midchord"])
        assert args.apparent_mass_at == "midchord", cmd
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["flutter", "--apparent-mass-at", "tip"])
    assert exc.value.code == 2


def test_cli_option_over_a_case_file(tmp_path):
    # --apparent-mass-at given beside --case writes over the file's [onera] value
    from jaxblade.cli.common import case_from_args
    from jaxblade.cli.main import build_parser, given_options

    f = tmp_path / "c.toml"
    f.write_text('[blade]\npreset = "tang-dowell-1995"\n\n[onera]\napparent_mass_at = "quarter-chord"\n')
    parser = build_parser()
    for argv, want in ((["flutter", "--case", str(f), "--apparent-mass-at", "midchord"], "midchord"),
                       (["flutter", "--case", str(f)], "quarter-chord")):
        args = parser.parse_args(argv)
        args._given = given_options(parser, argv)
        assert case_from_args(args).onera.apparent_mass_at == want, argv


# --- flutter: the typical section and two wings ------------------------------------------



@pytest.mark.slow
def test_typical_section_under_both_readings():
    """Hodges & Pierce's section (a = -0.2): the midchord reading with the NACA 0012
    coefficients is damped from u0 -> 0 and flutters (1.98 against the classical 2.18);
    the paper's reading has the pitch branch undamped already at u_min (a > -0.196)."""
    sec = typical_section(**HP)
    mid = flutter_search("onera", system=sec, onera=Onera(apparent_mass_at="midchord"), u_min=0.05, u_max=4.0,
                         n_grid=40)
    qc = flutter_search("onera", system=sec, onera=Onera(), u_min=0.05, u_max=4.0, n_grid=40)
    assert mid.note is None and abs(mid.flutter_speed_m_s / 2.184 - 1) < 0.15
    assert "undamped already" in qc.note and "torsion 1" in qc.note


def _hale(reading):
    """Patil, Hodges & Cesnik (2001)'s HALE wing, clamped (a very stiff root spring), no
    gravity: span 16 m, chord 1 m, EA and centroid at midchord, EI 2e4 N m^2, GJ 1e4 N m^2,
    0.75 kg/m, 0.1 kg m about the EA, rho 0.0889 kg/m^3; 5 flap + 4 torsion modes, 8 elements."""
    m, i_ea = 0.75, 0.1
    blade = Blade(R=16.0, b=0.5, EI=2e4, GJ=1e4, m=m, K_m=math.sqrt(i_ea / m), K_phi=1e9, e=0.0, a=0.0, g=0.0,
                  root="spring")
    return Case(blade=blade, flow=Flow(rho=0.0889), onera=Onera(apparent_mass_at=reading),
                sizes=Sizes(n_flap=5, n_torsion=4, n_elements=8))


@pytest.mark.slow
def test_hale_wing_damped_at_low_speed_in_the_midchord_reading_only():
    """At 5 m/s (the issue's lowest speed; classical flutter 32.51 m/s) every mode is damped in the
    midchord reading; in the paper's reading the torsion branches are not."""
    for u in (5.0,):
        lam_mid, _ = onera_eigenvalues(_hale("midchord"), u)
        lam_qc, _ = onera_eigenvalues(_hale("quarter-chord"), u)
        assert float(jnp.max(jnp.real(lam_mid))) < 0
        assert float(jnp.max(jnp.real(lam_qc))) > 0


@pytest.mark.slow
def test_hale_wing_flutters_near_the_classical_speed_in_the_midchord_reading():
    """Classical (Theodorsen p-k) 32.51 m/s at 22.37 rad/s against the published 32.21 m/s,
    22.61 rad/s (HALE_FLUTTER; Peters' finite-state inflow in place of C(k), a 2 % band for
    that); the midchord reading with the
    NACA 0012 coefficients 35.36 m/s (+8.8 %) at 16.1 rad/s (observed): ONERA's slope
    5.9 < 2 pi, its apparent mass 5.16/pi times the classical one and its one-pole lag in
    place of C(k) keep it from closer. Band: 15 %."""
    cl = flutter_search("classical", case=_hale("midchord"), u_min=1.0, u_max=60.0, n_grid=30)
    mid = flutter_search("onera", case=_hale("midchord"), u_min=1.0, u_max=60.0, n_grid=30)
    assert abs(cl.flutter_speed_m_s - 32.51) < 0.01
    assert abs(cl.flutter_speed_m_s / HALE_FLUTTER[0] - 1) < 0.02
    assert abs(2 * math.pi * cl.flutter_frequency_hz / HALE_FLUTTER[1] - 1) < 0.02
    assert mid.note is None
    assert abs(mid.flutter_speed_m_s / cl.flutter_speed_m_s - 1) < 0.15


def _goland(reading):
    """The Goland wing (Goland 1945; the values of Patil, Hodges & Cesnik 2001), clamped
    (a very stiff root spring), no gravity: half span 6.096 m, chord 1.8288 m, EA at 33 %
    chord (a = -0.34), centroid at 43 % (10 % chord aft of the EA), 35.71 kg/m, 8.64 kg m
    about the EA, EI 9.77e6 N m^2, GJ 0.987e6 N m^2, rho 1.02 kg/m^3; 5 + 4 modes, 8 elements."""
    m, i_ea, c = 35.71, 8.64, 1.8288
    blade = Blade(R=6.096, b=c / 2, EI=9.77e6, GJ=0.987e6, m=m, K_m=math.sqrt(i_ea / m), K_phi=1e12, root="spring",
                  e=-0.10 * c, a=-0.34, g=0.0)
    return Case(blade=blade, flow=Flow(rho=1.02), onera=Onera(apparent_mass_at=reading),
                sizes=Sizes(n_flap=5, n_torsion=4, n_elements=8))


@pytest.mark.slow
def test_goland_wing_torsion_damped_and_flutter_near_classical_in_the_midchord_reading():
    """Classical 146.70 m/s at 69.69 rad/s (observed), against Goland's 137.2 m/s, 70.7 rad/s
    (GOLAND_FLUTTER): +6.9 % in speed, not explained here (the same strip theory; the
    structure's modes are the first suspect) and so not asserted; the midchord reading
    134.13 m/s (-8.6 %) at 57.4 rad/s. Its torsion branches are damped from the bottom of the
    scan, those of the paper's reading are not. Flap 3-5 (917-2733 rad/s, k > 400 at 1 m/s)
    stay marginally undamped in both readings (flap 3: Re p ~ 0.027 1/s per m/s, a damping
    ratio -3e-5 at 1 m/s): the one-pole lag leaves no circulatory plunge damping at high k
    (docs/model.md section 6.1), which no reading of the apparent mass changes."""
    cl = flutter_search("classical", case=_goland("midchord"), u_min=1.0, u_max=250.0, n_grid=30)
    assert abs(cl.flutter_speed_m_s - 146.70) < 0.05  # today's value; GOLAND_FLUTTER beside it
    assert GOLAND_FLUTTER[0] < cl.flutter_speed_m_s
    mid = flutter_search("onera", case=_goland("midchord"), u_min=1.0, u_max=250.0, n_grid=30)
    assert abs(mid.flutter_speed_m_s / cl.flutter_speed_m_s - 1) < 0.15
    for lab, br in mid.branches.items():
        if lab.startswith("torsion"):
            assert br["damping_re_per_s"][0] < 0, lab
    qc = flutter_search("onera", case=_goland("quarter-chord"), u_min=1.0, u_max=250.0, n_grid=30)
    assert qc.branches["torsion 1"]["damping_re_per_s"][0] > 0
