"""The blade in rotation (jaxblade.structure.rotation; docs/model.md section 3.2): the
rotating uniform cantilever against the published table (Hodges & Rutkowski 1981 /
Wright et al. 1982) and the exact power series, the finite-element model of
tests/beam_fe.py with the tension's geometric stiffness, the torsion's closed form, the
nonrotating limit bit for bit, the case files' [rotor] table, and the modes and fan
commands."""

from __future__ import annotations

import dataclasses
import json
import math

import jax
import numpy as np
import pytest

import jaxblade as jb
from jaxblade.compiled import jitted
from jaxblade.casefile import CaseFileError, load_case, parse_case, to_case
from jaxblade.cli.main import main
from jaxblade.params import Blade, Rotor, Sizes
from jaxblade.structure.galerkin import flap_energy_fraction, natural_frequencies, structural_matrices
from jaxblade.structure.rotation import tail_moment, tension
from jaxblade.systems.strip import blade_strip

from ..beam_fe import fe_frequencies_hz
from ..beam_series import rotating_flap_frequencies
from ..reference_values import ROTATING_CANTILEVER_FLAP, ROTATING_CANTILEVER_FLAP1

#: a uniform cantilever with EI = m = R = 1, so that omega_bar = omega (rad/s) and
#: lambda = Omega_R (rad/s); its torsion far above the flap modes looked at
UNIFORM = Blade(R=1.0, b=0.1, EI=1.0, GJ=1.0, m=1.0, K_m=0.001, K_phi=0.0, e=0.0, a=0.0, g=0.0, root="clamped")
SPEEDS = sorted(ROTATING_CANTILEVER_FLAP1)


def _flap(blade, n_flap, speed, hub=0.0, n_quad=160):
    """The flap frequencies (rad/s, ascending) of ``blade`` rotating at ``speed``."""
    sizes = Sizes(n_flap=n_flap, n_torsion=1, n_quad=n_quad)
    f, v = jitted(natural_frequencies)(blade, sizes, Rotor(speed=float(speed), hub_radius=hub))
    frac = np.asarray(jitted(flap_energy_fraction)(blade, sizes, v))
    return 2 * np.pi * np.asarray(f)[frac >= 0.5]


@pytest.fixture(scope="module")
def series():
    """The exact power series' modes 1-3 at each tabulated lambda (one root search each)."""
    return {lam: rotating_flap_frequencies(lam, n_modes=3) for lam in SPEEDS}


@pytest.mark.slow
def test_the_power_series_reproduces_the_published_table(series):
    # the second method of our own, against the table (modes 1-3) to its last digit: the
    # four decimals, within one unit (seen: 8.6e-5 at most, mode 3 at lambda = 6)
    for mode, table in enumerate(ROTATING_CANTILEVER_FLAP):
        for lam, ref in table.items():
            assert series[lam][mode] == pytest.approx(ref, abs=1e-4), (mode, lam)


def test_rotating_cantilever_flap_frequencies_to_a_tenth_of_a_percent(series):
    """Modes 1-3 at lambda = 0..12 with 10 Galerkin flap modes against the published table
    and against the exact series, each to 0.1 % (seen: 2e-5)."""
    worst = 0.0
    for lam in SPEEDS:
        ours = _flap(UNIFORM, 10, lam)[:3]
        exact = series[lam]
        published = [table[lam] for table in ROTATING_CANTILEVER_FLAP]
        assert ours == pytest.approx(published, rel=1e-3), lam
        assert ours == pytest.approx(exact, rel=1e-3), lam
        worst = max(worst, float(np.max(np.abs(ours / exact - 1))))
    assert worst < 1e-4  # what 10 modes give (docs/model.md section 3.2, the check table)


@pytest.mark.slow
def test_the_galerkin_frequencies_converge_from_above_with_the_mode_count(series):
    exact = series[12]
    errs = [(_flap(UNIFORM, n, 12.0)[:3] - exact) / exact for n in (3, 4, 6, 8, 10)]
    for e0, e1 in zip(errs, errs[1:]):
        assert np.all(e1 >= -1e-9) and np.all(e1 <= e0 + 1e-12)  # Rayleigh-Ritz: upper bounds, falling
    assert np.max(errs[1]) > 1e-3 > np.max(errs[-1])  # 4 modes are not enough at lambda = 12; 10 are


