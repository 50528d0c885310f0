"""``jaxblade variance`` (cli/cmd_variance.py): the stall model's options, refused by
name before any compile where they do not apply; an unstable example's refusal names its
way out."""

import math

import pytest

from jaxblade import casefile
from jaxblade.aero.stall import COEFFICIENT_SETS
from jaxblade.cli.cmd_variance import stall_of_args, variance_case
from jaxblade.cli.main import build_parser, given_options, main
from jaxblade.cli.output import case_echo, stall_echo

STALL = ["--stall", "--alpha-stall-deg", "12", "--post-stall-slope", "0"]
SMALL = ["--n-flap", "2", "--n-torsion", "1", "--n-elements", "2", "--bins", "4"]


@pytest.mark.slow
@pytest.mark.parametrize("argv, named", [
    (["--method", "onera-exact", *STALL], "--stall"),  # a linear method
    (["--method", "onera-mc", "--stall-r0", "0.3"], "--stall-r0"),  # an override without --stall
    (["--method", "onera-mc", "--stall", "--post-stall-slope", "0"], "--alpha-stall-deg"),  # no break point
    (["--method", "onera-mc", *STALL[:2], "95", *STALL[3:]], "--alpha-stall-deg"),
    (["--method", "onera-mc", *STALL, "--stall-a0", "-1"], "--stall-a0"),
    (["--method", "onera-mc", *STALL], "--dt"),  # the default 1/800 s: h_tau = 0.79 > 0.25
])
def test_stall_options_that_do_not_apply_are_refused_by_name(argv, named, capsys):
    assert main(["variance", *argv, *SMALL]) == 2
    err = capsys.readouterr().err
    assert named in err and err.count("\n") == 1, err


@pytest.mark.slow
def test_hale_wing_variance_refusal_names_the_way_out(capsys):
    """Issue 29 (8): `variance --case examples/hale_wing.toml` (ONERA at the paper's
    quarter-chord reading, zero structural damping) is unstable: exit 3, and the message
    names what changes it (structural damping, the apparent mass at midchord), not only
    the multiplier. Small sizes: the verdict is the torsion branches' at any. Slow: the ONERA period
    map compiles (about 2 min on the loaded 2-core machine)."""
    rc = main(["variance", "--case", "examples/hale_wing.toml", "--n-flap", "2", "--n-torsion", "2",
               "--n-elements", "4", "--bins", "4", "--azimuth-bins", "4"])
    err = capsys.readouterr().err
    assert rc == 3 and "unstable" in err
    assert "damping_ratio" in err and "--apparent-mass-at midchord" in err


HALE_SMALL = ["--n-flap", "2", "--n-torsion", "2", "--n-elements", "4", "--bins", "4"]


