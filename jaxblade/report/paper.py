"""``jaxblade paper``: run every case file, write figures (PNG + SVG), CSVs and report.md.

A case that fails is reported and the others still run; every file is written whole or
not at all (report.io).
"""

from __future__ import annotations

import json
import sys
import time
import traceback
from pathlib import Path

from ..casefile import TF_REALIZATIONS, load_case, paper_case_paths
from .apparent_mass import model_sizes
from .io import atomic_savefig, atomic_write_csv, atomic_write_text


_RUNNERS = {
    "variance": "figures:run_variance",
    "gust-psd": "gust_figures:run_gust_psd",
    "u-eta-spectrum": "gust_figures:run_u_eta_spectrum",
    "lift-history": "lift_figures:run_lift_history",
    "lift-sweep": "lift_figures:run_lift_sweep",
    "step-response": "lift_figures:run_step_response",
}


def _runner(kind: str):
    import importlib

    mod, fn = _RUNNERS[kind].split(":")
    return getattr(importlib.import_module(f"{__package__}.{mod}"), fn)


def run_case(case: dict, out: Path, progress=None) -> dict:
    """Run one validated case; write its CSV, PNG and SVG under ``out``. Returns a summary."""
    t0 = time.perf_counter()
    res = _runner(case["figure"]["kind"])(case, progress=progress)
    stem = res.name
    csv_path = atomic_write_csv(out / f"{stem}.csv", res.columns, res.rows)
    png = atomic_savefig(res.figure, out / f"{stem}.png", dpi=130)
    svg = atomic_savefig(res.figure, out / f"{stem}.svg")
    return {"name": stem, "number": res.number, "title": res.title, "sizes": sizes_label(case), "csv": csv_path.name,
            "png": png.name,
            "svg": svg.name, "columns": res.columns, "comparisons": res.comparisons, "notes": res.notes,
            "paper": case["figure"].get("paper", ""), "seconds": time.perf_counter() - t0, "error": None}


#: a case file's time-domain methods: their numbers also depend on realizations, duration and step
_SAMPLED = ("onera-mc", "onera-superposed", "onera-mc-single")


def sizes_label(case: dict) -> str:
    """The sizes that produced a figure's numbers (a read case file, --quick applied), for
    the report beside them: the quick and the full runs differ in these."""
    kind, g, run, lift = case["figure"]["kind"], case["gust"], case["run"], case["lift"]
    records = f"{run['duration_s']:g} s at dt = {run['dt_s']:g} s"
    if kind == "variance":
        b = case["blade"]
        parts = [f"{g['bins']} gust bins on {g['band_hz'][0]:g}-{g['band_hz'][1]:g} Hz",
                 f"{run['azimuth_bins']} azimuth points", model_sizes(b["n_flap"], b["n_torsion"], b["n_elements"])]
        if any(m in _SAMPLED for m in run["methods"]):
            parts.append(f"Monte Carlo {run['realizations']} realizations of {records}")
        sweep = case.get("sweep") or {}
        if "classical-tf" in run["methods"] and (float(g.get("u_eta_rms_ratio", 0.0)) > 0
                                                 or sweep.get("parameter") == "u_eta_rms_ratio"):
            lo, hi = TF_REALIZATIONS
            parts.append(f"classical-tf with u_eta: {max(lo, min(run['realizations'], hi))} realizations")
        return ", ".join(parts)
    if kind == "gust-psd":
        return f"{g['bins']} gust bins, {run['realizations']} records of {records}"
    if kind == "u-eta-spectrum":
        return f"one record of {records}"
    if kind == "lift-sweep":
        return f"{lift['k_points']} reduced frequencies on [{lift['k_min']:g}, {lift['k_max']:g}]"
    if kind == "step-response":
        return f"{lift['n_tau']} points on tau in [0, {lift['tau_max']:g}]"
    return ""  # lift-history: a deterministic settled cycle, no sizes to choose


