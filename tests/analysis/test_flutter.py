"""Flutter speed at mu = 0 (jaxblade.analysis.flutter): the p-k search against a published
typical-section result and an independent harmonic flutter determinant, the bracket
refinement, ONERA against Theodorsen, the inertial coupling e, and the CLI.

Each search is run once per module (fixtures) on coarse grids: a grid only brackets,
brentq refines, so the grid size does not change the answer.
"""

import json
import math
from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.optimize
import scipy.special

from jaxblade.cli.main import main
from jaxblade.errors import InputError
from jaxblade.analysis.flutter import (
    _classical_branches,
    classical_matrices,
    flutter_search,
    flutter_speed,
    flutter_speed_value,
    onera_eigenvalues,
    onera_section_eigenvalues,
    pk_branch,
    typical_section,
)
from jaxblade.params import Case, Onera
from jaxblade.structure.calibrate import default_blade

from ..compiles import compiles

# Hodges & Pierce, Introduction to Structural Dynamics and Aeroelasticity (2nd ed.,
# ch. 5, the typical-section flutter example): a = -1/5, e = -1/10 (centroid 1/10
# semichord aft of the elastic axis: x_theta = e - a = 1/10), mu = 20, r^2 = 6/25,
# sigma = 2/5; with Theodorsen aerodynamics U_F / (b omega_theta) ~ 2.17, quoted to
# three figures (read from their plots): a 2 % band covers that rounding and the
# plot reading, not a model difference.
HP = dict(a=-0.2, x_theta=0.1, mu_mass=20.0, r2=6 / 25, sigma=0.4)
HP_UF = 2.17
HP_BAND = 0.02


@pytest.fixture(scope="module")
def section():
    return typical_section(**HP)


@pytest.fixture(scope="module")
def hp_classical(section):
    return flutter_search("classical", system=section, u_min=0.05, u_max=4.0, n_grid=40)


def _hp_determinant(U, om):
    """The harmonic flutter determinant of the H&P section in Theodorsen's own
    convention (h DOWN, lift up; Bisplinghoff-Ashley-Halfman 5-308/5-309), written
    independently of jaxblade's w-up matrices: b = omega_theta = rho = 1."""
    a, xt, mu, r2, sg = HP["a"], HP["x_theta"], HP["mu_mass"], HP["r2"], HP["sigma"]
    b, rho = 1.0, 1.0
    m = mu * math.pi * rho * b**2
    k = om * b / U
    h0, h1 = scipy.special.hankel2(0, k), scipy.special.hankel2(1, k)
    C = h1 / (h1 + 1j * h0)
    s = 1j * om  # d/dt of e^{i om t}
    # L (up) and M_ea (nose-up) per unit amplitude of h (down) and alpha
    circ = 2 * math.pi * rho * U * b * C
    L_h = math.pi * rho * b**2 * s**2 + circ * s
    L_a = math.pi * rho * b**2 * (U * s - b * a * s**2) + circ * (U + b * (0.5 - a) * s)
    M_h = math.pi * rho * b**2 * b * a * s**2 + b * (a + 0.5) * circ * s
    M_a = (math.pi * rho * b**2 * (-U * b * (0.5 - a) * s - b**2 * (0.125 + a**2) * s**2)
           + b * (a + 0.5) * circ * (U + b * (0.5 - a) * s))
    # m hdd + S halpha_dd + K_h h = -L;  S hdd + I alpha_dd + K_a alpha = M
    S, I = m * xt * b, m * r2 * b**2
    D = np.array([[m * s**2 + m * sg**2 + L_h, S * s**2 + L_a],
                  [S * s**2 - M_h, I * s**2 + I - M_a]])
    return np.linalg.det(D)


@pytest.mark.slow
def test_typical_section_matches_hodges_pierce(hp_classical):
    r = hp_classical
    assert r.flutter_speed_m_s is not None
    assert abs(r.flutter_speed_m_s / HP_UF - 1) < HP_BAND
    # between the two structural frequencies (0.4 and ~1), a coupled mode
    assert 0.4 < 2 * math.pi * r.flutter_frequency_hz < 1.0


