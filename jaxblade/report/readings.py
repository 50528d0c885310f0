"""The paper's numbers under its readings (docs/model.md, "The paper's numbers"): the
peaks of Figs. 8-10 under (a) our default, (b) the paper's spectral convention, (c) (b)
with the classical gust force scaled by U^2, beside the paper's; and the statistics of
single 15 s records (the paper's direct time-domain method). Exact methods only."""

from __future__ import annotations

import math
import time

import numpy as np

from ..api import default_case, variance
from ..periodic.single_record import single_record_statistics
from ..units import DEG, INCH
from .apparent_mass import model_sizes, sizes_lines
from .figures import PAPER_PEAK_SIGMA_W_IN, count_periodic_peaks
from .io import atomic_savefig, atomic_write_csv

#: (label, Case overrides): the readings of the paper's gust and gust force
READINGS = (
    ("(a) ours: one-sided per Hz, gust force U u0", dict()),
    ("(b) the paper's convention (4 pi), U u0", dict(psd_convention="paper")),
    ("(c) (b) with the classical gust force U^2", dict(psd_convention="paper", gust_force="u2")),
)
MUS = (0.1, 0.2, 0.3)
MODELS = ("classical-exact", "onera-exact")
#: the paper's growth of the peak sigma_w from mu = 0.1 to 0.3 (0.16 -> 0.23 in)
PAPER_TREND = PAPER_PEAK_SIGMA_W_IN[0.3] / PAPER_PEAK_SIGMA_W_IN[0.1] - 1.0


def readings_table(n_azimuth: int = 100, progress=None) -> list[dict]:
    """One row per (reading, model, mu): the peak sigma_w (in), its azimuth (pi), the
    paper's peak and the ratio. ONERA's gust lift already scales as U^2 (U_z = U alpha),
    so reading (c) is (b) for it, and only the classical model is rerun."""
    rows = []
    for label, over in READINGS:
        for model in MODELS:
            if model == "onera-exact" and "gust_force" in over:
                continue
            for mu in MUS:
                if progress:
                    progress(f"  {label}: {model}, mu = {mu:g}")
                case = default_case(mu=mu, **over)
                r = variance(case, model, n_azimuth=n_azimuth)
                j = r.to_json()
                paper = PAPER_PEAK_SIGMA_W_IN[mu]
                s = case.sizes
                rows.append(dict(reading=label, model=model, mu=mu, n_bins=int(case.gust.n_bins), n_azimuth=n_azimuth,
                                 n_flap=s.n_flap, n_torsion=s.n_torsion, n_elements=s.n_elements,
                                 peak_sigma_w_in=j["peak_sigma_w_tip_in"],
                                 peak_psi_over_pi=j["peak_w_psi_over_pi"], paper_in=paper,
                                 ratio=j["peak_sigma_w_tip_in"] / paper, psd_convention=r.info["psd_convention"],
                                 gust_force=r.info.get("gust_force", "U^2 (ONERA)"),
                                 psi_over_pi=np.asarray(r.psi_over_pi), var_w_in2=np.asarray(r.var_w) / INCH**2,
                                 var_phi_deg2=np.asarray(r.var_phi) / DEG**2))
    return rows


def trends(rows) -> dict:
    """(reading, model) -> (peaks at MUS, growth from mu = 0.1 to 0.3, mean |ln ratio|)."""
    out = {}
    for row in rows:
        out.setdefault((row["reading"], row["model"]), []).append(row)
    res = {}
    for k, rs in out.items():
        rs = sorted(rs, key=lambda r: r["mu"])
        peaks = [r["peak_sigma_w_in"] for r in rs]
        res[k] = dict(peaks=peaks, growth=peaks[-1] / peaks[0] - 1.0,
                      log_err=float(np.mean([abs(math.log(r["ratio"])) for r in rs])))
    return res


def verdict(rows) -> str:
    """One line: which reading matches the paper's peaks and how closely."""
    t = trends(rows)
    (label, model), best = min(t.items(), key=lambda kv: kv[1]["log_err"])
    ratios = [r["ratio"] for r in rows if r["reading"] == label and r["model"] == model]
    return (f"Closest: {label}, {model}: ours/paper = " + " / ".join(f"{x:.2f}" for x in ratios)
            + f" at mu = 0.1 / 0.2 / 0.3 (within {100 * max(abs(x - 1) for x in ratios):.0f} %); growth "
            f"0.1 -> 0.3 {100 * best['growth']:+.0f} % against the paper's {100 * PAPER_TREND:+.0f} %.")


def single_record_table(records: int = 1000, duration: float = 15.0, bin_widths_hz=(1.0, 0.25), progress=None):
    """Per bin width (Hz): the distribution over ``records`` single records (ONERA, the
    paper's default case) of the number of variance peaks per cycle (flap, torsion), and of
    the peak's inflation over the exact value (var ratio). Also the seconds it took."""
    out = []
    for df in bin_widths_hz:
        n_bins = int(round(40.0 / df))
        if progress:
            progress(f"  single records: {records} x {duration:g} s, {df:g} Hz bins ({n_bins})")
        t0 = time.perf_counter()
        case = default_case(n_bins=n_bins)
        s = single_record_statistics(case, records=records, duration=duration)
        seconds = time.perf_counter() - t0
        vs, ve = s["var_single"], s["var_exact"]
        nw = np.array([count_periodic_peaks(v[:, 0]) for v in vs])
        nphi = np.array([count_periodic_peaks(v[:, 1]) for v in vs])
        infl_w = vs[:, :, 0].max(axis=1) / ve[:, 0].max()
        infl_p = vs[:, :, 1].max(axis=1) / ve[:, 1].max()
        out.append(dict(bin_width_hz=df, n_bins=n_bins, records=records, n_cycles=s["n_cycles"], seconds=seconds,
                        model=model_sizes(case.sizes.n_flap, case.sizes.n_torsion, case.sizes.n_elements),
                        flap_peaks=nw, torsion_peaks=nphi, inflation_w=infl_w, inflation_phi=infl_p,
                        exact_peaks=(count_periodic_peaks(ve[:, 0]), count_periodic_peaks(ve[:, 1]))))
    return out