def test_hub_offset_against_the_series_and_the_finite_elements():
    # delta = h / R = 1 at lambda = 6: the tension grows by the hub's lever (no published table read here)
    exact = rotating_flap_frequencies(6.0, n_modes=3, delta=1.0)
    assert _flap(UNIFORM, 10, 6.0, hub=1.0)[:3] == pytest.approx(exact, rel=1e-4)
    fe = 2 * np.pi * fe_frequencies_hz(R=1.0, r=[0.0, 1.0], EI=1.0, GJ=1.0, m=1.0, K_m=0.001, e=0.0,
                                       n_el=120, omega_r=6.0, hub=1.0)
    assert fe[:3] == pytest.approx(exact, rel=1e-4)
    assert exact[0] > rotating_flap_frequencies(6.0, n_modes=1)[0] * 1.3  # the hub stiffens


def test_the_finite_elements_with_the_tension_reproduce_the_series():
    for lam in (3.0, 12.0):
        fe = 2 * np.pi * fe_frequencies_hz(R=1.0, r=[0.0, 1.0], EI=1.0, GJ=1.0, m=1.0, K_m=0.001, e=0.0,
                                           n_el=120, omega_r=lam)
        assert fe[:3] == pytest.approx(rotating_flap_frequencies(lam, n_modes=3), rel=1e-4), lam


@pytest.mark.slow
def test_a_tapered_coupled_rotating_blade_against_the_finite_elements():
    """Station tables, the centroid ahead and behind, a root spring and a hub offset: every
    rotation term at once, the Galerkin blade against the FE model (coupled modes)."""
    r = np.array([0.0, 0.4, 1.0])
    kw = dict(EI=np.array([2.0e3, 1.4e3, 0.8e3]), GJ=np.array([1.5e3, 1.1e3, 0.6e3]), m=np.array([4.0, 3.2, 2.0]),
              K_m=np.array([0.06, 0.05, 0.04]), e=np.array([0.02, 0.01, -0.01]))
    blade = Blade(R=3.0, b=0.15, K_phi=3.0e3, a=-0.2, g=0.0, root="spring", r_stations=r, **kw)
    rotor = Rotor(speed=12.0, hub_radius=0.4)
    sizes = Sizes(n_flap=10, n_torsion=8, n_quad=160)
    ours = np.asarray(jitted(natural_frequencies)(blade, sizes, rotor)[0])[:4]  # compiled: 40 % less CPU than op by op
    fe = fe_frequencies_hz(R=3.0, r=r, K_phi=3.0e3, n_el=150, omega_r=12.0, hub=0.4, **kw)[:4]
    assert ours == pytest.approx(fe, rel=2e-4)
    still = np.asarray(jitted(natural_frequencies)(blade, sizes)[0])[:4]
    assert np.all(ours > still)  # every term stiffens (the coupling alone would not)
    # the coupling matters: without it (e = 0 in the rotation terms only) the frequencies move
    no_e = fe_frequencies_hz(R=3.0, r=r, K_phi=3.0e3, n_el=150, omega_r=0.0, **kw)[:4]
    assert not np.allclose(no_e, fe, rtol=1e-3)


def test_tension_is_exact_for_a_piecewise_linear_mass():
    r = np.array([0.0, 0.3, 1.0])
    m = np.array([4.0, 2.5, 1.0])
    x = np.array([0.0, 0.1, 0.3, 0.65, 1.0])
    s = np.linspace(0.0, 1.0, 200_001)
    ms = np.interp(s, r, m)
    for xi, got in zip(x, np.asarray(tail_moment(r, m, x))):
        keep = s >= xi
        assert got == pytest.approx(np.trapezoid((s * ms)[keep], s[keep]), rel=1e-8, abs=1e-12)
    blade = Blade(R=2.0, b=0.1, EI=1.0, GJ=1.0, m=m, K_m=0.05, K_phi=0.0, e=0.0, a=0.0, g=0.0, root="clamped",
                  r_stations=r)
    T = np.asarray(tension(blade, Rotor(speed=3.0, hub_radius=0.5), x))
    for xi, got in zip(x, T):
        keep = s >= xi
        assert got == pytest.approx(9.0 * 2.0 * np.trapezoid((ms * (0.5 + 2.0 * s))[keep], s[keep]), rel=1e-8)