@pytest.mark.slow
def test_typical_section_solves_the_exact_flutter_determinant(hp_classical):
    """At Re p = 0 the p-k point is a root of the harmonic (k-method) determinant."""
    r = hp_classical
    x0 = np.array([r.flutter_speed_m_s, 2 * math.pi * r.flutter_frequency_hz])

    def f(x):
        d = _hp_determinant(*x)
        return [d.real, d.imag]

    x = scipy.optimize.fsolve(f, x0, xtol=1e-13)
    assert np.max(np.abs(np.asarray(f(x)))) < 1e-10
    np.testing.assert_allclose(x0, x, rtol=1e-6)


@pytest.mark.slow
def test_bracket_refinement_hits_a_zero_of_the_damping(section, hp_classical):
    r = hp_classical
    uf, pf = r.flutter_speed_m_s, r.eigenvalue
    lo, hi = r.bracket_m_s
    # one spacing of the grid used (the 40-speed grid is refined once: a branch moved > 0.3)
    assert lo < uf < hi and hi - lo == pytest.approx(3.95 / (len(r.grid_u_m_s) - 1))
    # Re p of the converged branch changes sign across u_F, and is ~0 at u_F
    du = 1e-4
    branch = jax.jit(pk_branch)  # one program each (eagerly, each operation compiles alone)
    re = [float(jnp.real(branch(section, u, pf)[0])) for u in (uf - du, uf, uf + du)]
    assert re[0] < 0 < re[2]
    slope = (re[2] - re[0]) / (2 * du)
    assert abs(re[1]) < abs(slope) * 1e-6  # a zero to ~1e-6 m/s
    # and p is the eigenvalue of the aerodynamic matrices at k = Im(p) b / u0 (the fixed point)
    M, C, K = (np.asarray(m) for m in jax.jit(classical_matrices)(section, uf, pf.imag))
    p = pf
    assert abs(np.linalg.det(M * p**2 + C * p + K)) < 1e-8 * np.linalg.norm(K) ** 2


@pytest.mark.slow
def test_onera_section_against_theodorsen(section, hp_classical):
    """ONERA with Theodorsen's steady slope and apparent mass (a0 = 2 pi, s = pi) on the
    same section: a first-order lag in place of C(k), so the flutter speed differs;
    observed 1.953 against 2.184 (-11 %). Band 20 %: the same mechanism, not the same
    number. With the NACA 0012 coefficients (a0 = 5.9, s = 5.16) the section's pitch
    branch is undamped from u0 -> 0 (ONERA's pitch-rate lag term at high k)."""
    r = flutter_search("onera", system=section, onera=Onera(a0=2 * math.pi, s=math.pi),
                       u_min=0.05, u_max=4.0, n_grid=40)
    assert abs(r.flutter_speed_m_s / hp_classical.flutter_speed_m_s - 1) < 0.20
    lam, _ = jax.jit(onera_section_eigenvalues)(section, Onera(a0=2 * math.pi, s=math.pi), r.flutter_speed_m_s)
    assert abs(float(np.max(np.real(lam)))) < 1e-7


# --- the blade ---------------------------------------------------------------------------

def _blade_case(raw=False, side=1.0, e=None):
    b = default_blade(raw=raw)
    return Case(blade=replace(b, e=side * b.e if e is None else e))


@pytest.fixture(scope="module")
def blade_results():
    """Both models, calibrated and raw, centroid aft; and e = 0 / ahead, calibrated. One
    grid size (40 speeds, refined alike) for every search: each model's programs compile
    once (e = 0 / ahead on 50 speeds gave the same speeds to 1e-10 relative)."""
    out = {}
    for raw in (False, True):
        for model in ("classical", "onera"):
            out[(model, raw, "aft")] = flutter_speed(_blade_case(raw, -1.0), model, u_min=0.5, u_max=40.0,
                                                     n_grid=40)
    for model in ("classical", "onera"):
        out[(model, False, "e0")] = flutter_speed(_blade_case(e=0.0), model, u_min=0.5, u_max=100.0, n_grid=40)
        out[(model, False, "ahead")] = flutter_speed(_blade_case(), model, u_min=0.5, u_max=100.0, n_grid=40)
    return out


