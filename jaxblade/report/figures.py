"""One runner per kind of case: compute a figure's data, its CSV, its plot and the lines
that set it beside the paper."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..api import variance
from ..casefile import stall_of, to_case, variance_options
from ..units import DEG, INCH


@dataclass
class FigureResult:
    """What one case produced. ``columns``/``rows`` are the CSV; ``figure`` a matplotlib
    figure; ``comparisons`` rows of (quantity, paper, ours, verdict) for report.md."""

    name: str
    number: int
    title: str
    columns: list[str]
    rows: list[list]
    figure: object
    comparisons: list[tuple[str, str, str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def count_periodic_peaks(y, rel_prominence: float = 0.1) -> int:
    """Local maxima of a periodic sequence whose prominence exceeds ``rel_prominence`` of
    its range (a cyclic scan; a flat curve has 0 peaks)."""
    import scipy.signal

    y = np.asarray(y, float)
    rng = float(np.max(y) - np.min(y))
    if rng <= 1e-12 * max(abs(float(np.max(y))), 1e-300):
        return 0
    n = len(y)
    shift = int(np.argmin(y))  # start at a minimum so no peak straddles the ends
    yy = np.concatenate([np.roll(y, -shift), np.roll(y, -shift)[:1]])
    peaks, _ = scipy.signal.find_peaks(yy, prominence=rel_prominence * rng)
    return int(np.sum(peaks < n))


def variance_result(method: str, case: dict, sweep_value=None):
    """Run one method (a case file's name, :data:`jaxblade.casefile.METHODS`) on one
    case at one value of its sweep, through :func:`jaxblade.variance` (with the case's
    stall model where its [onera] names one)."""
    c = to_case(case, sweep_value)
    name, opts = variance_options(method, case["run"], u_eta=float(c.gust.u_eta_rms_ratio) > 0,
                                  stall=stall_of(case, c.onera))
    return variance(c, name, **opts)


_VAR_COLUMNS = ["sweep_parameter", "sweep_value", "method", "psi_over_pi", "var_w_tip_in2", "var_phi_tip_deg2",
                "stderr_var_w_tip_in2", "stderr_var_phi_tip_deg2", "sigma_w_tip_in", "sigma_phi_tip_deg"]

#: The paper's printed numbers, by mu: the peak tip sigma_w (in) near psi = 0.8 pi, from its
#: time-frequency method, printed in section IV's text for Fig. 9a (docs/model.md section
#: 10). Marked on Figs. 8 (mu = 0.1) and 9. Fig. 10 (theta0 at mu = 0.2) and the lift
#: figures have no value printed: nothing is marked there.
PAPER_PEAK_SIGMA_W_IN = {0.1: 0.16, 0.2: 0.20, 0.3: 0.23}
PAPER_PEAK_FIGURE = "Fig. 9a"


def run_variance(case: dict, progress=None) -> FigureResult:
    from ..plots.variance import mark_paper_values, plot_grouped, plot_variance_panels

    fig_no = case["figure"]["number"]
    sweep = case.get("sweep")
    pname = sweep["parameter"] if sweep else None
    values = sweep["values"] if sweep else [None]
    curves, rows, comps, notes = [], [], [], []
    for v in values:
        for method in case["run"]["methods"]:
            if method in ("onera-exact", "classical-exact") and pname == "u_eta_rms_ratio" and v:
                continue  # not periodic: no exact periodic variance with u_eta != 0
            label = method if pname is None else f"{method}, {pname} = {v:g}"
            if progress:
                progress(f"  {label}")
            r = variance_result(method, case, v)
            var_w_in2 = np.asarray(r.var_w) / INCH**2
            var_p_deg2 = np.asarray(r.var_phi) / DEG**2
            se_w = None if r.stderr_var_w is None else np.asarray(r.stderr_var_w) / INCH**2
            se_p = None if r.stderr_var_phi is None else np.asarray(r.stderr_var_phi) / DEG**2
            curves.append(dict(label=label, method=method, value=v, psi_over_pi=np.asarray(r.psi_over_pi),
                               var_w_in2=var_w_in2, var_phi_deg2=var_p_deg2,
                               stderr_var_w_in2=se_w, stderr_var_phi_deg2=se_p))
            for i, psi in enumerate(np.asarray(r.psi_over_pi)):
                rows.append([pname or "", "" if v is None else float(v), method, float(psi), float(var_w_in2[i]),
                             float(var_p_deg2[i]), 0.0 if se_w is None else float(se_w[i]),
                             0.0 if se_p is None else float(se_p[i]), float(math.sqrt(max(var_w_in2[i], 0))),
                             float(math.sqrt(max(var_p_deg2[i], 0)))])
            j = r.to_json()
            mu = v if pname == "mu" else case["flow"]["mu"]
            paper_peak = PAPER_PEAK_SIGMA_W_IN.get(round(mu, 3)) if fig_no in (8, 9) else None
            ours = f"{j['peak_sigma_w_tip_in']:.4f} in at psi = {j['peak_w_psi_over_pi']:.2f} pi"
            if paper_peak is not None:
                ratio = j["peak_sigma_w_tip_in"] / paper_peak
                comps.append((f"peak sigma_w, {label}", f"{paper_peak:.2f} in near psi = 0.8 pi", ours,
                              f"ours/paper = {ratio:.2f}; azimuth {'agrees' if abs(j['peak_w_psi_over_pi'] - 0.8) < 0.15 else 'differs'}"))
            else:
                comps.append((f"peak sigma_w, {label}", "-", ours, "no number in the paper"))
            nw, npk = count_periodic_peaks(var_w_in2), count_periodic_peaks(var_p_deg2)
            if fig_no == 8:
                comps.append((f"peaks per cycle (flap, torsion), {label}", "about 2, 4", f"{nw}, {npk}",
                              "agrees" if (nw, npk) == (2, 4) else "differs"))
            if r.info:
                notes.append(f"{label}: " + ", ".join(f"{k} = {_fmt(x)}" for k, x in r.info.items()
                                                     if isinstance(x, (int, float, str))))
    title = f"Fig. {fig_no}: {case['figure'].get('title', '')}"
    if fig_no == 9:
        tf = [c for c in curves if c["method"].startswith("classical")]
        td = [c for c in curves if c["method"].startswith("onera")]
        fig = plot_grouped(curves, title, [("(a) time-frequency", tf), ("(b) ONERA (exact and direct time domain)", td)])
    else:
        fig = plot_variance_panels(curves, title)
    if fig_no in (8, 9):  # the paper's peak sigma_w, near psi = 0.8 pi (docs/model.md section 10)
        mus = sorted({round(c["value"] if pname == "mu" else case["flow"]["mu"], 3) for c in curves})
        mark_paper_values(fig, [(0.8, PAPER_PEAK_SIGMA_W_IN[m] ** 2, f"paper ({PAPER_PEAK_FIGURE}): peak sigma_w = "
                                 f"{PAPER_PEAK_SIGMA_W_IN[m]:.2f} in, mu = {m:g}")
                                for m in mus if m in PAPER_PEAK_SIGMA_W_IN])
    _relative_comparisons(fig_no, pname, curves, comps)
    return FigureResult(case["_name"], fig_no, title, _VAR_COLUMNS, rows, fig, comps, notes)


def _relative_comparisons(fig_no, pname, curves, comps):
    """The paper's qualitative statements about sweeps, checked on our curves."""
    if pname is None:
        return
    by_method = {}
    for c in curves:
        by_method.setdefault(c["method"], []).append(c)
    for method, cs in by_method.items():
        if len(cs) < 2:
            continue
        peaks = [float(np.max(c["var_w_in2"])) for c in cs]
        peaks_p = [float(np.max(c["var_phi_deg2"])) for c in cs]
        vals = ", ".join(f"{c['value']:g}" for c in cs)
        if pname in ("mu", "u_eta_rms_ratio"):
            rising = all(b > a for a, b in zip(peaks, peaks[1:]))
            comps.append((f"peak sigma_w^2 against {pname} ({vals}), {method}", "increases",
                          ", ".join(f"{p:.4g}" for p in peaks) + " in^2", "agrees" if rising else "differs"))
            if pname == "u_eta_rms_ratio":
                rising_p = all(b > a for a, b in zip(peaks_p, peaks_p[1:]))
                comps.append((f"peak sigma_phi^2 against {pname}, {method}", "increases (a little)",
                              ", ".join(f"{p:.4g}" for p in peaks_p) + " deg^2", "agrees" if rising_p else "differs"))
        if pname == "theta0_deg":
            spread = (max(peaks) - min(peaks)) / max(peaks)
            comps.append((f"peak sigma_w^2 against theta0 ({vals} deg), {method}", "increases slightly",
                          ", ".join(f"{p:.4g}" for p in peaks) + f" in^2 (spread {spread:.1e})",
                          "the linear model's variance cannot depend on theta0 when u_eta = 0 (theta0 moves only "
                          "the periodic mean); differences here are sampling noise" if spread < 0.05 else "differs"))


def _fmt(x):
    return f"{x:.4g}" if isinstance(x, float) else str(x)