@pytest.mark.slow
@pytest.mark.parametrize("root", ["clamped", "spring"])
def test_torsion_frequency_closed_form(root):
    """A uniform shaft with its centroid on the elastic axis: the propeller moment of the
    thin section, Omega^2 m K_m^2 phi, has the torsional inertia's distribution, so every
    torsion mode keeps its shape and omega^2 = omega_0^2 + Omega_R^2 (docs/model.md 3.2)."""
    blade = Blade(R=2.0, b=0.1, EI=50.0, GJ=40.0, m=2.0, K_m=0.05, K_phi=300.0, e=0.0, a=0.0, g=0.0, root=root)
    sizes = Sizes(n_flap=2, n_torsion=3)
    def tors(f, v):
        """The torsion frequencies (rad/s, ascending) among the coupled modes."""
        return np.sort(2 * np.pi * np.asarray(f)[np.asarray(jitted(flap_energy_fraction)(blade, sizes, v)) < 0.5])

    w0 = tors(*jitted(natural_frequencies)(blade, sizes))
    for W in (10.0, 100.0, 400.0):  # one compiled program for the three speeds
        w = tors(*jitted(natural_frequencies)(blade, sizes, Rotor(speed=W, hub_radius=0.3)))
        assert w**2 == pytest.approx(w0**2 + W**2, rel=1e-10), W
    # the shaft's own closed form at rest: beta_j = (j - 1/2) pi / R clamped
    if root == "clamped":
        assert w0 == pytest.approx((np.arange(1, 4) - 0.5) * np.pi / 2.0 * np.sqrt(40.0 / (2.0 * 0.05**2)), rel=1e-12)


@pytest.mark.slow
def test_the_nonrotating_limit_is_bit_for_bit():
    case = jb.default_case()
    a = structural_matrices(case.blade, case.sizes)
    b = structural_matrices(case.blade, case.sizes, Rotor(speed=0.0, hub_radius=0.7))
    for x, y in ((a.M, b.M), (a.C, b.C), (a.K, b.K)):
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes()
    s0 = blade_strip(case)
    s1 = blade_strip(dataclasses.replace(case, rotor=Rotor()))
    for x, y in zip(jax.tree_util.tree_leaves(s0), jax.tree_util.tree_leaves(s1)):
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes()
    m0, m1 = jb.modes(case), jb.modes(dataclasses.replace(case, rotor=Rotor()))
    assert m0.frequencies_hz.tobytes() == m1.frequencies_hz.tobytes() and m0.labels == m1.labels


@pytest.mark.slow
def test_frequency_is_differentiable_in_the_rotation_speed():
    sizes = Sizes(n_flap=4, n_torsion=1)
    f1 = jax.jit(lambda W: natural_frequencies(UNIFORM, sizes, Rotor(speed=W))[0][0])  # one program, both sides
    g = float(jax.jit(jax.grad(f1))(3.0))
    fd = float((f1(3.0 + 1e-5) - f1(3.0 - 1e-5)) / 2e-5)
    assert g == pytest.approx(fd, rel=1e-6) and g > 0


# ------------------------------------------------------------ case files and the commands

ROTOR = {"speed_rad_s": 40.0, "hub_radius_m": 0.1}


def _parse(rotor, blade=None):
    data = {"rotor": rotor}
    if blade is not None:
        data["blade"] = blade
    return parse_case(data, "r.toml", figure=False)


def test_rotor_table_makes_a_rotor():
    c = to_case(_parse({"rpm": 600.0, "hub_radius_m": 0.2, "advance_ratio": 0.25, "thrust_coefficient": 0.006,
                        "collective_deg": 8.0, "cyclic_deg": [1.0, -2.0], "turbulence": "rotational",
                        "sigma_m_s": 1.5, "length_scale_m": 80.0, "field_spectrum": "dryden"}))
    r = c.rotor
    assert float(r.speed) == pytest.approx(600 * 2 * math.pi / 60) and float(r.hub_radius) == 0.2
    assert float(r.advance_ratio) == 0.25 and float(r.thrust_coefficient) == 0.006
    assert float(r.collective) == pytest.approx(math.radians(8.0))
    assert (float(r.cyclic_cos), float(r.cyclic_sin)) == pytest.approx((math.radians(1.0), math.radians(-2.0)))
    assert r.turbulence == "rotational" and r.field_spectrum == "dryden"
    assert float(r.sigma_w) == 1.5 and float(r.length_scale) == 80.0
    assert float(c.blade.g) == 0.0  # the paper's blade, gravity off under a rotor
    assert to_case(parse_case({}, "n.toml", figure=False)).rotor is None  # no table: not rotating


