"""Plots of benchmarks/results/bench_mc.json: scaling.png and parametric.png.

    python benchmarks/plot_bench.py [results/bench_mc.json]
"""

from __future__ import annotations

import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def _ok(rows):
    return [r for r in rows if "error" not in r]


def scaling(res, path):
    fig, ax = plt.subplots(2, 2, figsize=(10, 8))
    a = ax[0, 0]
    allrows = _ok(res["solver"])
    ndevs = sorted({r.get("devices", 1) for r in allrows})
    for nd in ndevs:
        rr = [r for r in allrows if r.get("devices", 1) == nd]
        Nd = [r["realizations"] for r in rr]
        a.loglog(Nd, [r["ns_per_realization_step"] for r in rr], "o-", label=f"solver, whole call, {nd} device(s)")
        a.loglog(Nd, [r["kernel_ns_per_realization_step"] for r in rr], "s--", label=f"solver, kernel, {nd} device(s)")
    rows = [r for r in allrows if r.get("devices", 1) == 1]
    N = [r["realizations"] for r in rows]
    if all("superposed" in r for r in rows):
        a.loglog(N, [r["superposed"]["ns_per_realization_step"] for r in rows], "v-",
                 label="onera-superposed (superposed_variance, same estimate)")
    for k, v in res.get("baselines", {}).items():
        if isinstance(v, dict) and "ns_per_realization_step" in v:
            a.axhline(v["ns_per_realization_step"], ls=":", lw=1, color="gray")
            a.text(N[0], v["ns_per_realization_step"] * 1.1, k, fontsize=7, color="gray")
    a.axhline(10, color="r", lw=0.8)
    a.text(N[-1], 11, "target 10 ns", color="r", fontsize=7, ha="right")
    a.set_xlabel("realizations")
    a.set_ylabel("ns per realization-step")
    a.set_title("(a) realizations (15 s, dt = 1/800 s)")
    a.legend(fontsize=7)
    sc = res.get("scaling")
    if sc is None:  # --quick: realizations only
        for x in (ax[0, 1], ax[1, 0], ax[1, 1]):
            x.set_axis_off()
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return
    a = ax[0, 1]
    d = _ok(sc["durations"])
    a.loglog([r["duration_s"] for r in d], [r["warm_s"] for r in d], "o-", label="warm call")
    a.loglog([r["duration_s"] for r in d], [r["kernel_s"] for r in d], "s--", label="kernel alone")
    a.set_xlabel("duration (s)")
    a.set_ylabel("time (s)")
    a.set_title(f"(b) duration ({sc['realizations']} realizations)")
    a.legend(fontsize=7)
    a = ax[1, 0]
    m = _ok(sc["modes"])
    a.plot([r["n_state"] for r in m], [r["kernel_ns_per_realization_step"] for r in m], "o-")
    for r in m:
        a.annotate(f"{r['n_flap']}+{r['n_torsion']}", (r["n_state"], r["kernel_ns_per_realization_step"]), fontsize=7)
    a.set_xlabel("state size n = 2 (nf + nt) + NN")
    a.set_ylabel("ns per realization-step")
    a.set_title(f"(c) mode counts (NN = 4; kernel, {sc['realizations']} realizations)")
    a = ax[1, 1]
    e = _ok(sc["elements"])
    a.plot([r["n_elements"] for r in e], [r["kernel_ns_per_realization_step"] for r in e], "o-")
    a.set_xlabel("NN (ONERA elements)")
    a.set_ylabel("ns per realization-step")
    a.set_title(f"(d) spanwise elements (3 + 2 modes; kernel, {sc['realizations']} realizations)")
    fig.suptitle(f"Monte Carlo cost, {res['machine']['cpu']}, {res['machine']['cores_available']} cores, float64")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def parametric(res, path):
    fig, a = plt.subplots(figsize=(6, 4.5))
    rows = [r for r in _ok(res["solver"]) if r.get("devices", 1) == 1]
    a.loglog([r["realizations"] for r in rows], [r["ns_per_realization_step"] for r in rows], "o-",
             label="u_eta = 0: exact periodic maps, lifted (15 s, 1 device)")
    pr = _ok(res["parametric"]["rows"])
    a.loglog([r["realizations"] for r in pr], [r["ns_per_realization_step"] for r in pr], "s-",
             label=f"u_eta rms = {res['parametric']['u_eta_rms_ratio']} u0: RK4, own coefficients")
    a.set_xlabel("realizations")
    a.set_ylabel("ns per realization-step")
    a.set_title("Random parametric case vs periodic case")
    a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    src = argv[0] if argv else os.path.join(HERE, "results", "bench_mc.json")
    with open(src) as f:
        res = json.load(f)
    out = os.path.dirname(os.path.abspath(src))
    suffix = "_quick" if res.get("quick") else ""
    scaling(res, os.path.join(out, f"scaling{suffix}.png"))
    parametric(res, os.path.join(out, f"parametric{suffix}.png"))
    print("wrote", os.path.join(out, f"scaling{suffix}.png"), os.path.join(out, f"parametric{suffix}.png"))


if __name__ == "__main__":
    main()
