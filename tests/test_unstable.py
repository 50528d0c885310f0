"""Unstable systems (issue 10): the centroid-aft blade at u0 = 23 m/s is past
bending-torsion flutter (docs/model.md section 1). Every variance method must stop with
UnstableSystemError carrying the largest Floquet multiplier (|rho| > 1) or the growth
rate; the CLI exits 3 with one line on stderr and prints no result; a case file run
writes no CSV or figure; a NaN never reaches a JSON or CSV output.

Small sizes (4 gust bins, 8 azimuth bins) keep each method's compile short; each
method is run once, through the CLI, with a spy on jaxblade.api.variance that keeps
the exception the CLI turns into exit 3.
"""

import json
import math

import numpy as np
import pytest

from jaxblade import api
from jaxblade.cli.checks import TIME_DOMAIN_METHODS
from jaxblade.cli.main import main
from jaxblade.errors import InputError, UnstableSystemError

SMALL = ["--bins", "4", "--azimuth-bins", "8", "--u0", "23", "--omega-hz", "8"]
# the time-domain methods: the shortest record their transient allows; they raise at the Floquet check
MC_OPTS = ["--realizations", "2", "--duration", "5", "--azimuth-bins", "100"]


def _method_argv(method):
    argv = ["variance", "--method", method, "--centroid", "aft", *SMALL, "--json", "--no-progress"]
    if method in TIME_DOMAIN_METHODS:
        argv += MC_OPTS
    return argv


@pytest.mark.slow
@pytest.mark.parametrize("method", sorted(api.METHODS))
def test_every_method_stops_with_the_multiplier(method, capsys, monkeypatch):
    orig = api.variance
    caught = {}

    def spy(case, name, **opts):
        assert name == method and float(case.blade.e) < 0  # centroid aft
        try:
            return orig(case, name, **opts)
        except UnstableSystemError as exc:
            caught["exc"] = exc
            caught["T"] = 2 * math.pi / float(case.flow.omega)
            raise

    monkeypatch.setattr(api, "variance", spy)
    rc = main(_method_argv(method))
    cap = capsys.readouterr()
    assert rc == 3, cap.err
    assert cap.out == ""  # no JSON, no number
    line = cap.err.strip("\n")
    assert "\n" not in line and "Traceback" not in line
    assert line.startswith("jaxblade: unstable:")
    assert "multiplier" in line or "growth rate" in line

    exc = caught["exc"]
    assert exc.multiplier is not None or exc.growth_rate is not None
    if exc.multiplier is not None:
        rho = abs(complex(exc.multiplier))
        assert rho > 1.0 and math.isfinite(rho)
        # the message shows the multiplier the exception carries, to its printed digits
        assert f"{rho:.4f}"[:5] in line
        if exc.growth_rate is not None:
            # the growth rate is ln|rho| / T of that multiplier
            assert exc.growth_rate == pytest.approx(math.log(rho) / caught["T"], rel=1e-9)
    assert exc.growth_rate is None or exc.growth_rate > 0


@pytest.mark.slow
def test_the_default_centroid_is_stable_at_the_same_speed():
    """The same check passes with the centroid ahead (the default): the instability
    above is the flutter of the aft reading, not an artefact of the check."""
    from jaxblade.periodic.exact import classical_floquet

    mult, T = classical_floquet(api.default_case(n_bins=4))
    assert np.max(np.abs(np.asarray(mult))) < 1.0


CASE_AFT = """
[figure]
number = 8
title = "flutter case: centroid aft at 23 m/s"
kind = "variance"
[flow]
u0_m_s = 23.0
[blade]
centroid = "aft"
[gust]
bins = 4
[run]
methods = ["classical-tf"]
azimuth_bins = 8
"""


@pytest.mark.slow
def test_case_file_run_exits_3_and_writes_no_result(tmp_path, capsys):
    case = tmp_path / "aft.toml"
    case.write_text(CASE_AFT)
    out = tmp_path / "out"
    rc = main(["run", str(case), "--out", str(out), "--json"])
    cap = capsys.readouterr()
    assert rc == 3, cap.err
    assert cap.out == ""
    failed = [ln for ln in cap.err.splitlines() if ln.startswith("jaxblade:")]
    assert len(failed) == 1 and "UnstableSystemError" in failed[0] and "multiplier" in failed[0]
    written = sorted(p.name for p in out.iterdir()) if out.exists() else []
    assert not any(n.endswith((".csv", ".png", ".svg")) for n in written), written
    assert not any(n.endswith(".tmp") for n in written), written
    # the report says why, with no number standing for the variance
    report = (out / "report.md").read_text()
    assert "This case failed" in report and "UnstableSystemError" in report


# ------------------------------------------------------------ no NaN in any output


def test_emit_refuses_nan_and_prints_nothing(capsys):
    import argparse

    from jaxblade.cli.common import emit

    args = argparse.Namespace(json=True)
    for payload in ({"sigma": float("nan")}, {"a": [1.0, float("inf")]}, {"x": {"y": np.array([0.0, np.nan])}}):
        with pytest.raises(InputError):
            emit(args, payload, "text")
        assert capsys.readouterr().out == ""


def test_variance_result_with_nan_never_reaches_json(capsys):
    import argparse

    from jaxblade.cli.common import emit
    from jaxblade.results import VarianceResult

    r = VarianceResult(method="x", psi_over_pi=np.array([0.0, 1.0]), var_w=np.array([1e-6, np.nan]),
                       var_phi=np.array([1e-6, 1e-6]))
    with pytest.raises(InputError):
        emit(argparse.Namespace(json=True), r.to_json(), "text")
    out = capsys.readouterr().out
    assert out == "" and "NaN" not in out


def test_csv_writer_refuses_nan_and_leaves_no_file(tmp_path):
    from jaxblade.report.io import atomic_write_csv

    target = tmp_path / "result.csv"
    for bad in (float("nan"), float("inf"), -float("inf")):
        with pytest.raises(InputError):
            atomic_write_csv(target, ["psi_over_pi", "var_w"], [[0.0, 1.0], [1.0, bad]])
    assert list(tmp_path.iterdir()) == []  # neither the file nor a temporary


STABLE = {
    "classical-exact": SMALL,
    "onera-mc": SMALL[:2] + ["--n-flap", "2", "--n-torsion", "1", "--n-elements", "2", *MC_OPTS],
    "onera-superposed": SMALL[:2] + ["--n-flap", "2", "--n-torsion", "1", "--n-elements", "2", *MC_OPTS],
}


@pytest.mark.slow
@pytest.mark.parametrize("method", sorted(STABLE))
def test_stable_json_output_is_finite_and_strict(method, capsys):
    """A stable run's JSON parses under the strict rule (no NaN/Infinity tokens)."""
    rc = main(["variance", "--method", method, *STABLE[method], "--json", "--no-progress"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err

    def refuse(tok):
        raise AssertionError(f"non-finite token {tok} in the JSON")

    d = json.loads(cap.out, parse_constant=refuse)
    sw = np.asarray(d["sigma_w_tip_in"])
    assert np.all(np.isfinite(sw)) and np.all(sw > 0)
    assert sw.shape == ((8,) if method == "classical-exact" else (100,))
