"""``jaxblade stall-flutter``: the limit-cycle table from the command line (its numbers
are the API's, analysis.limit_cycle.limit_cycle_table), the exit code of a table that
did not settle, and its refusals (one named line, exit 2, before any compile)."""

import csv
import dataclasses
import json
import math

import numpy as np
import pytest

import jaxblade
from jaxblade.aero.stall import stall_model
from jaxblade.analysis.limit_cycle import limit_cycle_table
from jaxblade.cli.main import main
from jaxblade.params import StallBreakPoint

BREAK = ["--alpha-stall-deg", "12", "--post-stall-slope", "0"]
#: 20 m/s is above the linear flutter speed (19.55 m/s): after 0.6 s the cycle still grows
SHORT = ["--speeds", "20", "--theta0-deg", "2", "--duration", "0.6", "--window", "0.1"]


@pytest.mark.slow
def test_an_unsettled_table_exits_4_and_says_so_and_its_numbers_are_the_apis(capsys, tmp_path):
    path = tmp_path / "lco.csv"
    rc = main(["stall-flutter", *BREAK, *SHORT, "--csv", str(path), "--json"])
    out = capsys.readouterr()
    assert rc == 4 and "not settled" in out.err, out.err
    d = json.loads(out.out)
    assert d["status"] == "1 of 1 points not settled" and d["points"][0]["status"] == "unsettled"
    case = jaxblade.default_case(mu=0.0, centroid="aft")
    case = dataclasses.replace(case, blade=dataclasses.replace(case.blade, zeta=0.005))
    r = limit_cycle_table(case, stall_model(case.onera, StallBreakPoint(math.radians(12.0), 0.0)), [20.0],
                          [math.radians(2.0)], duration_s=0.6, window_s=0.1)
    assert d["points"] == r.rows()
    rows = list(csv.DictReader(path.open()))
    assert rows[0]["status"] == "unsettled"
    assert float(rows[0]["amp_phi_rad"]) == pytest.approx(r.amp_phi[0], rel=1e-8)
    assert np.isfinite([v for v in d["points"][0].values() if isinstance(v, float)]).all()


@pytest.mark.parametrize("argv, option", [
    (["--speeds", "20"], "--alpha-stall-deg"),
    ([*BREAK, "--speeds", "0"], "--speeds"),
    ([*BREAK, "--theta0-deg", "50"], "--theta0-deg"),
    ([*BREAK, "--zeta", "1.5"], "--zeta"),
    ([*BREAK, "--duration", "-1"], "--duration"),
    ([*BREAK, "--window", "5"], "--window"),
    ([*BREAK, "--dt", "0.01"], "--dt"),
    ([*BREAK, "--perturbation-rad", "0"], "--perturbation-rad"),
    ([*BREAK, "--drift-tol", "0"], "--drift-tol"),
    ([*BREAK, "--plot", "lco.txt"], "--plot"),
])
def test_bad_input_is_one_named_line(capsys, argv, option):
    rc = main(["stall-flutter", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and option in err, err
