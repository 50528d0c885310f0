"""One output convention: every subcommand's --json, run in-process at small sizes, held
to the one list of keys and units (jaxblade.cli.output.KEYS), the case echo (unit-named
keys of a case file) and the options echo; variance --csv."""

import csv
import json

import numpy as np
import pytest

from jaxblade import default_case
from jaxblade.cli.main import build_parser, main
from jaxblade.casefile import SCHEMA
from jaxblade.cli.output import KEYS, case_echo, unit_of_key

SMALL = ["--bins", "4", "--azimuth-bins", "20", "--n-flap", "2", "--n-torsion", "1", "--n-elements", "2"]
MC = ["--realizations", "4", "--duration", "5.0"]  # past the 4.25 s transient

#: (subcommand, argv): the quick ones
RUNS = [
    ("modes", ["modes", "--n-flap", "2", "--n-torsion", "1"]),
    ("modes", ["modes", "--case", "examples/rotor_blade.toml"]),
    ("fan", ["fan", "--speeds", "0", "20", "--n-flap", "2", "--n-torsion", "1"]),
    ("lift", ["lift", "--model", "classical", "--n-steps", "16"]),
    ("gust", ["gust", "--duration", "0.2", "--bins", "4"]),
    ("gust", ["gust", "--duration", "0.2", "--spectrum", "dryden", "--sigma", "1.5", "--length-scale", "200",
              "--airspeed", "25", "--band-hz", "0", "20", "--bins", "auto"]),  # issue 29: non-uniform bins
    ("variance", ["variance", "--method", "classical-exact", *SMALL]),
    ("stall", ["stall", "--alpha-stall-deg", "12", "--post-stall-slope", "-1"]),
    # a heavily damped blade, so that the perturbation decays (settled, exit 0) in a short record
    ("stall-flutter", ["stall-flutter", "--alpha-stall-deg", "12", "--post-stall-slope", "0", "--speeds", "10",
                       "--zeta", "0.2", "--duration", "1.5", "--window", "0.1"]),
]
#: ... and the rest: every subcommand and every variance method between the two lists
SLOW_RUNS = [
    ("flutter", ["flutter", "--model", "classical", "--grid", "8", "--u-max", "40", "--n-flap", "2",
                 "--n-torsion", "1"]),
    # sensitivity has no --n-flap: the tutorial's wing has 2 flap + 1 torsion modes (the smallest);
    # its default method, onera-exact: the same keys as classical-exact's (values, derivatives and
    # elasticities by summary), in 10 s of CPU against 17 s
    ("sensitivity", ["sensitivity", "--method", "onera-exact", "--case", "examples/my_wing.toml", "--bins", "2",
                     "--azimuth-bins", "8"]),
    ("fit-onera", ["fit-onera", "--target", "theodorsen", "--max-iter", "2"]),
    ("variance", ["variance", "--method", "classical-tf", *SMALL]),
    ("variance", ["variance", "--method", "classical-tf", *SMALL, "--u-eta-rms-ratio", "0.02",
                  "--realizations", "2"]),
    ("variance", ["variance", "--method", "onera-exact", *SMALL]),
    ("variance", ["variance", "--method", "classical-exact", "--spectrum", "dryden", "--sigma", "1.5", "--length-scale",
                  "200", "--u0", "25", "--band-hz", "0", "20", "--bins", "auto", *SMALL[2:]]),  # non-uniform bins
    ("variance", ["variance", "--method", "onera-exact", "--discrete", *SMALL]),
    ("variance", ["variance", "--method", "onera-mc", *SMALL, *MC]),
    ("variance", ["variance", "--method", "onera-mc", "--single-record", *SMALL, *MC]),
    ("variance", ["variance", "--method", "onera-superposed", *SMALL, *MC]),
    # the stall MC's JSON: the nonrotating blade's on a lift table (below), a break point's echo on the rotor
    ("variance", ["variance", "--method", "onera-mc", "--distribution", *SMALL, *MC]),  # the RK4 records
    ("variance", ["variance", "--case", "examples/rotor_blade.toml", "--method", "onera-mc", "--stall",
                  "--alpha-stall-deg", "12", "--post-stall-slope", "0", "--dt", "3.125e-5", *SMALL,
                  "--realizations", "4", "--duration", "0.48"]),  # slow: the rotor through stall
    ("variance", ["variance", "--method", "onera-mc", "--stall", "--stall-table", "examples/stall_lift_table.csv",
                  "--theta0-deg", "10", "--dt", "0.0003125", *SMALL, *MC]),  # a stall RK4 on a table
]
#: the subcommands that run packaged cases (run_paper): run on the cheapest case (a lift
#: sweep); paper's JSON is held to the list in tests/report/test_paper.py, on the whole
#: quick paper run that file makes anyway
CASE_RUNS = [
    ("run", ["run", "CASE", "--quick", "--out", "OUT"]),
]
#: dicts whose keys are labels or parameter paths, not quantities (their inner keys
#: are not checked against the list)
MAPS = {"energy_shares", "branches", "derivatives", "elasticities", "comparisons", "start", "descriptions"}


