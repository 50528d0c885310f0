"""``jaxblade fit-onera``: identify ONERA's lambda_l (and a0_l, s_l, delta_l) by
gradient descent through the model (optax L-BFGS; see jaxblade.analysis.identify)."""

from __future__ import annotations

import math

from ..errors import InputError
from ..lazy import deferred
from ..report.io import atomic_savefig
from .common import add_apparent_mass_option, add_json_flag, emit
from .progress import add_progress_flag, progress_bar

# imported on first use: the parser (--help, argument errors) needs no JAX
api = deferred("jaxblade.api")
identify = deferred("jaxblade.analysis.identify")
params = deferred("jaxblade.params")

#: --fit names -> Onera field names, and the JSON's names of those
CLI_NAMES = {"lambda": "lam", "a0": "a0", "s": "s", "delta": "delta"}
_OUT = {"lam": "lambda_l", "a0": "a0_l_per_rad", "s": "s_l", "delta": "delta_l"}


def _floats(s):
    return [float(x) for x in s.split(",") if x.strip()]


def register(sub) -> None:
    p = sub.add_parser("fit-onera", help="fit the ONERA coefficients to classical lift, Wagner, Kussner "
                       "or Theodorsen")
    p.add_argument("--target", choices=["lift", "wagner", "kussner", "theodorsen"], default="lift",
                   help="what to fit (default lift: the classical L/L0 cycles)")
    p.add_argument("--fit", default="lambda", metavar="NAMES",
                   help="comma-separated among lambda,a0,s,delta (those that enter the target; default lambda)")
    p.add_argument("--u0", type=float, default=20.0, metavar="M_S", help="lift target: mean speed, m/s (default 20)")
    p.add_argument("--mu", default="0.1", metavar="MU[,MU...]", help="lift target: pulsation amplitudes (default 0.1)")
    p.add_argument("--k-omega", default=None, metavar="K[,K...]",
                   help="lift target: reduced frequencies (default 12 points on [0.02, 1.5], Figs. 4-5)")
    p.add_argument("--normalize", choices=["own", "paper"], default=None,
                   help="lift target: divide each model by its own steady lift, or both by the paper's L0 "
                   "(default paper if a0 is fitted, else own)")
    p.add_argument("--k-band", default="0.02,1.5", metavar="LO,HI", help="theodorsen target: band of k")
    p.add_argument("--tau-max", type=float, default=40.0, help="wagner/kussner targets: tau range (default 40)")
    p.add_argument("--lambda", dest="lam", type=float, default=0.15, metavar="LAM",
                   help="starting lambda_l (default 0.15); the other starts are the NACA 0012 values")
    add_apparent_mass_option(p)
    p.add_argument("--max-iter", type=int, default=200, help="L-BFGS iterations at most (default 200)")
    p.add_argument("--plot", default=None, metavar="FILE", help="write a PNG of the fit")
    add_json_flag(p)
    add_progress_flag(p)
    p.set_defaults(func=run)


def run(args) -> int:
    names = []
    for raw in args.fit.split(","):
        n = raw.strip()
        if n not in CLI_NAMES:
            raise InputError("--fit", args.fit, "comma-separated names among lambda, a0, s, delta")
        names.append(CLI_NAMES[n])
    try:
        mu = _floats(args.mu)
        k_omega = _floats(args.k_omega) if args.k_omega else None
        k_band = _floats(args.k_band)
    except ValueError:
        raise InputError("--mu/--k-omega/--k-band", f"{args.mu} / {args.k_omega} / {args.k_band}",
                         "comma-separated numbers") from None
    if len(k_band) != 2:
        raise InputError("--k-band", args.k_band, "two numbers LO,HI")
    start = params.Onera(lam=args.lam, apparent_mass_at=args.apparent_mass_at)
    with progress_bar(args, f"fit-onera {args.target}", args.max_iter) as progress:
        res = api.fit_onera(args.target, fit=tuple(names), start=start, max_iter=args.max_iter, u0=args.u0, mu=mu,
                            k_omega=k_omega, normalize=args.normalize, tau_max=args.tau_max, k_band=tuple(k_band),
                            progress=progress)
    payload = {"target": args.target, "fit": [_OUT[n] for n in names]}
    payload.update({_OUT[n]: v for n, v in res.values.items()})
    payload.update({
        "loss": res.loss, "loss_start": res.loss_start, "iterations": res.iterations,
        "converged": res.converged, "grad_norm": res.grad_norm, "history": res.history.tolist(),
        "paper_lambda_l": list(identify.PAPER_LAMBDAS), "start": {_OUT[n]: float(getattr(start, n)) for n in names},
        "optimizer": "optax.lbfgs (zoom line search)",
    })
    if args.target == "lift":
        payload["normalize"] = res.info["normalize"]
    if args.plot:
        from ..plots.identify import plot_fit

        atomic_savefig(plot_fit(res), args.plot, dpi=120)
        payload["plot"] = args.plot
    vals = ", ".join(f"{_OUT[n]} = {v:.6g}" for n, v in res.values.items())
    text = (f"fit-onera --target {args.target}: {vals}  (paper: lambda_l = 0.15, 0.3)\n"
            f"  loss {res.loss:.6g} (start {res.loss_start:.6g}) after {res.iterations} iterations, "
            f"{'converged' if res.converged else 'NOT converged (max-iter reached)'}")
    if not math.isfinite(res.loss):  # pragma: no cover - fit_onera raises first
        raise InputError("loss", res.loss, "a finite loss")
    return emit(args, payload, text, case=dict(onera=start))
