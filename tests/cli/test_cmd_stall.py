"""``jaxblade stall``: the section's loop through stall from the command line (its
numbers are the API's, jaxblade.stall_loop), its outputs and its refusals."""

import csv
import json
import math
import os

import numpy as np
import pytest

from jaxblade.aero.stall import COEFFICIENT_SETS
from jaxblade.analysis.stall import stall_loop
from jaxblade.cli.main import main
from jaxblade.cli.output import KEYS
from jaxblade.params import Onera, OneraStall, StallBreakPoint, StallCoefficients, StallLoad

BREAK = ["--alpha-stall-deg", "12", "--post-stall-slope", "-1", "--k", "0.2"]
QUOTED = {k: v for k, v in COEFFICIENT_SETS["quoted-naca0012-lift"].items() if k != "source"}


def _json(capsys, *args):
    rc = main(["stall", *args, "--json"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    return json.loads(out.out)


@pytest.mark.slow
def test_the_loop_is_the_apis_and_the_files_hold_it(capsys, tmp_path):
    csv_path, png = tmp_path / "loop.csv", tmp_path / "loop.png"
    d = _json(capsys, *BREAK, "--csv", str(csv_path), "--plot", str(png))
    st = OneraStall(onera=Onera(), lift=StallLoad(StallBreakPoint(math.radians(12.0), -1.0),
                                                  StallCoefficients(**QUOTED)))
    r = stall_loop(st, k=0.2, alpha_m=math.radians(10.0), alpha_a=math.radians(8.0))
    np.testing.assert_array_equal(d["cl"], r.cl)
    assert d["cl_max"] == r.stats["cl_max"] and d["loop_area_rad"] == r.stats["loop_area"]
    assert d["coefficients"] == QUOTED and "secondary" in d["coefficients_source"]
    assert "not modelled" in d["moment"]
    with open(csv_path) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(d["cl"]) and float(rows[5]["cl"]) == pytest.approx(d["cl"][5], rel=1e-8)
    assert png.stat().st_size > 1000


@pytest.mark.slow
def test_a_table_gives_the_break_points_loop(capsys, tmp_path):
    """The break-point curve written as a table (exact at its kinks) gives the same loop."""
    path = tmp_path / "curve.csv"
    a = [-30.0, -12.0, 0.0, 12.0, 30.0]
    cl = [5.9 * math.radians(x) if abs(x) <= 12 else math.copysign(5.9 * math.radians(12) - math.radians(abs(x) - 12),
                                                                  x) for x in a]
    path.write_text("alpha_deg,cl\n" + "".join(f"{x!r},{c!r}\n" for x, c in zip(a, cl)))
    t = _json(capsys, "--table", str(path), "--k", "0.2")
    b = _json(capsys, *BREAK)
    np.testing.assert_allclose(t["cl"], b["cl"], rtol=0, atol=1e-12)


def test_coefficient_overrides_change_the_loop(capsys):
    d = _json(capsys, *BREAK, "--stall-e2", "0.0")
    assert d["coefficients"]["e2"] == 0.0 and "overridden: e2" in d["coefficients_source"]
    assert d["cl_max"] != _json(capsys, *BREAK)["cl_max"]


@pytest.mark.parametrize("argv, option", [
    (["--k", "0.2"], "--alpha-stall-deg"),
    (["--alpha-stall-deg", "12", "--k", "0.2"], "--post-stall-slope"),
    ([*BREAK, "--stall-r0", "-1"], "--stall-r0"),
    ([*BREAK, "--stall-a2", "-0.1"], "--stall-a2"),
    ([*BREAK, "--k", "0"], "--k"),
    ([*BREAK, "--alpha-amp-deg", "95"], "--alpha-amp-deg"),
    ([*BREAK, "--alpha-mean-deg", "50", "--alpha-amp-deg", "45"], "--alpha-amp-deg"),
    ([*BREAK, "--k", "0.01", "--n-steps", "64"], "--n-steps"),
    (["--table", "nonexistent.csv", "--k", "0.2"], "--table"),
    (["--table", "x.csv", "--post-stall-slope", "-1"], "--post-stall-slope"),
    ([*BREAK, "--plot", "loop.txt"], "--plot"),
    ([*BREAK, "--max-iter", "5"], "--max-iter"),
    ([*BREAK, "--fit-coefficients", "r0"], "--fit-coefficients"),
    ([*BREAK, "--fit", "nonexistent.csv"], "--fit"),
    ([*BREAK, "--fit", "x.csv", "--fit-coefficients", "r0,gamma"], "--fit-coefficients"),
    ([*BREAK, "--fit", "x.csv", "--max-iter", "0"], "--max-iter"),
])
def test_bad_input_is_one_named_line(capsys, argv, option):
    rc = main(["stall", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and option in err, err


def test_a_table_that_does_not_cover_the_motion_is_refused(capsys, tmp_path):
    path = tmp_path / "short.csv"
    path.write_text(f"alpha_deg,cl\n0,0\n15,{5.9 * math.radians(15)!r}\n")  # the linear part, to 15 deg
    rc = main(["stall", "--table", str(path), "--k", "0.2"])
    err = capsys.readouterr().err
    assert rc == 2 and "--table" in err and "no extrapolation" in err, err


def test_every_json_key_is_in_the_one_list(capsys):
    """jaxblade.cli.output.KEYS["stall"] names every key (and its unit) the command writes."""
    d = _json(capsys, *BREAK)

    def flat(x, prefix=""):
        for k, v in x.items():
            yield prefix + k
            if isinstance(v, dict) and k not in ("case", "options"):
                yield from flat(v, prefix + k + ".")

    assert sorted(set(flat(d)) - set(KEYS["stall"])) == []
    assert set(d["case"]) == {"onera"} and d["options"]["k"] == 0.2
    # the echo states the model in the case file's keys
    assert d["case"]["onera"]["model"] == "stall" and d["case"]["onera"]["alpha_stall_deg"] == pytest.approx(12.0)


def test_a_table_off_the_linear_slope_is_one_named_line(capsys, tmp_path):
    """A table whose slope at alpha = 0 is not a0 = 5.9 1/rad (here 0.1 per deg = 5.73
    1/rad) would give dC != 0 below stall: refused under --table, with the slopes."""
    path = tmp_path / "curve.csv"
    path.write_text("alpha_deg,cl\n-20,-1.2\n-10,-1.0\n0,0\n10,1.0\n20,1.2\n")
    rc = main(["stall", "--table", str(path), "--k", "0.2"])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert "--table" in err and "5.72958" in err and "5.9" in err, err


def test_a_fit_target_without_its_columns_or_past_one_cycle_is_refused(capsys, tmp_path):
    for text, said in (("alpha_deg,cl\n1,0.1\n2,0.2\n", "tau and cl"),
                       ("tau,cl\n0,0.1\n10,0.2\n40,0.3\n99,0.1\n", "one cycle")):  # 2 pi / 0.2 = 31.4
        path = tmp_path / "target.csv"
        path.write_text(text)
        rc = main(["stall", *BREAK, "--fit", str(path)])
        err = capsys.readouterr().err
        assert rc == 2 and "--fit" in err and said in err, err


@pytest.mark.slow
def test_fit_recovers_the_coefficients_of_its_own_loop_file(capsys, tmp_path):
    """The command's own --csv loop (the quoted set) fitted back from r0, a0 25 % and
    24 % off: the values within the CSV's 9 digits' reach (rms misfit ~3e-9); stopped
    after one iteration it says so by status and exit 4. Slow (~40 s on 2 cores): the
    L-BFGS step through the loop's reverse-mode scan compiles (~20 s), then ~14
    iterations; 256 steps a cycle is the coarsest the command takes at k = 0.2."""
    target = tmp_path / "target.csv"
    small = [*BREAK, "--n-steps", "256"]
    _json(capsys, *small, "--csv", str(target))
    start = ["--stall-r0", "0.25", "--stall-a0", "0.19", "--fit", str(target), "--fit-coefficients", "r0,a0"]
    d = _json(capsys, *small, *start)
    f = d["fit"]
    assert f["status"] == "converged" and f["converged"] and f["settle"]["settled"]
    assert f["values"]["r0"] == pytest.approx(0.20, rel=1e-6) and f["values"]["a0"] == pytest.approx(0.25, rel=1e-6)
    assert f["start"] == {"r0": 0.25, "a0": 0.19} and f["rms_cl"] < 1e-7 < 0.1 < math.sqrt(f["loss_start"])
    assert d["coefficients"]["r0"] == f["values"]["r0"] and "fitted: r0, a0" in d["coefficients_source"]
    assert np.all(np.diff(f["history"]) < 0)
    rc = main(["stall", *small, *start, "--max-iter", "1", "--json"])
    out = capsys.readouterr()
    assert rc == 4 and json.loads(out.out)["fit"]["status"] == "not converged" and "not converged" in out.err


@pytest.mark.parametrize("option", ["--table", "--fit"])
def test_input_tables_are_read_as_regular_files_only(capsys, tmp_path, option):
    """--table and --fit go through the one input reader (jaxblade.files): a FIFO (which
    an open() would wait on forever) and a character device are refused by name, one line,
    exit 2, before any compile."""
    fifo = tmp_path / "loop.csv"
    os.mkfifo(fifo)
    for path, kind in ((fifo, "FIFO"), ("/dev/zero", "character device")):
        rc = main(["stall", *BREAK, option, str(path)] if option == "--fit" else ["stall", option, str(path), "--k", "0.2"])
        err = capsys.readouterr().err
        assert rc == 2 and len(err.strip().splitlines()) == 1 and option in err and kind in err, err