def _json(capsys, argv):
    capsys.readouterr()
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _flat_keys(d, prefix=""):
    out = []
    for k, v in d.items():
        out.append(prefix + k)
        if isinstance(v, dict) and k not in MAPS and k not in ("case", "options"):
            out += _flat_keys(v, prefix + k + ".")
    return out


def _dests(command):
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    top = {a.dest for a in build_parser()._actions if a.dest not in ("help", "version", "command")}
    return top | {"command"} | {a.dest for a in sub.choices[command]._actions if a.dest != "help"}


def check_json(command, d):
    """Hold one command's JSON to the one list (KEYS), the options echo and the case echo."""
    table = KEYS[command]
    unknown = sorted(k for k in _flat_keys(d) if k not in table)
    assert not unknown, f"{command}: keys not in jaxblade.cli.output.KEYS: {unknown}"
    # the options: argparse's names, all of them
    assert set(d["options"]) == _dests(command)
    # the case: the case file's tables and keys (one vocabulary)
    if command not in ("gust", "paper"):
        for part, fields in d["case"].items():
            for key in fields:
                assert key in SCHEMA[part] or key in ECHO_ONLY, (command, part, key)


#: echo keys no case file takes: a shaped spectrum's bins, non-uniform bins' edges (casefile.gust_table)
ECHO_ONLY = {"psd_per_bin_deg2_hz", "spectrum_of_bins", "band_variance_deg2", "bin_edges_hz"}


def test_the_list_says_the_units_its_names_say():
    # a key that ends in a unit carries that unit in the table (longest suffix wins)
    for command, table in KEYS.items():
        for key, unit in table.items():
            said = unit_of_key(key.split(".")[-1])
            if said is not None and unit not in ("", "record units", "record units^2"):
                assert said == unit, (command, key, unit, said)


def test_case_echo_is_the_case_files_vocabulary():
    """The echo says what a case file says: span_m, inertia_kg_m or radius_of_gyration_m,
    cg_ahead_of_ea_m, omega_hz, psd_deg2_hz; the sizes in [blade]."""
    e = case_echo(default_case(mu=0.2))
    assert e["flow"]["u0_m_s"] == 23.0 and e["flow"]["mu"] == 0.2
    assert e["flow"]["omega_hz"] == pytest.approx(8.0, rel=1e-15)
    assert e["gust"]["psd_deg2_hz"] == pytest.approx(0.0027, rel=1e-15)
    assert e["blade"]["n_flap"] == 3 and isinstance(e["blade"]["n_flap"], int)
    assert e["blade"]["ea_aft_of_midchord"] < 0 and e["blade"]["EI_N_m2"] > 0
    assert e["blade"]["cg_ahead_of_ea_m"] > 0 and "radius_of_gyration_m" in e["blade"]
    assert e["blade"]["root"] == "spring" and e["blade"]["gravity_m_s2"] == pytest.approx(9.80665)


def _run_all(capsys, runs):
    seen = {}
    for command, argv in runs:
        d = _json(capsys, argv)
        check_json(command, d)
        seen.setdefault(command, []).append(d)
    # one name per quantity across the variance methods; SI with the paper's units beside
    for d in seen.get("variance", []):
        if "floquet_max_modulus" in d["info"]:
            assert d["info"]["floquet_max_modulus"] < 1 and d["info"]["floquet_growth_rate_per_s"] < 0, d["method"]
        else:  # the nonrotating classical-exact: the blade's p-k verdict, not a bin's Floquet check
            assert d["method"] == "classical-exact" and d["info"]["stability"]["verdict"] == "stable", d["method"]
        assert d["peak_sigma_w_tip_m"] == pytest.approx(d["peak_sigma_w_tip_in"] * 0.0254, rel=1e-12)
        assert d["options"]["method"] in d["method"]
        if d["options"]["bins"] == "auto":  # the program's non-uniform bins, each its own width
            g = d["info"]["gust_spectrum"]
            assert d["case"]["gust"]["bins"] == g["n_bins"] > 4 and g["non_uniform"] and g["resolved"]
        else:
            assert d["case"]["gust"]["bins"] == 4
        # the one azimuth grid: psi_k / pi = 2 k / n from 0 (docs/model.md, section 9.9)
        n = len(d["psi_over_pi"])
        if d["method"].startswith(("onera-mc", "onera-superposed")):
            continue  # bins coarser than the time step: labelled by their samples' mean azimuth (docs/guide.md)
        assert d["psi_over_pi"] == pytest.approx(2 * np.arange(n) / n, abs=1e-15), d["method"]
        assert n == 20, d["method"]  # the --azimuth-bins given (onera-exact --discrete: every 5th of its 100 steps)
    return seen


