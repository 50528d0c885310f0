"""``jaxblade variance --method M``: cyclostationary tip variance against azimuth.

Each method has a clean Python API with explicit keywords in its own module, and a
thin adapter ``fn(case: Case, args: argparse.Namespace) -> VarianceResult`` named in
METHODS as "module:function", imported only when asked for.
"""

from __future__ import annotations

import math

from .common import add_blade_options, add_flow_options, add_json_flag, blade_from_args, emit, enable_x64

METHODS = {
    "onera-mc": "jaxblade.mc.driver:variance_from_cli",
    "onera-exact": "jaxblade.periodic.exact:onera_variance_from_cli",
    "classical-exact": "jaxblade.periodic.exact:classical_variance_from_cli",
    "classical-tf": "jaxblade.periodic.timefreq:variance_from_cli",
}


def register(sub) -> None:
    p = sub.add_parser("variance", help="tip flap and twist variance against azimuth")
    p.add_argument("--method", choices=sorted(METHODS), default="onera-exact")
    add_flow_options(p)
    add_blade_options(p)
    p.add_argument("--psd-deg2-hz", type=float, default=0.0027, metavar="L",
                   help="alpha_G one-sided PSD level, deg^2/Hz, flat on the band (default 0.0027)")
    p.add_argument("--band-hz", type=float, nargs=2, default=(0.0, 40.0), metavar=("F0", "F1"),
                   help="alpha_G band, Hz (default 0 40)")
    p.add_argument("--bins", type=int, default=None, help="frequency bins on the band (default 40)")
    p.add_argument("--bin-width-hz", type=float, default=None, help="bin width, Hz (alternative to --bins)")
    p.add_argument("--u-eta-rms-ratio", type=float, default=0.0, metavar="R",
                   help="rms of the longitudinal turbulence u_eta over u0 (paper: 0.02)")
    p.add_argument("--realizations", type=int, default=256, metavar="N", help="Monte Carlo realizations")
    p.add_argument("--seed", type=int, default=0, help="PRNG seed")
    p.add_argument("--dt", type=float, default=1.0 / 800.0, metavar="S", help="time step, s (default 1/800)")
    p.add_argument("--duration", type=float, default=15.0, metavar="S", help="record length, s (default 15)")
    p.add_argument("--azimuth-bins", type=int, default=100, help="azimuth bins per cycle (default 100)")
    p.add_argument("--chunk", type=int, default=None,
                   help="realizations per checkpoint and progress step (rounded up to whole lane batches "
                        "of 128 for u_eta = 0); the result does not depend on it")
    p.add_argument("--single-record", action="store_true",
                   help="onera-mc: the paper's single long record (variance over its cycles)")
    p.add_argument("--discrete", action="store_true",
                   help="onera-exact: the exact variance of the Monte Carlo's discrete-time system at --dt "
                   "(alpha_G sampled, first-order hold) instead of the continuous-time one")
    p.add_argument("--n-elements", type=int, default=4, help="ONERA spanwise elements NN (default 4)")
    p.add_argument("--n-flap", type=int, default=3)
    p.add_argument("--n-torsion", type=int, default=2)
    p.add_argument("--checkpoint", default=None, metavar="FILE", help="onera-mc: checkpoint file")
    p.add_argument("--resume", action="store_true", help="onera-mc: continue from --checkpoint")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_json_flag(p)
    p.set_defaults(func=run)


def case_from_args(args):
    from ..errors import InputError
    from ..params import Case, Gust, Onera, Sizes
    from ..units import deg2_per_hz_to_rad2_per_hz

    f0, f1 = args.band_hz
    if args.bins is not None and args.bin_width_hz is not None:
        raise InputError("--bin-width-hz", args.bin_width_hz, "either --bins or --bin-width-hz, not both")
    if args.bin_width_hz is not None:
        if not (args.bin_width_hz > 0 and math.isfinite(args.bin_width_hz)):
            raise InputError("--bin-width-hz", args.bin_width_hz, "a width > 0 (Hz)")
        n = (f1 - f0) / args.bin_width_hz
        if abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) < 1:
            raise InputError("--bin-width-hz", args.bin_width_hz, f"a width dividing the band {f0}-{f1} Hz")
        n_bins = int(round(n))
    else:
        n_bins = 40 if args.bins is None else args.bins
    sizes = Sizes(n_flap=args.n_flap, n_torsion=args.n_torsion, n_elements=args.n_elements)
    if not (args.psd_deg2_hz >= 0 and math.isfinite(args.psd_deg2_hz)):
        raise InputError("--psd-deg2-hz", args.psd_deg2_hz, "a PSD level >= 0 (deg^2/Hz)")
    gust = Gust(alpha_psd=deg2_per_hz_to_rad2_per_hz(args.psd_deg2_hz), u_eta_rms_ratio=args.u_eta_rms_ratio,
                f_lo_hz=f0, f_hi_hz=f1, n_bins=n_bins)
    from .common import flow_from_args

    return Case(blade=blade_from_args(args, sizes), flow=flow_from_args(args), onera=Onera(lam=args.lam),
                gust=gust, sizes=sizes)


def run(args) -> int:
    enable_x64()
    import importlib

    import numpy as np

    from . import checks as validate

    validate.variance_args(args)  # every option, before any model is built
    case = case_from_args(args)
    validate.case_args(case, args)  # --dt against the band's and the model's Nyquist limits
    mod, fn = METHODS[args.method].split(":")
    result = getattr(importlib.import_module(mod), fn)(case, args)
    payload = result.to_json()
    sw = np.asarray(payload["sigma_w_tip_in"])
    lines = [f"method {args.method}: peak sigma_w = {payload['peak_sigma_w_in']:.4f} in at psi = "
             f"{payload['peak_psi_over_pi']:.2f} pi; peak sigma_phi = {payload['peak_sigma_phi_deg']:.4f} deg",
             f"  cycle-mean sigma_w = {np.sqrt(np.mean(sw**2)):.4f} in"]
    return emit(args, payload, "\n".join(lines))