def _share(counts, k):
    return float(np.mean(np.asarray(counts) == k))


def _dist(counts) -> str:
    c = np.asarray(counts)
    return ", ".join(f"{k}: {100 * _share(c, k):.1f} %" for k in range(int(c.max()) + 1) if np.any(c == k))


def _q(x) -> str:
    lo, med, hi = np.percentile(x, [5, 50, 95])
    return f"{med:.2f} ({lo:.2f}-{hi:.2f})"


def run_readings(out, quick: bool = False, progress=None) -> dict:
    """Compute both parts, write readings.csv, single_record.csv and their figures under
    ``out``; return the report's markdown lines, the files and the seconds."""
    from ..plots.readings import plot_readings, plot_single_record

    t0 = time.perf_counter()
    rows = readings_table(progress=progress)
    cols = ["reading", "model", "mu", "peak_sigma_w_in", "peak_psi_over_pi", "paper_in", "ratio", "psd_convention",
            "gust_force"]
    atomic_write_csv(out / "readings.csv", cols, [[r[c] for c in cols] for r in rows])
    fig = plot_readings(rows, READINGS[0][0], READINGS[1][0])
    atomic_savefig(fig, out / "readings.png", dpi=130)
    records = 200 if quick else 1000
    sr = single_record_table(records=records, progress=progress)
    cols2 = ["bin_width_hz", "record", "flap_peaks", "torsion_peaks", "inflation_var_w", "inflation_var_phi"]
    atomic_write_csv(out / "single_record.csv", cols2,
                     [[s["bin_width_hz"], i, int(s["flap_peaks"][i]), int(s["torsion_peaks"][i]),
                       float(s["inflation_w"][i]), float(s["inflation_phi"][i])]
                      for s in sr for i in range(s["records"])])
    fig = plot_single_record(sr)
    atomic_savefig(fig, out / "single_record.png", dpi=130)
    return dict(lines=render_readings(rows, sr), seconds=time.perf_counter() - t0,
                files=["readings.csv", "readings.png", "single_record.csv", "single_record.png"])


def render_readings(rows, sr) -> list[str]:
    """Markdown lines of the section: rows of :func:`readings_table`, sr of
    :func:`single_record_table`, each table after the line naming its sizes."""
    t = trends(rows)
    lines = ["## The paper's numbers: its spectral convention and gust scaling", "",
             "Peak tip-flap sigma_w (in) and its azimuth, exact periodic variances (docs/model.md, \"The paper's "
             "numbers\"). (b) reads the printed 0.0027 as the paper's Eqs. 25-26 apply it (S two-sided per rad/s, "
             "dw = 2 pi rad/s per 1 Hz bin: 4 pi times our variance, sqrt(4 pi) = 3.54 in sigma); (c) also scales the "
             "classical gust lift by U^2, as the paper's ONERA model does (ONERA: (c) = (b)). The paper: Fig. 9, "
             "time-frequency (classical), peaks near 0.8 pi.", "",
             *sizes_lines(rows),
             "| reading | model | mu | ours | paper | ours/paper | growth 0.1 -> 0.3 |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        g = t[(r["reading"], r["model"])]["growth"] if r["mu"] == MUS[-1] else None
        lines.append(f"| {r['reading']} | {r['model']} | {r['mu']:g} | {r['peak_sigma_w_in']:.4f} at "
                     f"{r['peak_psi_over_pi']:.2f} pi | {r['paper_in']:.2f} | {r['ratio']:.2f} | "
                     + (f"{100 * g:+.0f} % (paper {100 * PAPER_TREND:+.0f} %)" if g is not None else "") + " |")
    lines += ["", verdict(rows), "",
              "Fig. 10 (theta0 = 0, 3, 5 deg at mu = 0.2) has the mu = 0.2 rows' peaks under every reading: with "
              "u_eta = 0 the linear model's variance does not depend on theta0 (docs/model.md section 10).", "",
              "![readings](readings.png)", "",
              "Data: [readings.csv](readings.csv).", "",
              "### Single records (the paper's direct time-domain statistics)", "",
              "Each record: one realization of alpha_G (the Monte Carlo's phases), its periodic steady state over the "
              "whole cycles of 15 s, the variance at each azimuth over those cycles (the paper's estimate), ONERA "
              "model, mu = 0.1. Peaks per cycle counted with a prominence of 10 % of the curve's range (as for "
              "Fig. 8); inflation = the record's peak variance over the exact peak variance (median, 5-95 %).", "",
              *([f"Sizes: {sr[0]['model']}; gust bins and records per row.", ""] if sr else []),
              "| bins | records | flap peaks per cycle | torsion peaks per cycle | flap inflation | torsion inflation "
              "| exact curve's peaks | seconds |", "|---|---|---|---|---|---|---|---|"]
    for s in sr:
        lines.append(f"| {s['n_bins']} x {s['bin_width_hz']:g} Hz | {s['records']} x {s['n_cycles']} cycles | "
                     f"{_dist(s['flap_peaks'])} | {_dist(s['torsion_peaks'])} | {_q(s['inflation_w'])} | "
                     f"{_q(s['inflation_phi'])} | {s['exact_peaks'][0]}, {s['exact_peaks'][1]} | {s['seconds']:.1f} |")
    lines += ["", "![single records](single_record.png)", "", "Data: [single_record.csv](single_record.csv).", ""]
    return lines