def run_paper(out_dir, quick: bool = False, cases=None, progress=None, readings=None) -> dict:
    """Run the paper's cases (or the given case paths) and write report.md and manifest.json.
    readings: also the section on the paper's readings (report.readings; default: when
    running every case)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [Path(p) for p in cases] if cases else paper_case_paths()
    say = progress or (lambda s: None)
    summaries = []
    t0 = time.perf_counter()
    for i, p in enumerate(paths, 1):
        say(f"[{i}/{len(paths)}] {p.stem}")
        try:
            case = load_case(p, quick=quick)
            summaries.append(run_case(case, out, progress=say))
            say(f"    done in {summaries[-1]['seconds']:.1f} s")
        except Exception as exc:  # noqa: BLE001 - one failing case must not stop the others
            summaries.append({"name": p.stem, "number": None, "title": p.stem, "error": f"{type(exc).__name__}: {exc}",
                              "traceback": traceback.format_exc(limit=6)})
            say(f"    FAILED: {type(exc).__name__}: {exc}")
    manifest = {"quick": quick, "cases": summaries}
    if not cases:  # the paper's own cases: both readings of the ONERA apparent mass
        manifest["apparent_mass"] = _apparent_mass(quick, say)
    if readings if readings is not None else not cases:
        manifest["readings"] = _run_readings(out, quick, say)
    manifest["seconds"] = time.perf_counter() - t0
    atomic_write_text(out / "manifest.json", json.dumps(manifest, indent=1, default=str))
    atomic_write_text(out / "report.md", render_report(manifest))
    return manifest


def _apparent_mass(quick: bool, say) -> dict:
    from .apparent_mass import CASES, apparent_mass_rows

    say("[apparent mass] Figs. 8-10 under both readings (exact methods)")
    try:  # --quick: mu = 0.1 and 0.2 (the rows the text names), on 20 azimuths
        rows = apparent_mass_rows(n_azimuth=20, cases=CASES[:2]) if quick else apparent_mass_rows()
        return {"rows": rows, "error": None}
    except Exception as exc:  # noqa: BLE001 - a failed table must not lose the figures
        return {"rows": [], "error": f"{type(exc).__name__}: {exc}"}


def _run_readings(out, quick, say) -> dict:
    from .readings import run_readings

    say("[readings] the paper's numbers under its readings, single records")
    try:
        r = run_readings(out, quick=quick, progress=say)
        say(f"    done in {r['seconds']:.1f} s")
        return r
    except Exception as exc:  # noqa: BLE001 - reported like a failing case
        say(f"    FAILED: {type(exc).__name__}: {exc}")
        return {"error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc(limit=6)}


def render_report(manifest: dict) -> str:
    from .. import __version__
    from ..structure.calibrate import default_blade
    from ..structure.galerkin import mode_labels, natural_frequencies
    from ..params import Sizes

    lines = ["# jaxblade: Tang & Dowell (1995), Part I, reproduced", "",
             f"jaxblade {__version__}; {'--quick sizes' if manifest['quick'] else 'the paper''s settings'}; "
             f"{manifest['seconds']:.0f} s in all.", "",
             "Our numbers are set beside the paper's. The paper leaves out its structural matrices and the exact "
             "gust definition, so amplitudes are not expected to match (docs/model.md section 10); each line says where "
             "we agree and where we do not.", ""]
    try:
        import numpy as np

        for raw in (False, True):
            b = default_blade(raw=raw)
            f, _ = natural_frequencies(b, Sizes())
            labs = mode_labels(b, Sizes())
            lines.append(f"- Blade ({'Table 1 as printed' if raw else 'calibrated, the default'}): "
                         + ", ".join(f"{lab} {fr:.2f} Hz" for lab, fr in zip(labs, np.asarray(f))))
        lines.append("")
    except Exception as exc:  # noqa: BLE001
        lines.append(f"- (blade frequencies unavailable: {exc})")
    lines += ["## Figures", ""]
    failed = [c for c in manifest["cases"] if c.get("error")]
    for c in manifest["cases"]:
        if c.get("error"):
            lines += [f"### {c['title']}", "", f"**This case failed**: `{c['error']}`", ""]
            continue
        lines += [f"### {c['title']}", "", f"![{c['name']}]({c['png']})", "",
                  f"Data: [{c['csv']}]({c['csv']}) (columns: {', '.join(c['columns'])}). "
                  f"Vector: [{c['svg']}]({c['svg']}). {c['seconds']:.1f} s.", ""]
        if c.get("sizes"):
            lines += [f"Sizes: {c['sizes']}.", ""]
        if c.get("paper"):
            lines += [f"The paper: {c['paper']}.", ""]
        if c["comparisons"]:
            lines += ["| quantity | paper | ours | agreement |", "|---|---|---|---|"]
            lines += [f"| {q} | {p} | {o} | {v} |" for q, p, o, v in c["comparisons"]]
            lines.append("")
        for n in c.get("notes", []):
            lines.append(f"- {n}")
        if c.get("notes"):
            lines.append("")
    if "apparent_mass" in manifest:
        from .apparent_mass import render_apparent_mass

        am = manifest["apparent_mass"]
        lines += render_apparent_mass(am["rows"]) if not am["error"] else [
            "## The ONERA apparent-mass lift", "", f"**This table failed**: `{am['error']}`", ""]
    rd = manifest.get("readings")
    if rd is not None:
        lines += rd["lines"] if "lines" in rd else ["## The paper's numbers", "",
                                                      f"**This section failed**: `{rd['error']}`", ""]
        if "error" in rd:
            failed = failed + [{"name": "readings", "error": rd["error"]}]
    lines += ["## Cases that failed", ""]
    lines += [f"- {c['name']}: `{c['error']}`" for c in failed] or ["- none"]
    return "\n".join(lines) + "\n"


def stderr_progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)
