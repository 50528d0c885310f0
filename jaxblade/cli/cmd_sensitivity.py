"""``jaxblade sensitivity``: gradients and elasticities of the exact tip variances
(peak and cycle mean) w.r.t. every physical parameter (:func:`jaxblade.sensitivity`)."""

from __future__ import annotations

from ..lazy import deferred
from ..units import DEG, INCH, deg2_per_hz_to_rad2_per_hz
from .common import (add_blade_options, add_flow_options, add_json_flag, add_units_option, case_from_args, emit,
                     text_quantity, text_units)
from .options import check_case
from .progress import add_progress_flag, progress_bar

# imported on first use: the parser (--help, argument errors) needs no JAX
api = deferred("jaxblade.api")
checks = deferred("jaxblade.checks")


def register(sub) -> None:
    p = sub.add_parser("sensitivity", help="d sigma^2 / d p and d ln sigma^2 / d ln p of the exact tip variances")
    p.add_argument("--method", choices=["onera-exact", "classical-exact"], default="onera-exact",
                   help="the exact variance differentiated: onera-exact or classical-exact (default onera-exact)")
    add_flow_options(p)
    add_blade_options(p)
    p.add_argument("--psd-deg2-hz", type=float, default=0.0027, metavar="L",
                   help="alpha_G one-sided PSD level, deg^2/Hz (default 0.0027)")
    p.add_argument("--bins", type=int, default=40, help="gust bins on 0-40 Hz (default 40)")
    p.add_argument("--azimuth-bins", type=int, default=100, help="azimuth points per cycle (default 100)")
    p.add_argument("--top", type=int, default=10, help="elasticities listed in the text output (default 10)")
    add_json_flag(p)
    add_progress_flag(p)
    add_units_option(p)
    p.set_defaults(func=run)


#: the summaries of jaxblade.sensitivity -> their JSON keys (SI), and the scale to the paper's units
SUMMARY_KEYS = {"peak_var_w": "peak_var_w_tip_m2", "mean_var_w": "mean_var_w_tip_m2",
                "peak_var_phi": "peak_var_phi_tip_rad2", "mean_var_phi": "mean_var_phi_tip_rad2"}
SUMMARY_PAPER_SCALE = {"peak_var_w": INCH**2, "mean_var_w": INCH**2, "peak_var_phi": DEG**2, "mean_var_phi": DEG**2}


def run(args) -> int:
    checks.number("--psd-deg2-hz", args.psd_deg2_hz, lo=0.0, lo_open=True,
                  allowed="a PSD level > 0 (deg^2/Hz; elasticities divide by it)")
    case = case_from_args(args, alpha_psd=deg2_per_hz_to_rad2_per_hz(args.psd_deg2_hz), n_bins=args.bins)
    check_case(args, case, getattr(args, "_given", ()))  # the flow options a rotor replaces
    with progress_bar(args, f"sensitivity {args.method}", 2) as progress:
        s = api.sensitivity(case, args.method, n_azimuth=args.azimuth_bins, progress=progress)
    payload = dict(method=args.method)
    for k, v in s["values"].items():  # SI, and the paper's units beside
        payload[SUMMARY_KEYS[k]] = v
        payload[SUMMARY_KEYS[k].replace("_m2", "_in2").replace("_rad2", "_deg2")] = v / SUMMARY_PAPER_SCALE[k]
    payload["derivatives"] = {SUMMARY_KEYS[k]: d for k, d in s["derivatives"].items()}
    payload["elasticities"] = {SUMMARY_KEYS[k]: d for k, d in s["elasticities"].items()}
    payload["notes"] = ("derivatives: d summary / d parameter, in the summary's SI unit per the parameter's SI "
                        "unit (the parameter 'flow.u0' is case.flow.u0_m_s, SI); peak: derivative at the arg-max "
                        "azimuth (envelope theorem); elasticity = (p / sigma^2) d sigma^2 / dp, zero for a "
                        "parameter at 0")
    el = s["elasticities"]["peak_var_w"]
    top = sorted(el.items(), key=lambda kv: -abs(kv[1]))[: args.top]
    var_w, unit = text_quantity(payload, "peak_var_w_tip_m2", text_units(args))
    lines = [f"{args.method}: peak var_w = {var_w:.6g} {unit}; largest elasticities d ln(peak var_w) / d ln p:"]
    lines += [f"  {k:<22s} {v:+.4f}" for k, v in top]
    return emit(args, payload, "\n".join(lines), case=case)
