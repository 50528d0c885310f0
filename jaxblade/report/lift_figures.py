"""Figures 2-6: the lift comparison between the classical and ONERA models, driven by
the case file's [flow] and [lift] tables (paper's layout: classical solid, first lambda
dashed, second lambda circles)."""

from __future__ import annotations

import math

import numpy as np

from ..plots.canvas import subplots
from .figures import FigureResult


def _styles(ax, x, series, every=8):
    """series: list of (label, y); the first is the classical solid line."""
    for i, (label, y) in enumerate(series):
        y = np.asarray(y)
        if i == 0:
            ax.plot(x, y, "k-", lw=1.3, label=label)
        elif i == 1:
            ax.plot(x, y, "k--", lw=1.1, label=label)
        else:
            ax.plot(x[::every], y[::every], "ko", mfc="none", ms=4, label=label)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def _common(case):
    from ..analysis.lift import B_TABLE1, omega_from_k
    from ..params import Onera

    f = case["flow"]
    u0, theta0 = f["u0_m_s"], math.radians(f["theta0_deg"])
    if theta0 == 0.0:
        from ..errors import InputError

        raise InputError(f"{case['_path']}: flow.theta0_deg", 0.0, "a nonzero pitch (L0 = rho b a0 theta0 u0^2)")
    k = f["k_omega"] if "k_omega" in f else 2 * math.pi * f["omega_hz"] * B_TABLE1 / u0
    base = case["onera"]
    oneras = [Onera(lam=lam, a0=base["a0"], delta=base["delta"], s=base["s"]) for lam in case["lift"]["lambdas"]]
    return u0, theta0, k, float(omega_from_k(k, B_TABLE1, u0)), oneras, Onera(a0=base["a0"], delta=base["delta"],
                                                                              s=base["s"])


def _histories(case, mu, n_steps=256):
    from ..analysis.lift import B_TABLE1, classical_lift_cycle, cycle_stats, onera_lift_cycle
    from ..units import RHO_AIR

    u0, theta0, k, om, oneras, base = _common(case)
    t, rc = classical_lift_cycle(base, B_TABLE1, RHO_AIR, u0, mu, om, theta0, n_steps)
    series = [("classical", np.asarray(rc))]
    for o in oneras:
        d = onera_lift_cycle(o, B_TABLE1, RHO_AIR, u0, mu, om, theta0, n_steps)
        series.append((f"ONERA lambda_l = {float(o.lam):g}", np.asarray(d["ratio"])))
    stats = [{k2: float(v) for k2, v in cycle_stats(np.asarray(y)).items()} for _, y in series]
    return np.asarray(t), series, stats, k


def run_lift_history(case: dict, progress=None) -> FigureResult:
    no = case["figure"]["number"]
    mus = case["sweep"]["values"] if case.get("sweep") else [case["flow"]["mu"]]
    if case.get("sweep") and case["sweep"]["parameter"] != "mu":
        from ..errors import InputError

        raise InputError(f"{case['_path']}: sweep.parameter", case["sweep"]["parameter"], "'mu' for a lift history")
    fig, axes = subplots(1, len(mus), figsize=(5.2 * len(mus), 3.6), squeeze=False)
    rows, comps = [], []
    columns = ["mu", "t_s", "psi_over_pi", "model", "lambda_l", "lift_ratio"]
    diffs = {}
    for ax, mu in zip(axes[0], mus):
        t, series, stats, k = _histories(case, mu)
        _styles(ax, t, series)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(r"$L/L_0$")
        ax.set_title(rf"$k_\Omega$ = {k:.3g}, $\mu$ = {mu:g}", fontsize=9)
        T = t[1] * len(t)
        for label, y in series:
            lam = "" if label == "classical" else float(label.split("=")[1])
            for ti, yi in zip(t, y):
                rows.append([mu, float(ti), float(2 * ti / T), "classical" if lam == "" else "onera", lam, float(yi)])
        amp_c = stats[0]["amplitude"]
        for (label, y), st in zip(series[1:], stats[1:]):
            rel = abs(st["amplitude"] - amp_c) / amp_c
            diffs[(mu, label)] = float(np.sqrt(np.mean((y - series[0][1]) ** 2)))
            comps.append((f"amplitude of L/L0, mu = {mu:g}, {label} vs classical", "" if no != 2 else "very small difference",
                          f"{st['amplitude']:.4f} vs {amp_c:.4f} ({100 * rel:.1f} %)", ""))
        comps.append((f"mean of L/L0, mu = {mu:g}", "classical -> 2 pi / a0 = 1.065 at small k, ONERA -> 1",
                      ", ".join(f"{lab}: {st['mean']:.4f}" for (lab, _), st in zip(series, stats)), "agrees"
                      if abs(stats[0]["mean"] - 2 * math.pi / 5.9) < 0.05 else "see Fig. 4"))
    if no == 2:
        amps = [c for c in comps if c[0].startswith("amplitude")]
        for i, c in enumerate(amps):
            rel = float(c[2].split("(")[1].split(" ")[0])
            comps[comps.index(c)] = (c[0], "very small difference; lambda_l effect negligible", c[2],
                                     "agrees" if rel < 10 else "differs")
    if no == 3 and len(mus) >= 2:
        labs = sorted({lab for (_, lab) in diffs})
        for lab in labs:
            d = [diffs[(mu, lab)] for mu in mus]
            comps.append((f"rms difference ONERA - classical against mu ({', '.join(f'{m:g}' for m in mus)}), {lab}",
                          "decreases as mu decreases", ", ".join(f"{x:.4f}" for x in d),
                          "agrees" if all(a < b for a, b in zip(d, d[1:])) == (mus == sorted(mus)) else "differs"))
        for mu in mus:
            d = [diffs[(mu, lab)] for lab in labs]
            comps.append((f"rms difference ONERA - classical, mu = {mu:g}, lambda_l {' -> '.join(lab.split('= ')[1] for lab in labs)}",
                          "decreases as lambda_l rises 0.15 -> 0.3", ", ".join(f"{x:.4f}" for x in d),
                          "agrees" if d[-1] < d[0] else "differs"))
    for c in list(comps):
        if c[3] == "":
            comps[comps.index(c)] = (c[0], c[1] or "-", c[2], "-")
    title = f"Fig. {no}: {case['figure'].get('title', '')}"
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return FigureResult(case["_name"], no, title, columns, rows, fig, comps)


