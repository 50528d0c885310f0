"""The paper command: every figure listed in the report, CSV columns as claimed."""

import csv
import json
import subprocess
import sys

import pytest

from jaxblade.casefile import load_case, paper_case_paths
from jaxblade.cli.main import main

from ..cli.test_output import check_json


@pytest.fixture(scope="module")
def quick_paper(tmp_path_factory):
    """`jaxblade paper --quick` once for the module (72-102 s in the suite on 2 cores,
    2026-12-25; over 60 s because the fact is the main job itself: every packaged case at
    its quick sizes, in a new process, since the command's exit code, manifest and files
    are the facts); both tests below read this one run."""
    out = tmp_path_factory.mktemp("paper")
    r = subprocess.run([sys.executable, "-m", "jaxblade", "paper", "--quick", "--out", str(out), "--json"],
                       capture_output=True, text=True, timeout=1200)
    return out, r


@pytest.mark.slow
def test_quick_paper_runs_every_case(quick_paper):
    out, r = quick_paper
    manifest = json.loads((out / "manifest.json").read_text())
    errors = {c["name"]: c["error"] for c in manifest["cases"] if c.get("error")}
    assert not errors, errors
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout)["failed"] == []
    check_json("paper", json.loads(r.stdout))  # the one list of keys (tests/cli/test_output.py)


@pytest.mark.slow
def test_report_lists_every_figure_and_csv_columns_match(quick_paper):
    out, _ = quick_paper
    report = (out / "report.md").read_text()
    manifest = json.loads((out / "manifest.json").read_text())
    numbers = sorted(load_case(p)["figure"]["number"] for p in paper_case_paths())
    for n in numbers:
        assert f"### Fig. {n}:" in report, n
    assert "## The ONERA apparent-mass lift" in report and "onera, midchord" in report
    for c in manifest["cases"]:
        assert (out / c["png"]).stat().st_size > 1000
        assert (out / c["svg"]).exists()
        with open(out / c["csv"]) as f:
            rows = list(csv.reader(f))
        assert rows[0] == c["columns"], c["name"]
        assert len(rows) > 2
        assert all(len(r) == len(rows[0]) for r in rows)
        assert "nan" not in (out / c["csv"]).read_text().lower()
    assert not list(out.glob(".*.tmp"))  # nothing half-written left behind
    # the paper's readings and the single records (report.readings)
    assert "## The paper's numbers" in report and "Closest:" in report
    for name in manifest["readings"]["files"]:
        assert (out / name).stat().st_size > 100, name


def test_broken_case_gives_named_error_and_exit_2(tmp_path, capsys):
    p = tmp_path / "mine.toml"
    p.write_text('[figure]\nkind = "variance"\n[flow]\nmu = "high"\n')
    assert main(["run", str(p), "--out", str(tmp_path / "o")]) == 2  # in-process: an exception would fail here
    err = capsys.readouterr().err
    assert "flow.mu" in err and "mine.toml" in err and "Traceback" not in err


@pytest.mark.slow
def test_failing_case_is_reported_and_others_still_run(tmp_path, monkeypatch):
    from jaxblade.report import paper

    good = next(p for p in paper_case_paths() if p.stem.startswith("fig11"))
    bad = tmp_path / "figX.toml"
    bad.write_text('[figure]\nnumber = 50\nkind = "variance"\n[gust]\nbins = 3\n[run]\nmethods = ["onera-mc"]\n')

    def boom(case, progress=None):
        raise RuntimeError("deliberate failure")

    monkeypatch.setitem(paper._RUNNERS, "variance", "figures:run_variance")
    import jaxblade.report.figures as figs

    monkeypatch.setattr(figs, "run_variance", boom)
    m = paper.run_paper(tmp_path / "out", quick=True, cases=[bad, good])
    assert m["cases"][0]["error"].startswith("RuntimeError")
    assert m["cases"][1]["error"] is None
    rep = (tmp_path / "out" / "report.md").read_text()
    assert "This case failed" in rep and "deliberate failure" in rep


def test_every_figure_names_the_sizes_behind_its_numbers():
    # issue 30: the report mixed the quick figures' 8 bins with other sections' 40, unlabelled
    from jaxblade.report.apparent_mass import render_apparent_mass
    from jaxblade.report.paper import sizes_label

    for p in paper_case_paths():
        quick, full = load_case(p, quick=True), load_case(p, quick=False)
        if quick["figure"]["kind"] == "variance":
            assert f"{quick['gust']['bins']} gust bins" in sizes_label(quick)
            assert f"{full['gust']['bins']} gust bins" in sizes_label(full)
            b = full["blade"]  # and the model's sizes (the modes and the ONERA elements)
            assert f"{b['n_flap']} flap + {b['n_torsion']} torsion modes, {b['n_elements']} ONERA elements" in \
                sizes_label(full)
            sampled = any(m.startswith("onera-mc") or m == "onera-superposed" for m in quick["run"]["methods"])
            assert (f"Monte Carlo {quick['run']['realizations']} realizations" in sizes_label(quick)) is sampled
    row = dict(figure="8, 9", mu=0.1, theta0_deg=0.0, model="classical", n_bins=40, n_azimuth=20, sigma_w_in=0.1,
               psi_w_over_pi=0.8, sigma_phi_deg=0.1, psi_phi_over_pi=0.8, n_flap=3, n_torsion=2, n_elements=4)
    text = "\n".join(render_apparent_mass([row]))
    assert "Sizes: 40 gust bins on 0-40 Hz, 20 azimuth points" in text
    assert "3 flap + 2 torsion modes, 4 ONERA elements" in text


def test_the_papers_peak_is_marked_on_the_flap_axis_only():
    import numpy as np

    from jaxblade.plots.variance import mark_paper_values, plot_variance_panels

    psi = np.linspace(0, 2, 9)
    fig = plot_variance_panels([dict(label="x", method="onera-exact", psi_over_pi=psi, var_w_in2=psi + 1,
                                     var_phi_deg2=psi + 2)], "t")
    mark_paper_values(fig, [(0.8, 3.5, "the paper"), (1.0, 40.0, "far")])
    w_ax, phi_ax = fig.axes
    marked = [ln for ln in w_ax.get_lines() if ln.get_label() == "the paper"]
    assert len(marked) == 1 and list(marked[0].get_xydata()[0]) == [0.8, 3.5]
    assert w_ax.get_ylim()[1] >= 3.5  # in view
    far = [ln for ln in w_ax.get_lines() if ln.get_label().startswith("far (off scale: 40 in^2)")]
    assert len(far) == 1 and far[0].get_xydata()[0][1] < 40.0 and w_ax.get_ylim()[1] < 40.0
    assert not [ln for ln in phi_ax.get_lines() if ln.get_label() in ("the paper", "far")]