@pytest.mark.slow
def test_aft_centroid_calibrated_blade_flutters_below_23(blade_results):
    """docs/model.md section 1: the aft reading puts the calibrated blade past flutter at
    the paper's u0 = 23 m/s, in both models (observed 20.07 m/s classical, 19.48 m/s
    ONERA), a coupled oscillation between the first flap and torsion frequencies."""
    for model in ("classical", "onera"):
        r = blade_results[(model, False, "aft")]
        assert r.flutter_speed_m_s < 23.0
        assert 10.0 < r.flutter_frequency_hz < 17.8
        assert r.mode == "flap 1" and 0.05 < r.energy_shares["torsion 1"] < 0.5


@pytest.mark.slow
def test_aft_centroid_raw_blade_flutters_within_ten_percent_of_23(blade_results):
    """The raw blade (uncalibrated K_phi: torsion at 19.2 Hz) flutters a little above
    23 m/s (observed 24.50 classical, 23.78 ONERA): 'within a few percent'."""
    for model in ("classical", "onera"):
        r = blade_results[(model, True, "aft")]
        assert 23.0 < r.flutter_speed_m_s < 23.0 * 1.10
        assert r.flutter_speed_m_s > blade_results[(model, False, "aft")].flutter_speed_m_s


def test_onera_and_classical_agree_within_band(blade_results):
    """Different aerodynamic models (a0 = 5.9 against 2 pi, a one-pole lag against
    C(k)): observed gaps of about 3 % (aft 19.48 / 20.07, raw 23.78 / 24.50, e = 0
    32.4 / 48.8 is the exception: the lightly damped torsion branch is where the two
    lag models differ most). Asserted: 10 % for the aft-centroid flutter, and the
    same branch and similar frequency."""
    for raw in (False, True):
        c, o = blade_results[("classical", raw, "aft")], blade_results[("onera", raw, "aft")]
        assert abs(o.flutter_speed_m_s / c.flutter_speed_m_s - 1) < 0.10
        assert abs(o.flutter_frequency_hz / c.flutter_frequency_hz - 1) < 0.10
        assert o.mode == c.mode


def test_inertial_coupling_orders_the_flutter_speed(blade_results):
    """e = 0 (no inertial coupling) raises the aft case's flutter speed; the centroid
    ahead (the mass-balance cure) raises it further: there the first loss of
    stability is a static divergence (frequency 0), not a flutter."""
    for model in ("classical", "onera"):
        aft = blade_results[(model, False, "aft")].flutter_speed_m_s
        r0 = blade_results[(model, False, "e0")]
        ahead = blade_results[(model, False, "ahead")]
        assert aft < r0.flutter_speed_m_s < ahead.flutter_speed_m_s
        assert r0.flutter_frequency_hz > 1.0
        assert ahead.flutter_frequency_hz < 1e-3 and ahead.to_json()["kind"] == "divergence"


@pytest.mark.slow
def test_onera_blade_refinement_is_a_zero_of_the_direct_eigenvalues(blade_results):
    r = blade_results[("onera", False, "aft")]
    case = _blade_case(side=-1.0)
    du = 1e-4
    eig = jax.jit(onera_eigenvalues)  # one program (eagerly, each operation compiles alone)
    lam_lo, lam_hi = (np.asarray(eig(case, r.flutter_speed_m_s + s * du)[0]) for s in (-1, 1))
    near = lambda lam: lam[np.argmin(np.abs(lam - r.eigenvalue))]  # noqa: E731
    assert near(lam_lo).real < 0 < near(lam_hi).real
    assert abs(near(lam_hi) - r.eigenvalue) < 1e-2


def test_search_refuses_bad_input_before_compiling(section):
    with pytest.raises(InputError, match="model"):
        flutter_search("theodorsen", system=section)
    with pytest.raises(InputError, match="u_max"):
        flutter_search("classical", system=section, u_max=-1.0)
    with pytest.raises(InputError, match="u_max"):
        flutter_search("classical", system=section, u_min=2.0, u_max=1.0)
    with pytest.raises(InputError, match="onera"):
        flutter_search("onera", system=section)


# --- CLI ---------------------------------------------------------------------------------