def run_lift_sweep(case: dict, progress=None) -> FigureResult:
    from ..analysis.lift import lift_sweep

    no = case["figure"]["number"]
    lift = case["lift"]
    stat = lift["statistic"]
    u0, theta0, _, _, oneras, base = _common(case)
    mu = case["flow"]["mu"]
    k = np.linspace(lift["k_min"], lift["k_max"], lift["k_points"])
    series = [("classical", np.asarray(lift_sweep(k, model="classical", onera=base, mu=mu, u0=u0, theta0=theta0)[stat]))]
    for o in oneras:
        series.append((f"ONERA lambda_l = {float(o.lam):g}",
                       np.asarray(lift_sweep(k, onera=o, mu=mu, u0=u0, theta0=theta0)[stat])))
    fig, ax = subplots(figsize=(5.5, 3.6))
    _styles(ax, k, series, every=max(1, len(k) // 20))
    ax.set_xlabel(r"$k_\Omega$")
    ax.set_ylabel({"mean": r"$(L/L_0)_{\rm ave}$", "rms": r"$(L/L_0)_{\rm rms}$ about the mean",
                   "amplitude": "half peak-to-peak of $L/L_0$"}[stat])
    title = f"Fig. {no}: {case['figure'].get('title', '')}"
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    cols = ["k_omega"] + [f"{stat}_{'classical' if i == 0 else 'onera_lambda_' + format(float(o.lam), 'g')}"
                          for i, o in enumerate([None] + oneras)]
    rows = [[float(kk)] + [float(s[1][i]) for s in series] for i, kk in enumerate(k)]
    comps = []
    if stat == "mean":
        comps.append(("classical mean at the smallest k", "2 pi / a0 = 1.065 (quasi-steady)",
                      f"{series[0][1][0]:.4f} at k = {k[0]:.3g}", "agrees" if abs(series[0][1][0] - 1.065) < 0.02 else "differs"))
        for lab, y in series[1:]:
            comps.append((f"{lab} mean at the largest k", "approaches 1 as k grows", f"{y[-1]:.4f} at k = {k[-1]:.3g}",
                          "agrees" if abs(y[-1] - 1) < abs(y[0] - 1) + 0.02 else "differs"))
        for lab, y in series:
            ext = len(_extrema(y))
            comps.append((f"{lab}: shape of the mean against k", "a decaying oscillation",
                          f"{ext} interior extrema; range {np.min(y):.4f}-{np.max(y):.4f}",
                          "agrees" if ext >= 1 else "monotone here (no oscillation)"))
    else:
        small = k <= 0.3
        d = [float(np.mean(np.abs(y[small] - series[0][1][small]))) for _, y in series[1:]]
        comps.append((f"mean |ONERA - classical| {stat} for k <= 0.3", "lambda_l = 0.3 closest to classical",
                      ", ".join(f"{lab}: {x:.4f}" for (lab, _), x in zip(series[1:], d)),
                      "agrees" if len(d) > 1 and d[-1] < d[0] else "differs"))
    return FigureResult(case["_name"], no, title, cols, rows, fig, comps)


def _extrema(y):
    dy = np.diff(y)
    return np.nonzero(np.sign(dy[1:]) * np.sign(dy[:-1]) < 0)[0]


def run_step_response(case: dict, progress=None) -> FigureResult:
    from ..analysis.lift import B_TABLE1, figure6_data, onera_step_response
    from ..params import Onera

    lift = case["lift"]
    tau_max, n = lift["tau_max"], lift["n_tau"] - 1
    ref = figure6_data(tau_max, n)  # Wagner/Kussner (Jones, Sears-Sparks, exact)
    tau = np.asarray(ref["tau"])
    base = case["onera"]
    cols = ["tau", "wagner_jones", "wagner_exact", "kussner_sears_sparks", "kussner_exact"]
    data = {c: np.asarray(ref[c]) for c in cols}
    for lam in lift["lambdas"]:
        for delta in (0.0, base["delta"]):
            o = Onera(lam=lam, a0=base["a0"], delta=delta, s=base["s"])
            data[f"onera_pitch_lambda_{lam:g}_delta_{delta:g}"] = np.asarray(
                onera_step_response(tau_max, o, "pitch", n, B_TABLE1)[1])
        data[f"onera_plunge_lambda_{lam:g}"] = np.asarray(
            onera_step_response(tau_max, Onera(lam=lam, a0=base["a0"], s=base["s"]), "plunge", n, B_TABLE1)[1])
    cols = list(data)
    fig, axes = subplots(1, 2, figsize=(10, 3.6))
    ev = max(1, len(tau) // 40)
    ax = axes[0]
    ax.plot(tau, data["wagner_jones"], "k--", label="Wagner (Jones)")
    ax.plot(tau, data["wagner_exact"], color="0.6", lw=2.5, alpha=0.6, label="Wagner (exact)")
    for lam, mk in zip(lift["lambdas"], "os^v"):
        ax.plot(tau[::ev], data[f"onera_pitch_lambda_{lam:g}_delta_{base['delta']:g}"][::ev], "k" + mk, mfc="none",
                ms=4, label=rf"ONERA $\lambda_l$={lam:g}, $\delta_l$={base['delta']:g}")
        ax.plot(tau, data[f"onera_pitch_lambda_{lam:g}_delta_0"], ":", lw=1, label=rf"ONERA $\lambda_l$={lam:g}, $\delta_l$=0")
    ax.set_title("(a) step in pitch (Wagner)", fontsize=9)
    ax = axes[1]
    ax.plot(tau, data["kussner_sears_sparks"], "k-", label="Kussner (Sears-Sparks)")
    ax.plot(tau, data["kussner_exact"], color="0.6", lw=2.5, alpha=0.6, label="Kussner (exact)")
    for lam, mk in zip(lift["lambdas"], "os^v"):
        ax.plot(tau[::ev], data[f"onera_plunge_lambda_{lam:g}"][::ev], "k" + mk, mfc="none", ms=4,
                label=rf"ONERA $\lambda_l$={lam:g}")
    ax.set_title("(b) step in plunge (Kussner)", fontsize=9)
    for ax in axes:
        ax.set_xlabel(r"$\tau = u_0 t / b$")
        ax.set_ylabel(r"$\bar L(\tau)$")
        ax.set_ylim(0, 1.05)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    title = f"Fig. 6: {case['figure'].get('title', '')}"
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    rows = [[float(data[c][i]) for c in cols] for i in range(len(tau))]
    comps = []
    w = data["wagner_exact"]
    dev = {lam: float(np.max(np.abs(data[f"onera_pitch_lambda_{lam:g}_delta_{base['delta']:g}"][1:] - w[1:])))
           for lam in lift["lambdas"]}
    dev0 = {lam: float(np.max(np.abs(data[f"onera_pitch_lambda_{lam:g}_delta_0"][1:] - w[1:]))) for lam in lift["lambdas"]}
    lam0 = lift["lambdas"][0]
    comps.append((f"max |ONERA pitch - Wagner (exact)|, delta_l = {base['delta']:g}",
                  f"lambda_l = {lam0:g} very close to Wagner", ", ".join(f"lambda {k2:g}: {v:.3f}" for k2, v in dev.items()),
                  "agrees" if dev[lam0] < 0.1 else "differs"))
    if len(lift["lambdas"]) > 1:
        l1, l2 = lift["lambdas"][:2]
        gap = float(np.max(np.abs(data[f"onera_pitch_lambda_{l1:g}_delta_{base['delta']:g}"]
                                  - data[f"onera_pitch_lambda_{l2:g}_delta_{base['delta']:g}"])))
        gap0 = float(np.max(np.abs(data[f"onera_pitch_lambda_{l1:g}_delta_0"] - data[f"onera_pitch_lambda_{l2:g}_delta_0"])))
        comps.append(("max gap between the two lambdas, delta_l = 3.245 vs delta_l = 0", "small with delta_l, larger without",
                      f"{gap:.3f} vs {gap0:.3f}", "agrees" if gap < gap0 else "differs"))
    comps.append(("max |ONERA pitch - Wagner|, delta_l = 0", "larger difference",
                  ", ".join(f"lambda {k2:g}: {v:.3f}" for k2, v in dev0.items()), "agrees" if dev0[lam0] > dev[lam0] else "differs"))
    k_dev = {lam: float(np.max(np.abs(data[f"onera_plunge_lambda_{lam:g}"][1:] - data["kussner_exact"][1:])))
             for lam in lift["lambdas"]}
    comps.append(("max |ONERA plunge - Kussner (exact)|", "-", ", ".join(f"lambda {k2:g}: {v:.3f}" for k2, v in k_dev.items()),
                  "-"))
    return FigureResult(case["_name"], 6, title, cols, rows, fig, comps)