@pytest.mark.parametrize("rotor, key", [
    ({"speed_rad_s": 40.0, "omega": 1.0}, "rotor.omega"),                       # unknown key
    ({"speed_rad_s": "fast"}, "rotor.speed_rad_s"),                             # wrong type
    ({"speed_rad_s": -1.0}, "rotor.speed_rad_s"),                               # out of range
    ({"speed_rad_s": 40.0, "rpm": 300.0}, "rotor.speed_rad_s"),                 # the speed twice
    ({"hub_radius_m": 0.1}, "rotor.speed_rad_s"),                               # no speed
    ({**ROTOR, "inflow_ratio": 0.02, "thrust_coefficient": 0.005}, "rotor.thrust_coefficient"),
    ({**ROTOR, "cyclic_deg": [1.0]}, "rotor.cyclic_deg"),                       # not two angles
    ({**ROTOR, "cyclic_deg": [1.0, 50.0]}, "rotor.cyclic_deg"),
    ({**ROTOR, "collective_deg": 60.0}, "rotor.collective_deg"),
    ({**ROTOR, "turbulence": "frozen"}, "rotor.turbulence"),
    ({**ROTOR, "advance_ratio": 1.5}, "rotor.advance_ratio"),
    ({**ROTOR, "length_scale_m": 0.0}, "rotor.length_scale_m"),
])
def test_rotor_table_errors_name_the_key_and_the_file(rotor, key):
    with pytest.raises(CaseFileError) as exc:
        to_case(_parse(rotor))
    assert key in str(exc.value) and "r.toml" in str(exc.value)


@pytest.mark.slow
def test_the_examples_read_and_rotate():
    rb = to_case(load_case("examples/rotor_blade.toml", figure=False))
    assert float(rb.rotor.speed) == pytest.approx(750 * 2 * math.pi / 60) and float(rb.blade.g) == 0.0
    pb = to_case(load_case("examples/rotating_paper_blade.toml", figure=False))
    assert float(pb.rotor.speed) == pytest.approx(2 * math.pi * 8.0) and float(pb.blade.g) == 0.0
    assert pb.blade.K_phi == jb.default_case(n_flap=4).blade.K_phi  # the calibrated blade, its weight removed


def _json(capsys, argv):
    capsys.readouterr()
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_modes_case_shows_the_rotating_frequencies(capsys):
    d = _json(capsys, ["modes", "--case", "examples/rotor_blade.toml"])
    W = 750 * 2 * math.pi / 60
    assert d["rotor_speed_rad_s"] == pytest.approx(W) and d["rotor_speed_rpm"] == pytest.approx(750.0)
    assert d["hub_radius_m"] == pytest.approx(0.0635)
    f = np.array(d["frequencies_hz"])
    assert np.array(d["frequencies_per_rev"]) == pytest.approx(f / (W / (2 * math.pi)), rel=1e-12)
    assert d["case"]["rotor"]["speed_rad_s"] == pytest.approx(W)
    # a hingeless blade: the first flap frequency just above 1/rev, far above the 1.49 Hz at rest
    assert d["mode_labels"][0] == "flap 1" and 1.0 < d["frequencies_per_rev"][0] < 1.2
    main(["modes", "--case", "examples/rotor_blade.toml"])
    assert "rotating at Omega_R = 78.5398 rad/s (750.0 rpm" in capsys.readouterr().out


@pytest.mark.slow
def test_fan_json_and_figure(capsys, tmp_path):
    png = tmp_path / "fan.png"
    d = _json(capsys, ["fan", "--case", "examples/rotating_paper_blade.toml", "--speeds", "0", "25", "50",
                       "--out", str(png)])
    assert png.stat().st_size > 10_000 and d["png"] == str(png)
    f = np.array(d["frequencies_hz"])
    assert f.shape == (3, 6) and d["speeds_rad_s"] == [0.0, 25.0, 50.0]
    assert d["frequencies_per_rev"][0] == [None] * 6
    assert np.all(np.diff(f[:, 0]) > 0)  # flap 1 stiffens
    rest = jb.modes(dataclasses.replace(to_case(load_case("examples/rotating_paper_blade.toml", figure=False)),
                                        rotor=None))
    assert f[0] == pytest.approx(rest.frequencies_hz, rel=1e-12)
    assert d["mode_labels"][0][:2] == ["flap 1", "torsion 1"]