@pytest.mark.slow
def test_every_quick_subcommand_json_follows_the_one_list(capsys):
    seen = _run_all(capsys, RUNS)
    assert seen["modes"][0]["case"]["blade"]["n_flap"] == 2
    assert seen["lift"][0]["case"]["flow"]["theta0_deg"] == pytest.approx(3.0, rel=1e-15)


@pytest.mark.slow
def test_every_other_subcommand_and_method_json_follows_the_one_list(capsys, tmp_path):
    """Over 60 s on 2 cores: each subcommand and variance method's JSON has to be seen once
    (SLOW_RUNS and CASE_RUNS, in this process), each at its smallest sizes. CPU seconds
    one by one (2026-12-25, 86 s in all before the case run): the rotor's stall Monte Carlo 18.6 s (15 of them
    its compile), classical-tf with u_eta 12.9 s, the Dryden auto bins 11.7 s (a bin
    count of its own: about 4.5 s whatever the count, 42 or 67), sensitivity's reverse-mode
    derivatives 10.1 s, classical-tf 8 s."""
    from jaxblade.casefile import paper_case_paths

    seen = _run_all(capsys, SLOW_RUNS)
    assert set(seen["flutter"][0]["descriptions"]) == {"unstable_branch", "dominant_mode", "status", "damping_g"}
    case = str(next(p for p in paper_case_paths() if "fig05" in p.stem))
    for command, argv in CASE_RUNS:
        argv = [case if a == "CASE" else str(tmp_path / command) if a == "OUT" else a for a in argv]
        check_json(command, _json(capsys, argv))
    commands = {c for c, _ in RUNS + SLOW_RUNS + CASE_RUNS} | {"paper"}  # paper: tests/report/test_paper.py
    assert commands == set(KEYS) == set(next(a for a in build_parser()._actions if a.dest == "command").choices)


@pytest.mark.slow
def test_variance_csv_has_the_grid_and_every_curve(capsys, tmp_path):
    path = tmp_path / "v.csv"
    d = _json(capsys, ["variance", "--method", "classical-exact", *SMALL, "--csv", str(path)])
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    assert header[0] == "psi_over_pi" and body.shape == (20, len(header))
    for col in ("var_w_tip_m2", "sigma_w_tip_in", "sigma_phi_tip_deg", "mean_w_tip_m"):
        assert col in header
    for j, col in enumerate(header):  # the JSON's numbers, exactly, units in each name
        assert unit_of_key(col) is not None, col
        np.testing.assert_array_equal(body[:, j], d[col])
    assert d["csv"] == str(path)
    # a file in a directory that is not there: exit 2 before any work
    capsys.readouterr()
    assert main(["variance", "--method", "classical-exact", *SMALL, "--csv", str(tmp_path / "no" / "v.csv")]) == 2
    assert "--csv" in capsys.readouterr().err


def test_options_echo_shows_the_values_in_effect(tmp_path):
    """With --case, the options echo shows what the case file (or an option typed over it)
    set, not the command line's defaults (u0 23.0, omega_hz 8.0, n_flap 3), and the side
    the centroid is really on."""
    from jaxblade.cli.common import case_from_args
    from jaxblade.cli.main import given_options
    from jaxblade.cli.output import options_echo

    p = tmp_path / "own.toml"
    p.write_text("[flow]\nu0_m_s = 31.0\nomega_hz = 5.0\ntheta0_deg = 2.0\n[blade]\nn_flap = 2\nspan_m = 6.0\n"
                 "semichord_m = 0.25\nEI_N_m2 = 2.0e4\nGJ_N_m2 = 1.0e4\nmass_kg_m = 5.0\ninertia_kg_m = 0.05\n"
                 "cg_ahead_of_ea_m = -0.02\nea_aft_of_midchord = 0.0\n[gust]\nbins = 12\n")
    argv = ["variance", "--case", str(p), "--n-torsion", "1", "--json"]
    parser = build_parser()
    args = parser.parse_args(argv)
    args._given = given_options(parser, argv)
    o = options_echo(args, case_from_args(args))
    assert (o["u0"], o["omega_hz"], o["theta0_deg"], o["n_flap"], o["n_torsion"]) == (31.0, 5.0, 2.0, 2, 1)
    assert o["centroid"] == "aft" and o["bins"] == 12 and o["mu"] == 0.1  # mu: the case file's default
    plain = build_parser().parse_args(["variance", "--json"])
    assert options_echo(plain, default_case())["u0"] == 23.0 and options_echo(plain)["centroid"] == "ahead"


