"""General blades (issue 15): station tables, the clamped root, gravity's sign, damping
per coordinate, the classical lift slope, case files with [blade] keys and --case, and
the published wings (Goland, the HALE wing of Patil, Hodges & Cesnik) beside ours."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg

import jaxblade
from jaxblade.compiled import jitted
from jaxblade.aero.classical import classical_loads
from jaxblade.casefile import CaseFileError, load_case, to_case
from jaxblade.cli.main import main
from jaxblade.errors import InputError
from jaxblade.params import Blade, Classical, Sizes, raw_blade
from jaxblade.structure import natural_frequencies, structural_matrices

from . import reference_values as ref
from .beam_fe import fe_frequencies_hz

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

# the tapered blade of examples/tapered_blade.toml
R_ST = np.array([0.0, 0.5, 1.0])
TAPER = dict(EI=np.array([2.0e4, 1.2e4, 0.6e4]), GJ=np.array([1.5e4, 1.0e4, 0.5e4]), m=np.array([6.0, 4.5, 3.0]),
             K_m=np.sqrt(np.array([0.06, 0.04, 0.025]) / np.array([6.0, 4.5, 3.0])), e=np.array([0.0, -0.01, -0.02]))


def _tapered(**kw):
    vals = dict(R=6.0, b=0.25, a=-0.2, K_phi=2.0e4, g=9.80665, root="spring", r_stations=R_ST, **TAPER)
    vals.update(kw)
    return Blade(**vals)


def _freqs(blade, n_flap=3, n_torsion=2, n_quad=96):
    return np.asarray(jitted(natural_frequencies)(blade, Sizes(n_flap=n_flap, n_torsion=n_torsion, n_quad=n_quad))[0])


# ------------------------------------------------------------ the structure


@pytest.mark.slow
def test_uniform_table_equals_scalars():
    """A table of constant values is the uniform blade (a second path through the
    integrals: properties inside them, at the quadrature points)."""
    b = raw_blade()
    r = np.array([0.0, 0.3, 1.0])
    tab = dataclasses.replace(b, r_stations=r, EI=np.full(3, float(b.EI)), m=np.full(3, float(b.m)),
                              e=np.full(3, float(b.e)))
    s0, s1 = jitted(structural_matrices)(b, Sizes()), jitted(structural_matrices)(tab, Sizes())
    for x, y in ((s0.M, s1.M), (s0.K, s1.K)):
        np.testing.assert_allclose(np.asarray(y), np.asarray(x), rtol=1e-12, atol=1e-12 * float(jnp.max(jnp.abs(x))))


def test_clamped_root_is_the_stiff_spring_limit_and_closed_form():
    """HALE data (e = 0, no gravity): the clamped torsion frequency is (pi/2L) sqrt(GJ/I),
    the flap ones beta^2 sqrt(EI/(m L^4)); a spring K_phi -> infinity tends to it."""
    h = ref.HALE
    kw = dict(R=h["span_m"], b=h["semichord_m"], EI=h["EI"], GJ=h["GJ"], m=h["m"], K_m=math.sqrt(h["I"] / h["m"]),
              e=0.0, a=0.0, g=0.0)
    f = _freqs(Blade(K_phi=0.0, root="clamped", **kw)) * 2 * np.pi
    flap = [lam**2 * math.sqrt(h["EI"] / (h["m"] * h["span_m"] ** 4)) for lam in ref.CLAMPED_FREE_ROOTS[:2]]
    tors = math.pi / (2 * h["span_m"]) * math.sqrt(h["GJ"] / h["I"])
    np.testing.assert_allclose(f[:3], [flap[0], flap[1], tors], rtol=1e-7)
    stiff = _freqs(Blade(K_phi=1e9, root="spring", **kw)) * 2 * np.pi
    np.testing.assert_allclose(stiff[2], tors, rtol=1e-5)


def test_gravity_sign():
    """Upright (g > 0) softens flap, hanging (g < 0) stiffens it, 0 is off."""
    f = {g: _freqs(_tapered(g=g))[0] for g in (9.81, 0.0, -9.81)}
    assert f[9.81] < f[0.0] < f[-9.81]


@pytest.mark.slow
def test_damping_one_per_coordinate():
    b = _tapered()
    z = np.array([0.01, 0.02, 0.03, 0.04, 0.05])
    s = jitted(structural_matrices)(dataclasses.replace(b, zeta=z), Sizes())
    np.testing.assert_allclose(np.diag(np.asarray(s.C)), 2 * z * np.sqrt(np.diag(s.K) * np.diag(s.M)), rtol=1e-14)
    one = jitted(structural_matrices)(dataclasses.replace(b, zeta=0.02), Sizes())
    each = jitted(structural_matrices)(dataclasses.replace(b, zeta=np.full(5, 0.02)), Sizes())
    np.testing.assert_array_equal(np.asarray(one.C), np.asarray(each.C))
    with pytest.raises(InputError, match="zeta"):
        jitted(structural_matrices)(dataclasses.replace(b, zeta=np.full(4, 0.02)), Sizes())


@pytest.mark.parametrize("bad, name", [
    (dict(r_stations=np.array([0.0, 0.6, 0.5, 1.0])), "r_stations"),
    (dict(r_stations=np.array([0.1, 0.5, 1.0])), "r_stations"),
    (dict(EI=np.array([2.0e4, -1.0, 0.6e4])), "EI"),
    (dict(EI=np.array([2.0e4, 0.6e4])), "EI"),
    (dict(b=np.array([0.25, 0.2])), "Blade.b"),
    (dict(b=np.array([0.25, -0.2, 0.15])), "Blade.b"),
    (dict(a=np.array([0.0, 1.2, 0.0])), "Blade.a"),
    (dict(b=np.array([0.25, 0.2, 0.01]), e=np.array([0.0, -0.01, -0.03])), "Blade.e"),
    (dict(root="pinned"), "root"),
])
def test_blade_refuses(bad, name):
    with pytest.raises(InputError, match=name):
        _tapered(**bad)


@pytest.mark.slow
def test_tapered_blade_against_finite_elements():
    """The tapered blade on a root spring, upright under gravity, against a finite-element
    model of the same beam (tests/beam_fe.py: 120 Hermite cubic flap and linear torsion
    elements): the first five coupled frequencies within 0.1 % with 5 modes per family,
    and closer with 8 (the convergence: docs/model.md section 3.1)."""
    fe = fe_frequencies_hz(R=6.0, r=R_ST, g=9.80665, K_phi=2.0e4, n_el=120, **TAPER)[:5]
    err = {}
    for n in (5, 8):
        f = _freqs(_tapered(), n_flap=n, n_torsion=n, n_quad=120)[:5]
        err[n] = np.max(np.abs(f / fe - 1))
    assert err[5] < 1e-3, err
    assert err[8] < 1e-4, err
    assert err[8] < err[5] / 5


def _torsion_fe_hz(R, r, GJ, I, n_el):
    """An independent model of the clamped-free torsion of a blade whose GJ and inertia per
    length I are piecewise-linear on the stations r (x/R), as the docs state them: linear
    elements with consistent mass, 3-point Gauss per element (exact for these products)."""
    x = np.linspace(0.0, 1.0, n_el + 1)
    g, w = np.polynomial.legendre.leggauss(3)
    s = 0.5 * (g + 1.0)
    h = R / n_el
    xs = x[:-1, None] + s[None, :] / n_el  # (E, G) in x/R
    N = np.stack([1 - s, s], 1)
    dN = np.array([-1.0, 1.0]) / h
    Me = np.einsum("g,eg,ga,gb->eab", 0.5 * w * h, np.interp(xs, r, I), N, N)
    Ke = np.einsum("g,eg,a,b->eab", 0.5 * w * h, np.interp(xs, r, GJ), dN, dN)
    M, K = np.zeros((n_el + 1,) * 2), np.zeros((n_el + 1,) * 2)
    idx = np.arange(n_el)[:, None] + np.arange(2)
    np.add.at(M, (idx[:, :, None], idx[:, None, :]), Me)
    np.add.at(K, (idx[:, :, None], idx[:, None, :]), Ke)
    return np.sqrt(scipy.linalg.eigh(K[1:, 1:], M[1:, 1:], eigvals_only=True)[:3]) / (2 * np.pi)


@pytest.mark.slow
def test_inertia_table_is_interpolated_as_written(tmp_path):
    """[blade.stations] mass_kg_m and inertia_kg_m tables that are not proportional: the
    torsion frequencies (e = 0, clamped, so torsion alone) are those of the inertia per
    length piecewise-linear as written (an FE model above, Richardson-extrapolated from
    400 and 800 elements), converging with the mode count; interpolating the radius of
    gyration sqrt(I/m) instead (the Blade's K_m table) is 0.9-3.4 % off here."""
    r, GJ, m, I = [0.0, 0.3, 1.0], [1.2e4, 0.9e4, 0.3e4], [6.0, 2.0, 3.0], [0.02, 0.09, 0.01]
    text = (f"[blade]\nspan_m = 4.0\nsemichord_m = 0.2\nEI_N_m2 = 1.0e4\ncg_ahead_of_ea_m = 0.0\n"
            f"ea_aft_of_midchord = 0.0\n[blade.stations]\nr_over_R = {r}\nGJ_N_m2 = {GJ}\nmass_kg_m = {m}\n"
            f"inertia_kg_m = {I}\n")
    blade = to_case(load_case(_write(tmp_path, text), figure=False)).blade
    f400, f800 = (_torsion_fe_hz(4.0, r, GJ, I, n) for n in (400, 800))
    fe = (4 * f800 - f400) / 3  # linear elements: O(h^2)

    def torsion_hz(b, n):
        s = jitted(structural_matrices)(b, Sizes(n_flap=1, n_torsion=n, n_quad=120))
        Mp, Kp = np.asarray(s.M)[1:, 1:], np.asarray(s.K)[1:, 1:]
        return np.sqrt(scipy.linalg.eigh(Kp, Mp, eigvals_only=True)[:3]) / (2 * np.pi)

    err = {n: np.max(np.abs(torsion_hz(blade, n) / fe - 1)) for n in (4, 12)}
    assert err[12] < 2e-5 and err[12] < err[4] / 100, err
    gyration = dataclasses.replace(blade, I=None, K_m=np.sqrt(np.array(I) / np.array(m)))
    assert np.min(np.abs(torsion_hz(gyration, 12) / fe - 1)) > 2e-3


def test_lift_slope():
    """The circulatory lift scales with Classical.lift_slope; the apparent mass does not;
    the default is the thin airfoil's 2 pi (and the default case's part)."""
    assert jaxblade.default_case(raw=True).classical == Classical()
    assert float(Classical().lift_slope) == 2 * math.pi
    args = (0.1, -0.2, 1.2, 20.0, 20.0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0 + 0j, 0.0)
    l0, _ = classical_loads(*args)
    l1, _ = classical_loads(*args, lift_slope=5.7)
    np.testing.assert_allclose(float(l1), float(l0) * 5.7 / (2 * math.pi), rtol=1e-14)
    with pytest.raises(InputError, match="lift_slope"):
        Classical(lift_slope=-1.0)


# ------------------------------------------------------------ case files


def _write(tmp_path, text, name="c.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


OWN = """[blade]
span_m = 6.0
semichord_m = 0.25
EI_N_m2 = 2.0e4
GJ_N_m2 = 1.0e4
mass_kg_m = 5.0
inertia_kg_m = 0.05
cg_ahead_of_ea_m = 0.0
ea_aft_of_midchord = 0.0
"""


def test_case_file_explicit_blade(tmp_path):
    c = to_case(load_case(_write(tmp_path, OWN + "[flow]\nrho_kg_m3 = 1.02\n"), figure=False))
    b = c.blade
    assert (b.root, float(b.g), float(b.zeta), float(c.flow.rho)) == ("clamped", 0.0, 0.0, 1.02)
    assert float(b.I) == 0.05 and b.K_m is None  # the inertia as written
    t = to_case(load_case(EXAMPLES / "tapered_blade.toml", figure=False)).blade
    np.testing.assert_allclose(np.asarray(t.EI), TAPER["EI"])
    np.testing.assert_array_equal(np.asarray(t.I), [0.06, 0.04, 0.025])
    assert t.root == "spring" and float(t.K_phi) == 2.0e4


def test_case_file_preset(tmp_path):
    c = to_case(load_case(_write(tmp_path, '[blade]\npreset = "tang-dowell-1995"\ncalibrated = false\n'),
                          figure=False))
    assert c.blade == jaxblade.default_case(raw=True).blade


@pytest.mark.parametrize("text, key", [
    (OWN + "stiffness = 3.0\n", "blade.stiffness"),
    (OWN.replace("EI_N_m2 = 2.0e4", 'EI_N_m2 = "stiff"'), "blade.EI_N_m2"),
    (OWN.replace("EI_N_m2 = 2.0e4", "EI_N_m2 = -2.0e4"), "blade.EI_N_m2"),
    (OWN.replace("EI_N_m2 = 2.0e4\n", "") + "[blade.stations]\nr_over_R = [0.0, 0.7, 0.5, 1.0]\n"
     "EI_N_m2 = [1.0, 1.0, 1.0, 1.0]\n", "blade.stations.r_over_R"),
    (OWN.replace("EI_N_m2 = 2.0e4\n", "") + "[blade.stations]\nr_over_R = [0.0, 0.5, 0.9]\n"
     "EI_N_m2 = [1.0, 1.0, 1.0]\n", "blade.stations.r_over_R"),
    (OWN.replace("EI_N_m2 = 2.0e4\n", "") + "[blade.stations]\nr_over_R = [0.0, 1.0]\n"
     "EI_N_m2 = [1.0e4, -1.0]\n", "blade.stations.EI_N_m2"),
    (OWN + "[blade.stations]\nr_over_R = [0.0, 1.0]\nEI_N_m2 = [1.0e4, 1.0e4]\n", "blade.stations.EI_N_m2"),
    (OWN.replace("GJ_N_m2 = 1.0e4\n", ""), "blade.GJ_N_m2"),
    (OWN + 'preset = "tang-dowell-1995"\n', "blade.preset"),
    (OWN + 'root = "spring"\n', "blade.root_spring_N_m_rad"),
    (OWN + "damping_ratio = [0.01, 0.02]\n", "blade.damping_ratio"),
])
def test_case_file_refuses(tmp_path, text, key):
    p = _write(tmp_path, text)
    with pytest.raises(CaseFileError) as e:
        to_case(load_case(p, figure=False))
    assert key in str(e.value) and str(p) in str(e.value)


def test_cli_case_bad_file_one_line(tmp_path, capsys):
    """In this process (the command's exit code and stderr line; a bad case file's exit 2
    and one stderr line as a separate process: tests/cli/test_bad_input.py's
    test_bad_input_subprocess[case-wrong-type])."""
    p = _write(tmp_path, OWN + "stiffness = 3.0\n")
    capsys.readouterr()
    assert main(["modes", "--case", str(p)]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and len(cap.err.strip().splitlines()) == 1
    assert "blade.stiffness" in cap.err and str(p) in cap.err


@pytest.mark.slow
def test_cli_modes_case_and_override(capsys):
    """modes --case: the file's blade and mode counts; --n-flap / --n-torsion given on
    the command line override the file. (In this process: what the command prints; a bad
    case file's exit and stderr as a process: tests/cli/test_bad_input.py.)"""
    import json

    capsys.readouterr()
    assert main(["modes", "--case", str(EXAMPLES / "hale_wing.toml"), "--n-flap", "2", "--n-torsion", "1",
                 "--json"]) == 0
    f = np.array(json.loads(capsys.readouterr().out)["frequencies_hz"]) * 2 * np.pi
    h = ref.HALE
    flap = [lam**2 * math.sqrt(h["EI"] / (h["m"] * h["span_m"] ** 4)) for lam in ref.CLAMPED_FREE_ROOTS[:2]]
    np.testing.assert_allclose(f, [*flap, math.pi / (2 * h["span_m"]) * math.sqrt(h["GJ"] / h["I"])], rtol=1e-7)


# ------------------------------------------------------------ the published wings


def _goland(inertia_about="ea", n_flap=5, n_torsion=4):
    c = to_case(load_case(EXAMPLES / "goland_wing.toml", figure=False))
    g = ref.GOLAND
    I_ea = g["I"] if inertia_about == "ea" else g["I"] + g["m"] * g["cg_aft_of_ea_m"] ** 2
    blade = dataclasses.replace(c.blade, I=I_ea)
    return dataclasses.replace(c, blade=blade, sizes=Sizes(n_flap=n_flap, n_torsion=n_torsion, n_elements=8))


def test_goland_frequencies():
    """Ours (5 flap + 4 torsion modes, I = 8.64 kg m about the elastic axis) beside the
    quoted 49.6 / 97.0 / 248 rad/s: 48.15 / 95.70 / 243.7 rad/s, 1.3-2.9 % lower; the
    Rayleigh-Ritz values converge from above, so the difference is in the data, not
    the mode count (docs/model.md section 3.1)."""
    f = jaxblade.modes(_goland()).frequencies_hz[:3] * 2 * np.pi
    rel = f / np.array(ref.GOLAND_FREQUENCIES_RAD_S) - 1
    assert np.all(rel < 0) and np.all(rel > -0.035), rel


@pytest.mark.slow
def test_goland_flutter_both_inertia_readings():
    """Classical (Theodorsen, p-k) flutter of the Goland wing beside Goland's 137.2 m/s,
    70.7 rad/s: I about the elastic axis gives 136.95 m/s, 70.0 rad/s (within 0.2 % and
    1 %); I about the centroid (I_ea = 9.83 kg m) 128.1 m/s, 68.5 rad/s (7 % low)."""
    # the grid only brackets (refined until resolved), brentq refines: 16 speeds give the
    # speeds of 60 to 1e-12 (Goland) and 5e-10 (HALE), relative
    ea = jaxblade.flutter(_goland("ea"), "classical", u_min=50.0, u_max=250.0, n_grid=16)
    cg = jaxblade.flutter(_goland("cg"), "classical", u_min=50.0, u_max=250.0, n_grid=16)
    assert abs(ea.flutter_speed_m_s / ref.GOLAND_FLUTTER_M_S - 1) < 0.005
    assert abs(ea.flutter_frequency_hz * 2 * np.pi / ref.GOLAND_FLUTTER_RAD_S - 1) < 0.015
    assert cg.flutter_speed_m_s < 0.95 * ref.GOLAND_FLUTTER_M_S


@pytest.mark.slow
def test_hale_flutter():
    """Classical (Theodorsen, p-k) flutter of the HALE wing, 5 flap + 4 torsion modes,
    beside Patil, Hodges & Cesnik's 32.21 m/s, 22.61 rad/s: 32.51 m/s, 22.37 rad/s
    (+0.9 %, -1.1 %; theirs is a geometrically exact beam with finite-state
    aerodynamics)."""
    c = to_case(load_case(EXAMPLES / "hale_wing.toml", figure=False))
    r = jaxblade.flutter(c, "classical", u_min=5.0, u_max=60.0, n_grid=16)
    assert abs(r.flutter_speed_m_s / ref.HALE_FLUTTER_M_S - 1) < 0.015
    assert abs(r.flutter_frequency_hz * 2 * np.pi / ref.HALE_FLUTTER_RAD_S - 1) < 0.015