def test_fan_title_names_the_case_file_not_its_path(capsys, tmp_path, monkeypatch):
    """Issue 29 (3): the figure's title printed the case file's absolute path; it names
    the file."""
    import os

    import jaxblade.plots.fan as plots_fan

    seen = {}
    real = plots_fan.plot_fan
    monkeypatch.setattr(plots_fan, "plot_fan", lambda fan, **kw: (seen.update(kw), real(fan, **kw))[1])
    _json(capsys, ["fan", "--case", os.path.abspath("examples/rotating_paper_blade.toml"), "--speeds", "0", "25",
                   "--out", str(tmp_path / "fan.png")])
    assert seen["title"] == "fan diagram: case rotating_paper_blade.toml"

@pytest.mark.slow
def test_fan_needs_speeds_and_refuses_bad_ones(capsys):
    assert main(["fan"]) == 2
    assert "--speeds" in capsys.readouterr().err
    case = jb.Case(blade=UNIFORM, sizes=Sizes(n_flap=2, n_torsion=1))
    with pytest.raises(jb.InputError, match="speeds_rad_s"):
        jb.fan(case, [-1.0])
    with pytest.raises(jb.InputError, match="speeds_rad_s"):
        jb.fan(case, [float("nan")])
    assert jb.fan(case, [0.0, 3.0]).frequencies_hz.shape == (2, 3)


def test_rotation_stiffness_is_the_centrifugal_potential_of_the_moving_section():
    """The signs, from the kinematics: two point masses per section (their mass m, first
    moment m e ahead, second moment m K_m^2 about the elastic axis), carried by the flapped,
    foreshortened span and pitched about its tangent, in the exact centrifugal potential
    -1/2 Omega^2 sum m_i (X_i^2 + Y_i^2); its second-order part against 1/2 q^T K_rot q."""
    from jaxblade.structure.rotation import rotation_stiffness
    from jaxblade.structure.shapes import modal_basis

    R, h, W, m, e, K_m = 2.0, 0.3, 7.0, 3.0, 0.04, 0.07
    blade = Blade(R=R, b=0.1, EI=1.0, GJ=1.0, m=m, K_m=K_m, K_phi=5.0, e=e, a=0.0, g=0.0, root="spring")
    sizes = Sizes(n_flap=3, n_torsion=2, n_quad=96)
    K = np.asarray(rotation_stiffness(blade, sizes, Rotor(speed=W, hub_radius=h)))
    basis = modal_basis(blade, sizes)
    xb = np.linspace(0.0, 1.0, 40_001)
    psi1, th = np.asarray(basis.flap(xb, 1)), np.asarray(basis.torsion(xb))
    d = math.sqrt(K_m**2 - e**2)
    pts = [(0.5 * m, e + d), (0.5 * m, e - d)]  # (mass per length, eta ahead of the elastic axis)

    def potential(q):
        wp = psi1 @ q[:3]                       # w' = dw/dx
        phi = th @ q[3:]
        u = -0.5 * np.concatenate([[0.0], np.cumsum(np.diff(xb) * R * 0.5 * (wp[1:] ** 2 + wp[:-1] ** 2))])
        norm = np.sqrt(1.0 + wp**2)
        V = np.zeros_like(xb)
        for mi, eta in pts:
            # the chord turned by phi about the tangent (1, 0, w')/norm: cos(phi) y + sin(phi) n,
            # n = (-w', 0, 1)/norm the section's normal
            X = h + R * xb + u - eta * np.sin(phi) * wp / norm
            Y = eta * np.cos(phi)
            V += -0.5 * W**2 * mi * (X**2 + Y**2 - (h + R * xb) ** 2 - eta**2)
        return np.trapezoid(V, R * xb)

    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.normal(size=5)
        eps = 1e-4
        assert potential(eps * q) / eps**2 == pytest.approx(0.5 * q @ K @ q, rel=1e-6)


