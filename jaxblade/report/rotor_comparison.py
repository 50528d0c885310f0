"""The question the paper raises (docs/rotor.md): how far is the paper's nonrotating blade
in a pulsating stream from the rotating blade in forward flight that it stands in for?

For each blade (the paper's blade turning at Omega_R, ``examples/rotating_paper_blade.toml``,
and the small rotor blade, ``examples/rotor_blade.toml``) and each advance ratio mu_R, three
runs of the exact periodic variance (``onera-exact``, body-fixed turbulence):

- ``rotor``: the rotating blade in forward flight (the rotating structure, the span-varying
  stream U_l = Omega_R r_l + mu_R Omega_R R_tip sin psi);
- ``rotor, nonrotating structure``: the same aerodynamics on the structure at rest
  (``Rotor.stiffening = False``);
- ``simulation``: the paper's model (``Case.rotor = None``) matched the paper's way at the
  reference station r_ref = R_REF_FRACTION R_tip = 0.75 R_tip: u0 = Omega_R r_ref,
  mu = mu_R R_tip / r_ref, Omega = Omega_R (``aero.rotor.rotor_flow``), the same blade
  (without rotation), the same air density and the same alpha_G spectrum (the rotor's
  body-fixed gust is w_G = U_ref alpha_G with U_ref = u0, the simulation's lift is
  a0 rho b U(t)^2 alpha_G: at the reference station in hover the two gusts are the same).

rotor / rotor-nonrotating-structure isolates the rotating structure (centrifugal stiffening,
propeller moment, centroid coupling) at the rotor's aerodynamics; rotor-nonrotating-structure
/ simulation isolates the stream (span-varying mean and time constants, the gust lift
U_l U_ref instead of U^2, the radial flow on the flap slope) on the same structure.

    python -m jaxblade.report.rotor_comparison [--quick] [--blade KEY ...] [--advance-ratio MU_R ...] --out DIR

writes DIR/rotor_comparison.json, DIR/rotor_comparison.md (the table) and
DIR/rotor_vs_simulation.png (the figure).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from .. import api
from ..structure.galerkin import natural_frequencies
from ..aero.rotor import MAX_ADVANCE_RATIO, R_REF_FRACTION, rotor_flow, tip_radius
from ..casefile import load_case, to_case
from ..errors import UnstableSystemError
from ..params import Case
from ..plots.canvas import subplots

__all__ = ["EXAMPLES", "BLADES", "ADVANCE_RATIOS", "CRUISE", "QUICK", "FULL", "blade_case", "matched_simulation",
           "nonrotating_structure", "sigma_rows", "comparison", "render_table", "draw", "main"]

#: the repository's example case files
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: (key, label, case file, blade overrides, rotor overrides). The rotor blade's source gives
#: no structural damping; with none (and with 2 %) its torsion modes are unstable under
#: the ONERA aerodynamics at the file's 750 rpm, in the rotor and in the simulation alike
#: (largest real parts in hover: +10.0 and +0.2 1/s for the rotor, +9.5 and +0.6 for the
#: simulation); 4 % modal damping is taken (the file's damping_ratio, held here too), stated in docs/rotor.md. At 750 rpm the
#: matched simulation's stream passes the strip's torsional divergence speed in each
#: period; "strip-500" runs it at 500 rpm, clear of it.
BLADES = (("paper", "the paper's blade at Omega_R = 2 pi 8 rad/s", "rotating_paper_blade.toml", {}, {}),
          ("strip", "the rotor blade (Epps & Chandra strip, 750 rpm)", "rotor_blade.toml", {"zeta": 0.04}, {}),
          ("strip-500", "the rotor blade at 500 rpm", "rotor_blade.toml", {"zeta": 0.04},
           {"speed": 500 * 2 * math.pi / 60}))

#: the advance ratios mu_R of the comparison as run (before reversed flow was modelled the
#: paper's blade, hub radius 0 and 4 elements, was refused at mu_R >= 0.125)
ADVANCE_RATIOS = (0.05, 0.1)
#: the cruise advance ratios of the comparison's second table (``--advance-ratio 0.3 --advance-ratio 0.4``),
#: in the reversed-flow regime (the ONERA methods model it: docs/model.md, "Reversed flow")
CRUISE = (0.3, 0.4)

#: sizes: gust bins on the case's band, the azimuth grid, the advance ratios (and, for
#: the quick path, the blades it runs unless told: each run compiles its own system)
QUICK = dict(n_bins=4, n_azimuth=4, advance_ratios=(0.1,), blades=("paper",))
FULL = dict(n_bins=16, n_azimuth=12, advance_ratios=ADVANCE_RATIOS)

RUNS = ("rotor", "rotor, nonrotating structure", "simulation")


def blade_case(file: str, overrides: dict, advance_ratio: float, n_bins: int, rotor: dict | None = None) -> Case:
    """The rotor case of an example file at advance ratio mu_R, with ``n_bins`` gust bins
    on its band, the blade overrides (e.g. zeta) and the rotor overrides (e.g. speed)."""
    c = to_case(load_case(EXAMPLES / file, figure=False))
    return dataclasses.replace(c, blade=dataclasses.replace(c.blade, **overrides),
                               gust=dataclasses.replace(c.gust, n_bins=n_bins),
                               rotor=dataclasses.replace(c.rotor, advance_ratio=advance_ratio, **(rotor or {})))


def matched_simulation(case: Case) -> Case:
    """The paper's nonrotating pulsating-stream case matched to the rotor case at the
    reference station r_ref = R_REF_FRACTION R_tip: u0 = Omega_R r_ref, mu = mu_R R_tip /
    r_ref, Omega = Omega_R, theta0 = the collective (``rotor_flow``); the same blade, air
    density and alpha_G spectrum; no rotor."""
    return dataclasses.replace(case, rotor=None, flow=rotor_flow(case))


def nonrotating_structure(case: Case) -> Case:
    """The rotor case on the structure at rest (the rotor's aerodynamics unchanged)."""
    return dataclasses.replace(case, rotor=dataclasses.replace(case.rotor, stiffening=False))


def _sigmas(res) -> dict:
    sw = np.sqrt(np.maximum(np.asarray(res.var_w), 0.0))
    sp = np.degrees(np.sqrt(np.maximum(np.asarray(res.var_phi), 0.0)))
    return dict(psi_over_pi=np.asarray(res.psi_over_pi).tolist(), sigma_w_tip_m=sw.tolist(),
                sigma_phi_tip_deg=sp.tolist())


def _run(case: Case, n_azimuth: int) -> dict:
    try:
        return _sigmas(api.variance(case, "onera-exact", n_azimuth=n_azimuth))
    except UnstableSystemError as exc:  # no stationary variance: a result of its own
        return dict(unstable=str(exc))


def sigma_rows(case: Case, n_azimuth: int) -> dict:
    """run name -> {psi_over_pi, sigma_w_tip_m, sigma_phi_tip_deg} of the three runs
    (module docstring) of one rotor case, by onera-exact; {unstable: the message} for a
    run whose periodic system is unstable (Floquet)."""
    cases = dict(zip(RUNS, (case, nonrotating_structure(case), matched_simulation(case))))
    return {k: _run(c, n_azimuth) for k, c in cases.items()}


def _frequencies_hz(case: Case) -> list[float]:
    f = natural_frequencies(case.blade, case.sizes, case.rotor)[0]
    return [float(x) for x in np.asarray(f)[:3]]


def comparison(quick: bool = False, blades=None, advance_ratios=None) -> dict:
    """The whole comparison: per blade and advance ratio, the matching (rotor and
    simulation numbers), the three runs' curves, and the frequencies with and without
    rotation (Hz). blades: None (all of BLADES; quick: QUICK["blades"]) or the keys to run;
    advance_ratios: None (the sizes' own) or the mu_R to run (e.g. CRUISE)."""
    sz = QUICK if quick else FULL
    if advance_ratios is not None:
        sz = dict(sz, advance_ratios=tuple(advance_ratios))
    if blades is None:
        blades = sz.get("blades")
    out = dict(reference_fraction=R_REF_FRACTION, sizes=dict(n_bins=sz["n_bins"], n_azimuth=sz["n_azimuth"],
                                                             advance_ratios=list(sz["advance_ratios"])), blades=[])
    for key, label, file, over, rot_over in BLADES:
        if blades is not None and key not in blades:
            continue
        for mu in sz["advance_ratios"]:
            c = blade_case(file, over, mu, sz["n_bins"], rot_over)
            sim = matched_simulation(c)
            rot = c.rotor
            R_tip = float(tip_radius(c))
            out["blades"].append(dict(
                key=key, label=label, file=file, blade_overrides=over, rotor_overrides=rot_over, advance_ratio=mu,
                rotor=dict(speed_rad_s=float(rot.speed), hub_radius_m=float(rot.hub_radius), tip_radius_m=R_tip,
                           tip_speed_m_s=float(rot.speed) * R_tip, reference_radius_m=R_REF_FRACTION * R_tip),
                simulation=dict(u0_m_s=float(sim.flow.u0), mu=float(sim.flow.mu), omega_rad_s=float(sim.flow.omega)),
                frequencies_hz=dict(rotating=_frequencies_hz(c), nonrotating=_frequencies_hz(sim)),
                runs=sigma_rows(c, sz["n_azimuth"])))
    return out


def _stats(run: dict, key: str) -> tuple[float, float, float]:
    if "unstable" in run:
        return (math.nan,) * 3
    v = np.asarray(run[key])
    i = int(np.argmax(v))
    return float(v[i]), float(np.mean(v)), float(run["psi_over_pi"][i])


def render_table(comp: dict) -> list[str]:
    """Markdown lines: per blade, advance ratio and run, the peak and azimuth-mean of
    sigma_w_tip (mm) and sigma_phi_tip (deg), the azimuth of each peak, and the ratio of
    each to the simulation's."""
    lines = ["| blade | mu_R | run | peak sigma_w (mm) | at psi/pi | mean sigma_w (mm) | /sim peak, mean | "
             "peak sigma_phi (deg) | at psi/pi | mean sigma_phi (deg) | /sim peak, mean |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for b in comp["blades"]:
        sim_w = _stats(b["runs"]["simulation"], "sigma_w_tip_m")
        sim_p = _stats(b["runs"]["simulation"], "sigma_phi_tip_deg")
        for name in RUNS:
            if "unstable" in b["runs"][name]:
                msg = b["runs"][name]["unstable"]
                rate = msg[msg.find("growth rate"):].split(";")[0].strip(")")
                lines.append(f"| {b['key']} | {b['advance_ratio']:g} | {name} | unstable ({rate}) | | | | | | | |")
                continue
            w = _stats(b["runs"][name], "sigma_w_tip_m")
            p = _stats(b["runs"][name], "sigma_phi_tip_deg")
            lines.append(f"| {b['key']} | {b['advance_ratio']:g} | {name} | {1e3 * w[0]:.4f} | {w[2]:.2f} | "
                         f"{1e3 * w[1]:.4f} | {w[0] / sim_w[0]:.3f}, {w[1] / sim_w[1]:.3f} | {p[0]:.4f} | {p[2]:.2f} | "
                         f"{p[1]:.4f} | {p[0] / sim_p[0]:.3f}, {p[1] / sim_p[1]:.3f} |")
    return lines


def render_matching(comp: dict) -> list[str]:
    """Markdown lines: the matching of each case and the first three frequencies."""
    lines = ["| blade | mu_R | Omega_R (rad/s) | R_tip (m) | r_ref (m) | sim u0 (m/s) | sim mu | sim Omega (rad/s) | "
             "f1-f3 rotating (Hz) | f1-f3 at rest (Hz) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for b in comp["blades"]:
        r, s, f = b["rotor"], b["simulation"], b["frequencies_hz"]
        lines.append(f"| {b['key']} | {b['advance_ratio']:g} | {r['speed_rad_s']:.4f} | {r['tip_radius_m']:.4f} | "
                     f"{r['reference_radius_m']:.4f} | {s['u0_m_s']:.4f} | {s['mu']:.4f} | {s['omega_rad_s']:.4f} | "
                     f"{', '.join(f'{x:.2f}' for x in f['rotating'])} | {', '.join(f'{x:.2f}' for x in f['nonrotating'])} |")
    return lines


def draw(comp: dict, path) -> None:
    """The figure: sigma_w_tip (mm) and sigma_phi_tip (deg) against azimuth, one row per
    blade, the three runs per advance ratio."""
    keys = list(dict.fromkeys(b["key"] for b in comp["blades"]))
    fig, axes = subplots(len(keys), 2, figsize=(10, 3.4 * len(keys)), squeeze=False)
    styles = {"rotor": "-", "rotor, nonrotating structure": ":", "simulation": "--"}
    colors = ["C0", "C3", "C2", "C1"]
    for b in comp["blades"]:
        row = keys.index(b["key"])
        mus = [x["advance_ratio"] for x in comp["blades"] if x["key"] == b["key"]]
        col = colors[mus.index(b["advance_ratio"]) % len(colors)]
        for name in RUNS:
            run = b["runs"][name]
            if "unstable" in run:
                continue
            psi = np.append(run["psi_over_pi"], np.asarray(run["psi_over_pi"][0]) + 2.0)
            for j, (k, scale) in enumerate((("sigma_w_tip_m", 1e3), ("sigma_phi_tip_deg", 1.0))):
                y = scale * np.append(run[k], run[k][0])
                axes[row, j].plot(psi, y, styles[name], color=col, marker=".",
                                  label=f"mu_R = {b['advance_ratio']:g}, {name}")
        for j, lab in enumerate(("tip sigma_w (mm)", "tip sigma_phi (deg)")):
            ax = axes[row, j]
            ax.set_title(b["label"], fontsize=9)
            ax.set_xlabel("azimuth psi / pi")
            ax.set_ylabel(lab)
            ax.set_xlim(0, 2)
            ax.grid(alpha=0.3)
    for row in range(len(keys)):
        axes[row, 0].legend(fontsize=6)
    fig.suptitle("Rotating blade in forward flight vs the matched nonrotating pulsating-stream simulation "
                 f"(onera-exact; reference station {comp['reference_fraction']:g} R_tip)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m jaxblade.report.rotor_comparison",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the smallest sizes (the paper's blade unless --blade, one advance ratio, 4 bins, 4 azimuths)")
    ap.add_argument("--out", required=True, help="the output folder")
    ap.add_argument("--blade", action="append", choices=[b[0] for b in BLADES],
                    help="run only this blade (repeatable; default: all)")
    ap.add_argument("--advance-ratio", action="append", type=float, metavar="MU_R",
                    help=f"run this advance ratio mu_R (repeatable; default {', '.join(map(str, ADVANCE_RATIOS))}, "
                    f"quick {QUICK['advance_ratios'][0]}; the cruise table: {CRUISE[0]} and {CRUISE[1]})")
    args = ap.parse_args(argv)
    for mu in args.advance_ratio or ():
        if not 0.0 <= mu <= MAX_ADVANCE_RATIO:  # before any run (the rotor's own range)
            ap.error(f"--advance-ratio {mu}: an advance ratio in [0, {MAX_ADVANCE_RATIO}]")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    comp = comparison(quick=args.quick, blades=args.blade, advance_ratios=args.advance_ratio)
    (out / "rotor_comparison.json").write_text(json.dumps(comp, indent=1))
    md = ["## Matching", ""] + render_matching(comp) + ["", "## Variance", ""] + render_table(comp) + [""]
    (out / "rotor_comparison.md").write_text("\n".join(md))
    draw(comp, out / "rotor_vs_simulation.png")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