@pytest.mark.slow
@pytest.mark.parametrize("method, opts", [
    ("onera-exact", ["--azimuth-bins", "4"]),
    ("onera-superposed", ["--realizations", "2", "--duration", "5", "--azimuth-bins", "100"]),
])
def test_hale_wing_instability_names_the_mode_flutter_names(method, opts, capsys, monkeypatch):
    """Issue 29: the unstable verdict names its mode: the eigenvector of the largest
    Floquet multiplier (the period map's, or the Monte Carlo's step maps') named by the
    structural mode holding most of its modal energy, and its growth rate; `flutter`
    (the steady system's eigenvalues, followed from the structure's modes by MAC) names
    the same mode undamped at the lowest speed u_min = u0, with the same growth rate
    Re p (an independent route: eig(A) against ln|rho|/T of the integrated monodromy)."""
    from jaxblade import api
    from jaxblade.analysis.flutter import flutter_search
    from jaxblade.errors import UnstableSystemError

    orig, caught = api.variance, {}

    def spy(case, name, **kw):
        try:
            return orig(case, name, **kw)
        except UnstableSystemError as exc:
            caught["exc"], caught["case"] = exc, case
            raise

    monkeypatch.setattr(api, "variance", spy)
    rc = main(["variance", "--case", "examples/hale_wing.toml", "--method", method, *HALE_SMALL, *opts,
               "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 3, err
    exc, case = caught["exc"], caught["case"]
    u0 = float(case.flow.u0)
    fl = flutter_search("onera", case=case, u_min=u0, u_max=1.01 * u0, n_grid=4).unstable_at_u_min
    assert exc.modes and exc.modes[0]["mode"] == fl["mode"]
    assert f"the growing Floquet mode is {fl['mode']} (" in err and "\n" not in err.strip()
    # the growth rates agree: RK4 or Magnus-4 step maps against the eigenvalue (1e-4: their step error)
    assert exc.modes[0]["growth_rate_per_s"] == pytest.approx(fl["growth_rate_per_s"], rel=1e-4)
    assert exc.modes[0]["share"] > 0.5
def _stall_of(argv):
    """The stall model and the Case of ``jaxblade variance ARGV`` (no run)."""
    parser = build_parser()
    args = parser.parse_args(["variance", *argv])
    args._given = given_options(parser, ["variance", *argv])
    case = variance_case(args)
    return stall_of_args(args, case), case


def test_stall_options_over_a_stall_case_file_replace_only_their_keys():
    """examples/stall_blade.toml: break point 12 deg, flat beyond, the quoted set. --stall
    with --alpha-stall-deg and --stall-r0 changes those two and keeps the file's slope and
    the other coefficients; without options the file's model; the options alone, as given."""
    quoted = COEFFICIENT_SETS["quoted-naca0012-lift"]
    f, _ = _stall_of(["--case", "examples/stall_blade.toml"])
    assert float(f.lift.curve.alpha_s) == pytest.approx(math.radians(12.0), rel=1e-15)
    m, _ = _stall_of(["--case", "examples/stall_blade.toml", "--stall", "--alpha-stall-deg", "14", "--stall-r0", "0.3"])
    assert float(m.lift.curve.alpha_s) == pytest.approx(math.radians(14.0), rel=1e-15)
    assert float(m.lift.curve.slope_post) == 0.0  # the file's
    c = m.lift.coefficients
    assert float(c.r0) == 0.3 and all(float(getattr(c, n)) == quoted[n] for n in ("r2", "a0", "a2", "e2"))
    o, _ = _stall_of(["--method", "onera-mc", *STALL, "--stall-r0", "0.3"])
    assert float(o.lift.curve.slope_post) == 0.0 and float(o.lift.coefficients.r0) == 0.3


def test_the_case_echo_states_the_stall_model_and_loads_back_to_it():
    """The JSON case echo's [onera] table carries model = "stall", the break point and the
    five coefficients, in the case file's keys; read back it is the same model."""
    m, case = _stall_of(["--case", "examples/stall_blade.toml", "--stall", "--stall-e2", "-0.1"])
    echo = stall_echo(case_echo(case), m)["onera"]
    assert echo["model"] == "stall" and echo["stall_e2"] == -0.1 and echo["alpha_stall_deg"] == pytest.approx(12.0)
    assert set(echo) <= set(casefile.SCHEMA["onera"])
    back = casefile.stall_of({"onera": echo}, case.onera)
    assert back.lift.coefficients == m.lift.coefficients and back.onera == m.onera
    # the deg conversion's last digit (casefile.case_tables)
    assert float(back.lift.curve.alpha_s) == pytest.approx(float(m.lift.curve.alpha_s), rel=1e-15)
    assert float(back.lift.curve.slope_post) == float(m.lift.curve.slope_post)


def test_a_stall_table_reaches_the_blade_from_the_options_and_from_a_case_file(tmp_path):
    """``--stall --stall-table FILE.csv`` (alpha_deg, cl) is the StallTable of that file
    (deg -> rad); a case file's lift table stays under --stall with a coefficient
    override, and --stall-table or a break point given replaces it."""
    import numpy as np

    from jaxblade.params import StallBreakPoint, StallTable

    csv = "examples/stall_lift_table.csv"
    rows = np.array([ln.split(",") for ln in open(csv).read().splitlines()
                     if ln and not ln.startswith(("#", "alpha"))], float)
    t, _ = _stall_of(["--method", "onera-mc", "--stall", "--stall-table", csv])
    assert isinstance(t.lift.curve, StallTable)
    np.testing.assert_allclose(t.lift.curve.alpha, np.radians(rows[:, 0]), rtol=1e-15)
    np.testing.assert_array_equal(t.lift.curve.c, rows[:, 1])
    p = tmp_path / "table.toml"
    p.write_text('[onera]\nmodel = "stall"\nlift_table_alpha_deg = [-30.0, 0.0, 30.0]\n'
                 f'lift_table_cl = [{-5.9 * math.radians(30.0)!r}, 0.0, {5.9 * math.radians(30.0)!r}]\n')
    f, _ = _stall_of(["--case", str(p), "--stall", "--stall-r0", "0.3"])
    assert isinstance(f.lift.curve, StallTable) and f.lift.curve.alpha.shape == (3,)
    assert float(f.lift.coefficients.r0) == 0.3
    g, _ = _stall_of(["--case", str(p), "--stall", "--stall-table", csv])
    assert g.lift.curve.alpha.shape == rows[:, 0].shape
    h, _ = _stall_of(["--case", str(p), "--stall", *STALL[1:]])
    assert isinstance(h.lift.curve, StallBreakPoint)


def test_a_stall_table_off_the_linear_slope_is_refused_naming_the_option(tmp_path, capsys):
    p = tmp_path / "off.csv"
    p.write_text("alpha_deg,cl\n-10,-1.2\n0,0\n10,1.2\n")  # slope 6.88/rad, not a0 = 5.9
    assert main(["variance", "--method", "onera-mc", "--stall", "--stall-table", str(p), "--dt", "0.0003125",
                 *SMALL]) == 2
    err = capsys.readouterr().err
    assert "--stall-table" in err and "slope" in err, err


def test_the_distribution_of_a_rotor_is_refused_before_the_run(capsys):
    assert main(["variance", "--case", "examples/rotor_blade.toml", "--method", "onera-mc", "--distribution",
                 *SMALL]) == 2
    err = capsys.readouterr().err
    assert "Case.rotor" in err and "--distribution" in err, err


@pytest.mark.slow
def test_classical_exact_rotor_instability_names_the_bin_and_the_mode(tmp_path, capsys, monkeypatch):
    """Issue 29: the rotating blade's classical-exact verdict is every bin's Floquet check
    (no p-k model of the rotating blade); unstable, it names the bin with the largest
    multiplier and that bin's growing mode (the eigenvector of its frequency-matched
    system's monodromy, named as flutter names branches), with its growth rate: the
    bin it names is the one the multipliers' own clause names. The rotor example without
    its 4 % damping, at small sizes."""
    import re

    from jaxblade import api
    from jaxblade.errors import UnstableSystemError

    case = tmp_path / "rotor0.toml"
    case.write_text(open("examples/rotor_blade.toml").read().replace("damping_ratio = 0.04", "damping_ratio = 0.0"))
    orig, caught = api.variance, {}

    def spy(c, name, **kw):
        try:
            return orig(c, name, **kw)
        except UnstableSystemError as exc:
            caught["exc"] = exc
            raise

    monkeypatch.setattr(api, "variance", spy)
    rc = main(["variance", "--case", str(case), "--method", "classical-exact", "--bins", "4", "--azimuth-bins", "4",
               "--n-flap", "2", "--n-torsion", "1"])
    err = capsys.readouterr().err
    assert rc == 3, err
    named = re.search(r"at the bin f = ([0-9.]+) Hz the growing Floquet mode is (\w+ \d) \(", err)
    worst = re.search(r"the largest at the gust bin f = ([0-9.]+) Hz", err)
    assert named and worst and named.group(1) == worst.group(1), err
    m = caught["exc"].modes[0]
    assert m["mode"] == named.group(2) and m["share"] > 0.5 and m["growth_rate_per_s"] > 0
    assert m["growth_rate_per_s"] == pytest.approx(caught["exc"].growth_rate, rel=1e-6)