@pytest.mark.slow
def test_fan_modes_of_an_uncoupled_blade_cross_instead_of_swapping():
    """Issue 29 (3): with e = 0 the flap and torsion blocks do not couple, so each fan
    column must stay one pure mode: the flap columns are the flap block's own
    eigenvalues (sorted among themselves) and the torsion column the torsion block's,
    computed here with scipy from the blocks alone, whatever the tracking does. The
    strip's flap 5 (85 Hz at rest) passes torsion 1 (104 Hz) near 45 rad/s: the columns
    cross there; sorting by frequency would swap their names."""
    import scipy.linalg

    case = dataclasses.replace(to_case(load_case("examples/rotor_blade.toml", figure=False)),
                               sizes=Sizes(n_flap=6, n_torsion=1))
    speeds = [0.0, 30.0, 60.0, 90.0]
    fan = jb.fan(case, speeds)
    nf = 6
    assert fan.labels[0] == ["flap 1", "flap 2", "flap 3", "flap 4", "flap 5", "torsion 1", "flap 6"]
    assert all(row == fan.labels[0] for row in fan.labels)
    for i, w in enumerate(speeds):
        s = structural_matrices(case.blade, case.sizes, dataclasses.replace(case.rotor, speed=w))
        M, K = np.asarray(s.M), np.asarray(s.K)
        assert np.max(np.abs(K[:nf, nf:])) <= 1e-12 * np.max(np.abs(K))  # uncoupled (e = 0)
        f_flap = np.sqrt(scipy.linalg.eigh(K[:nf, :nf], M[:nf, :nf], eigvals_only=True)) / (2 * math.pi)
        f_tor = np.sqrt(scipy.linalg.eigh(K[nf:, nf:], M[nf:, nf:], eigvals_only=True)) / (2 * math.pi)
        f = fan.frequencies_hz[i]
        assert f[[0, 1, 2, 3, 4, 6]] == pytest.approx(f_flap, rel=1e-9)
        assert f[5] == pytest.approx(f_tor[0], rel=1e-9)
    # they do cross: flap 5 below torsion 1 at rest, above it at 60 rad/s
    assert fan.frequencies_hz[0, 4] < fan.frequencies_hz[0, 5]
    assert fan.frequencies_hz[2, 4] > fan.frequencies_hz[2, 5]


@pytest.mark.slow
def test_fan_notes_modes_that_leave_it_unconverged(capsys):
    """Issue 33: the strip example's fan with 6 flap modes has flap 5 and 6 some per cent
    high at 750-1125 rpm. The fan checks its basis against one with FAN_CHECK_MODES more
    modes and says so (Fan.note, the CLI's note line and JSON) when the frequencies move
    by more than FAN_TRUNCATION_TOL, each mode against the finer basis's mode of the same
    shape. Its amount is at most the error of each named mode against a much larger basis
    (12 flap, 3 torsion: converged for the lowest 8 here), and that error is indeed over
    1 %. With the file's 2 torsion modes the basis's top mode (torsion 2, 311 Hz) lies above
    the added flap 7 and 8: the k-th-lowest comparison paired torsion 2 with flap 7 (a note of
    76 %, not an error of any mode); the mode-by-mode check stays within the named modes'
    errors. At rest the flap shapes are the beam's own modes and the fan carries no note."""
    strip = to_case(load_case("examples/rotor_blade.toml", figure=False))
    speeds = [0.0, 750 * math.pi / 30, 1125 * math.pi / 30]
    ref = jb.fan(dataclasses.replace(strip, sizes=Sizes(n_flap=12, n_torsion=3)), speeds)

    def named_error(fan):  # the largest f / f_ref - 1 of the same-named modes (named at rest, uncoupled)
        return max(float(f[fan.labels[0].index(k)] / r[ref.labels[0].index(k)] - 1)
                   for f, r in zip(fan.frequencies_hz, ref.frequencies_hz) for k in fan.labels[0])

    fan = jb.fan(dataclasses.replace(strip, sizes=Sizes(n_flap=6, n_torsion=1)), speeds)
    err = named_error(fan)
    assert err > 0.01
    assert jb.api.FAN_TRUNCATION_TOL < fan.truncation_rel <= err
    assert "unconverged" in fan.note and "6 flap and 1 torsion" in fan.note
    own = jb.fan(dataclasses.replace(strip, sizes=Sizes(n_flap=6, n_torsion=2)), speeds)
    assert jb.api.FAN_TRUNCATION_TOL < own.truncation_rel <= named_error(own) < 0.1
    rest = jb.fan(dataclasses.replace(strip, sizes=Sizes(n_flap=6, n_torsion=1)), [0.0])
    assert rest.note is None and 0.0 <= rest.truncation_rel < 1e-6
    d = _json(capsys, ["fan", "--case", "examples/rotor_blade.toml", "--n-flap", "6", "--n-torsion", "1",
                       "--rpm", "0", "750", "1125"])
    assert d["note"] == fan.note and d["truncation_rel"] == pytest.approx(fan.truncation_rel, rel=1e-12)
    main(["fan", "--case", "examples/rotor_blade.toml", "--n-flap", "6", "--n-torsion", "1", "--rpm", "750"])
    assert "note: unconverged" in capsys.readouterr().out