@pytest.mark.slow
def test_cli_no_flutter_below_u_max_is_null_with_note(capsys):
    rc = main(["flutter", "--model", "classical", "--centroid", "aft", "--u-max", "10", "--grid", "8", "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["flutter_speed_m_s"] is None and "no flutter below u_max" in d["note"]
    assert len(d["grid_u_m_s"]) == 8 and max(d["grid_max_re_per_s"]) < 0


@pytest.mark.parametrize("argv, name", [
    (["--model", "nope"], "--model"),
    (["--u-max", "0"], "--u-max"),
    (["--u-max", "nan"], "--u-max"),
    (["--u-min", "5", "--u-max", "4"], "--u-max"),
    (["--grid", "2"], "--grid"),
])
def test_cli_bad_input_one_line_exit_2(capsys, argv, name):
    rc = main(["flutter", *argv, "--json"])
    err = capsys.readouterr().err
    assert rc == 2 and name in err and err.strip().count("\n") == 0


@pytest.mark.slow
@pytest.mark.parametrize("model", ["classical", "onera"])
def test_flutter_speed_gradient_matches_finite_differences(model):
    """d u_F / d x_theta of the typical section by the implicit Newton step, against
    central differences of the full search (brentq to 1e-10, step 1e-4: FD error
    ~1e-6 relative). The value and the derivative in one compiled program (evaluated
    eagerly, their operations compiled one by one: 9 s of CPU against 1.4 s, classical);
    the searches on the grid and ONERA coefficients of the module's other searches of
    this section (hp_classical, test_onera_section_against_theodorsen): their programs."""
    on = Onera(a0=2 * math.pi, s=math.pi)
    kw = dict(onera=on, u_min=0.05, u_max=4.0, n_grid=40, xtol=1e-11)

    def search(xt):
        return flutter_search(model, system=typical_section(**{**HP, "x_theta": xt}), **kw)

    r = search(HP["x_theta"])
    f = lambda xt: flutter_speed_value(r, system=typical_section(**{**HP, "x_theta": xt}), onera=on)  # noqa: E731
    v, g = jax.jit(jax.value_and_grad(f))(HP["x_theta"])
    assert float(v) == pytest.approx(r.flutter_speed_m_s, abs=1e-9)
    g = float(g)
    h = 1e-4
    fd = (search(HP["x_theta"] + h).flutter_speed_m_s - search(HP["x_theta"] - h).flutter_speed_m_s) / (2 * h)
    assert g == pytest.approx(fd, rel=1e-5)
    assert g < 0  # moving the centroid aft lowers the flutter speed


@pytest.mark.slow
@pytest.mark.parametrize("model", ["classical", "onera"])
def test_a_second_search_with_new_values_compiles_nothing(model):
    # the strip and the coefficients are arguments of module-level jitted functions (the
    # grid of the module's other searches of the section: the first run may compile nothing too)
    def run(xt):
        return flutter_search(model, system=typical_section(**{**HP, "x_theta": xt}), onera=Onera(lam=xt),
                              u_min=0.05, u_max=4.0, n_grid=40)

    first = run(0.1)
    with compiles() as n:
        second = run(0.12)
    assert n() == 0 and first.flutter_speed_m_s != second.flutter_speed_m_s


@pytest.mark.slow
def test_cli_onera_wing_unstable_at_u_min_exits_3_and_damping_cures_it(capsys, tmp_path):
    """Issue 29 (1): the HALE wing with ONERA at the quarter-chord reading has torsion
    branches undamped from u0 -> 0 (zero structural damping). Not 'no flutter': the
    status says 'unstable at u_min' with the mode and its growth, exit 3, the remedy in
    the message; with 2 % structural damping (the remedy it names) the wing is damped
    at u_min. Every tracked branch is a root of its own (no two identical). The V-g
    curves go to --csv (g = 2 Re p / |Im p| beside Re p)."""
    csv_path = tmp_path / "vg.csv"
    argv = ["flutter", "--case", "examples/hale_wing.toml", "--u-max", "10", "--grid", "8",
            "--n-flap", "2", "--n-torsion", "2", "--n-elements", "4", "--json"]
    rc = main([*argv, "--csv", str(csv_path)])
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert rc == 3 and d["status"] == "unstable at u_min"
    u = d["unstable_at_u_min"]
    assert u["mode"].startswith("torsion") and u["growth_rate_per_s"] > 0 and u["u_m_s"] == 0.5
    assert "damping_ratio" in cap.err and "--apparent-mass-at midchord" in cap.err
    br = d["branches"]
    names = list(br)
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            assert br[names[a]]["damping_re_per_s"] != br[names[b]]["damping_re_per_s"]
    rows = csv_path.read_text().splitlines()
    assert rows[0] == "u0_m_s,branch,re_p_per_s,damping_g,frequency_hz" and len(rows) == 1 + 8 * len(names)
    re_p, g, f = (float(x) for x in rows[1].split(",")[2:])
    assert g == pytest.approx(2 * re_p / (2 * math.pi * f), rel=1e-6)

    damped = tmp_path / "hale_damped.toml"
    damped.write_text(open("examples/hale_wing.toml").read().replace("root = \"clamped\"",
                                                                         "root = \"clamped\"\ndamping_ratio = 0.02"))
    argv[2] = str(damped)
    rc = main(argv)
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["status"] == "none in range" and d["unstable_at_u_min"] is None


def _pk_residual(strip, u, p):
    """|p - the nearest eigenvalue of the system matched at p's own frequency| / |p|: 0 at
    a p-k root (numpy's eig on the Eq. 16 matrices at k = Im(p) b / u)."""
    M, C, K = (np.asarray(x) for x in classical_matrices(strip, u, max(abs(p.imag), 1e-9)))
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    return float(np.min(np.abs(np.linalg.eigvals(A) - p)) / abs(p))


@pytest.mark.slow
def test_classical_branches_keep_two_distinct_roots_where_they_approach():
    """A typical section (H&P's, but sigma = 0.8, x_theta = 0.05, the axis at the quarter
    chord) whose plunge and pitch p-k branches approach near 1.5 b omega_theta: the
    nearest-eigenvalue continuation alone put both branches on the plunge root from
    1.57 on (the pitch root lost). Tracked by MAC with the fallen branch restarted,
    the two branches are distinct at every speed and each is a p-k root of its own
    matched system; the flutter speed is the plunge branch's crossing either way."""
    s = typical_section(**{**HP, "sigma": 0.8, "x_theta": 0.05, "a": -0.5})
    r = flutter_search("classical", system=s, u_min=0.05, u_max=4.0, n_grid=40)
    P = np.stack([r.branches[k]["damping_re_per_s"] + 2j * np.pi * r.branches[k]["frequency_hz"]
                  for k in r.branches], axis=1)
    assert np.min(np.abs(P[:, 0] - P[:, 1]) / np.abs(P[:, 0])) > 1e-2
    assert max(_pk_residual(s, u, p) for u, row in zip(r.grid_u_m_s, P) for p in row) < 1e-10
    assert r.note is None and r.status == "flutter" and r.branch == "flap 1"
    assert 2.0 < r.flutter_speed_m_s < 2.7  # the plunge root's Re p: -0.0028 at 2.28, +0.001 at 2.38


@pytest.mark.slow
def test_classical_branches_of_uncoupled_modes_cross():
    """Two uncoupled modes (shapes e1 and e2) whose frequencies cross, given per speed
    in ascending frequency (as a sort would return them): the MAC tracking keeps each
    branch on its own shape, so the two frequency curves cross instead of swapping."""
    us = np.linspace(0.0, 1.0, 11)
    f1, f2 = 1.0 + 0.5 * us, 1.5 - 0.5 * us + 0.01  # cross between u = 0.5 and 0.6
    p_struct = np.array([1j * f1[0], 1j * f2[0]])
    p = np.empty((11, 2), complex)
    vec = np.zeros((11, 2, 4), complex)
    for i in range(11):
        roots = sorted([(f1[i], 0), (f2[i], 1)])
        for slot, (f, shape) in enumerate(roots):
            p[i, slot] = -0.01 + 1j * f
            vec[i, slot, shape], vec[i, slot, 2 + shape] = 1.0, p[i, slot]
    out = _classical_branches(p, vec, p_struct, np.eye(2), np.eye(2))
    np.testing.assert_allclose(out[:, 0].imag, f1)
    np.testing.assert_allclose(out[:, 1].imag, f2)