def _text(capsys, argv):
    capsys.readouterr()
    assert main(argv) == 0
    return capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("argv, units", [
    ([], "paper"),  # the paper's blade: inches and degrees, as the paper
    (["--case", "examples/tapered_blade.toml"], "si"),  # a blade of one's own (SI keys): SI
    (["--case", "examples/tapered_blade.toml", "--units", "paper"], "paper"),
    (["--units", "si"], "si"),
])
def test_variance_text_in_the_units_asked_or_the_case_files_own(capsys, argv, units):
    # issue 30: "peak sigma_w = 76.7 in" for a 3 m wing; the text's numbers are the
    # JSON's (which keeps both units), in the units it names
    # SMALL: on the paper's blade, the very run (and compiled program) of the quick test above
    base = ["variance", "--method", "classical-exact", *SMALL, *argv]
    text = _text(capsys, base)
    payload = _json(capsys, base)
    w, phi = ("m", "rad") if units == "si" else ("in", "deg")
    first = text.splitlines()[0]
    shown_w = float(first.split("peak sigma_w = ")[1].split()[0])
    shown_phi = float(first.split("peak sigma_phi = ")[1].split()[0])
    assert f" {w} at psi" in first and first.rstrip().endswith(f" {phi}")
    # printed to 4 decimals in the paper's units, to 4 significant digits in SI
    tol = dict(abs=5.01e-5, rel=0) if units == "paper" else dict(rel=5.01e-4)
    assert shown_w == pytest.approx(payload[f"peak_sigma_w_tip_{w}"], **tol)
    assert shown_phi == pytest.approx(payload[f"peak_sigma_phi_tip_{phi}"], **tol)
    assert payload["peak_sigma_w_tip_in"] == pytest.approx(payload["peak_sigma_w_tip_m"] / 0.0254)


@pytest.mark.slow
def test_advance_ratio_replaces_the_case_files(capsys):
    """--advance-ratio: a --case file's [rotor] advance ratio replaced (the cruise runs of
    examples/rotating_paper_blade.toml, whose file says 0.1), echoed as the case that ran;
    refused (exit 2, before any compile) outside [0, 0.5] and without a [rotor]."""
    d = _json(capsys, ["variance", "--case", "examples/rotating_paper_blade.toml", "--advance-ratio", "0.3",
                       "--bins", "2", "--azimuth-bins", "4", "--n-flap", "2", "--n-torsion", "1", "--n-elements", "2"])
    assert d["case"]["rotor"]["advance_ratio"] == 0.3
    assert d["options"]["advance_ratio"] == 0.3
    assert np.all(np.isfinite(d["var_w_tip_m2"]))
    # a stable verdict's sigma_F read against RK4's damping of the top mode (periodic.stepcount)
    rot = d["info"]["rotor"]
    assert rot["floquet_rk4_damping_per_s"] > 0 and rot["floquet_converged_in_step"] in (True, False)
    assert ("floquet_note" in rot) == (rot["floquet_converged_in_step"] is False)
    for argv in (["--case", "examples/rotating_paper_blade.toml", "--advance-ratio", "0.6"],
                 ["--advance-ratio", "0.3"], ["--case", "examples/tapered_blade.toml", "--advance-ratio", "0.3"]):
        capsys.readouterr()
        assert main(["variance", *argv]) == 2
        assert "--advance-ratio" in capsys.readouterr().err


@pytest.mark.slow
def test_stall_fit_json_follows_the_one_list(capsys, tmp_path):
    """``stall --fit``'s JSON (the fit's entries beside the loop's) against the one list. Its
    target is a file, so it is not in RUNS; started at the target's own coefficients it
    stops at the first iteration, but its L-BFGS step still compiles (~20 s on 2 cores)."""
    target = tmp_path / "target.csv"
    argv = ["stall", "--alpha-stall-deg", "12", "--post-stall-slope", "-1", "--k", "0.2", "--n-steps", "256"]
    _json(capsys, [*argv, "--csv", str(target)])
    d = _json(capsys, [*argv, "--fit", str(target)])
    check_json("stall", d)
    assert d["fit"]["converged"] and d["fit"]["iterations"] <= 2
