"""``jaxblade lift``: L/L0 over one settled cycle of the pulsating stream, w = phi = 0
(the paper's Figs. 2-3; docs/model.md section 7)."""

from __future__ import annotations

import math

from ..errors import InputError
from ..lazy import deferred
from .common import add_case_option, add_flow_options, add_json_flag, case_from_args, emit, given

# imported on first use: the parser (--help, argument errors) needs no JAX
api = deferred("jaxblade.api")
checks = deferred("jaxblade.checks")
np = deferred("numpy")
params = deferred("jaxblade.params")

#: The ONERA transient must have fallen below this (relative to L0) over the last cycle.
SETTLE_TOL = 1e-10
MAX_CYCLES = 20000


def register(sub) -> None:
    p = sub.add_parser("lift", help="lift ratio L/L0 over a settled cycle (classical or ONERA)")
    p.add_argument("--model", choices=["classical", "onera"], default="onera",
                   help="aerodynamic model (default onera)")
    add_flow_options(p, u0=20.0, mu=0.1, omega_hz=5.0, theta0_deg=3.0)
    p.add_argument("--k-omega", type=float, default=None, metavar="K",
                   help="reduced pulsation frequency k_Omega = Omega b/u0; overrides --omega-hz")
    p.add_argument("--n-steps", type=int, default=256,
                   help="samples (RK4 steps) per cycle (default 256; raised for ONERA where the lag "
                   "is fast against the cycle, see analysis.lift.required_steps)")
    add_case_option(p)
    add_json_flag(p)
    p.set_defaults(func=run)


def run(args) -> int:
    # the CLI's own names first; the rest is checked by jaxblade.lift
    if args.k_omega is not None:
        checks.number("--k-omega", args.k_omega, lo=0.0, lo_open=True, allowed="a finite reduced frequency > 0")
    if args.theta0_deg == 0:
        raise InputError("--theta0-deg", args.theta0_deg, "a nonzero pitch (L0 = rho b a0 theta0 u0^2)")
    checks.integer("--n-steps", args.n_steps, lo=8, hi=100_000)
    section, rotor_flow = {}, False
    if args.case:  # the file's flow, ONERA coefficients, semichord and air, the options given over them
        c = case_from_args(args)
        if c.rotor is not None:  # a rotor: its reference station's stream (aero.rotor.rotor_flow)
            from ..systems.build import rotor_case

            for dest in ("u0", "mu", "omega_hz", "k_omega"):
                if given(args, dest) and getattr(args, "_given", None) is not None:
                    raise InputError(f"--{dest.replace('_', '-')}", getattr(args, dest), "not given with a rotor "
                                     "case (its stream is its rotation's, at the reference station)")
            c = rotor_case(c)
            rotor_flow = True
        theta_given = given(args, "theta0_deg") and getattr(args, "_given", None) is not None
        args.u0, args.mu, args.lam = float(c.flow.u0), float(c.flow.mu), float(c.onera.lam)
        if not (rotor_flow and theta_given):
            args.theta0_deg = math.degrees(float(c.flow.theta0))
        if not given(args, "omega_hz") and args.k_omega is None:
            args.omega_hz = float(c.flow.omega) / (2 * math.pi)
        if np.ndim(c.blade.b) != 0:  # a table of b: lift is one section's
            raise InputError("blade.stations.semichord_m", np.asarray(c.blade.b).tolist(),
                             "one semichord (a number, blade.semichord_m): `jaxblade lift` computes one section",
                             args.case)
        section = dict(b=float(c.blade.b), rho=float(c.flow.rho))
        onera = c.onera
        if args.theta0_deg == 0:
            raise InputError("rotor.collective_deg" if rotor_flow else "flow.theta0_deg", 0.0,
                             f"a nonzero pitch in {args.case} or --theta0-deg (L0 = rho b a0 theta0 u0^2)")
    else:
        onera = params.Onera(lam=args.lam, apparent_mass_at=args.apparent_mass_at)
    r = api.lift(model=args.model, onera=onera, u0=args.u0, mu=args.mu,
                 omega=None if args.k_omega is not None else 2 * math.pi * args.omega_hz, k_omega=args.k_omega,
                 theta0=math.radians(args.theta0_deg), n_steps=args.n_steps, settle_tol=SETTLE_TOL,
                 max_cycles=MAX_CYCLES, **section)
    stats = r.stats
    payload = {
        "model": args.model, "omega_hz": r.omega / (2 * math.pi), "k_omega": r.k_omega,
        "t_s": r.t.tolist(), "psi_over_pi": (2.0 * r.t * r.omega / (2 * math.pi)).tolist(),
        "lift_ratio": r.ratio.tolist(),
        **stats,
        "rms_definition": "root mean square of L/L0 - mean over one cycle (its standard deviation); "
                          "rms_total = sqrt(mean((L/L0)^2))",
    }
    if r.settle is not None:
        payload["settle"] = r.settle
    if rotor_flow:
        payload["flow_of"] = ("the rotor's reference station r_ref = 0.75 R_tip: u0 = Omega_R r_ref, mu = mu_R R_tip / "
                              "r_ref, Omega = Omega_R, theta0 = the collective")
    lines = [f"{args.model}: u0 = {args.u0:g} m/s, Omega = {payload['omega_hz']:.4g} Hz, k_Omega = {r.k_omega:.4g}, "
             f"mu = {args.mu:g}, theta0 = {args.theta0_deg:g} deg"
             + (f", lambda = {args.lam:g}" if args.model == "onera" else ""),
             f"  L/L0: mean {stats['mean']:.6f}  rms {stats['rms']:.6f}  amplitude {stats['amplitude']:.6f}"
             f"  (rms_total {stats['rms_total']:.6f})"]
    if rotor_flow:
        lines.append("  (the rotor's reference station, 0.75 R_tip: its mean speed, pulsation and collective)")
    if r.settle is not None:
        lines.append(f"  settled after {r.settle['cycles']} cycles (cycle change {r.settle['cycle_change']:.2e})")
    flow = params.Flow(u0=args.u0, mu=args.mu, omega=r.omega, theta0=math.radians(args.theta0_deg))
    return emit(args, payload, "\n".join(lines), case=dict(flow=flow, onera=onera))
