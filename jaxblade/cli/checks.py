"""Checks of the ``jaxblade variance`` options (CLI names, paper units), before any
model is built or compiled; each raises InputError naming the option."""

from __future__ import annotations

import math
import os

from ..aero.rotor import MAX_ADVANCE_RATIO
from ..checks import output_path, bins_on_band, checkpoint_file, duration, integer, mode_counts, number, seed, time_step
from ..errors import InputError
from ..integrate.timegrid import case_time_grid
from ..limits import MAX_PSD, MAX_SIGMA, blame, check_resources, gust_records_estimate, monte_carlo_estimate
from ..mc.kernel import LANES
from ..mc.checkpoint import read_state
from ..params import Gust
from .common import BIN_FLAGS

#: Methods of ``jaxblade variance`` that integrate in time with --dt and --duration.
TIME_DOMAIN_METHODS = ("onera-mc", "onera-superposed")
#: Methods that need periodic coefficients (u_eta = 0), and what to use instead.
PERIODIC_METHODS = {"classical-exact": "classical-tf", "onera-exact": "onera-mc", "onera-superposed": "onera-mc"}


def variance_args(args) -> None:
    """Every option of ``jaxblade variance`` (cli/cmd_variance.py), in the CLI's names
    and paper units, checked before any model is built or compiled. The time-step and
    duration checks against the model need the blade and run only for the
    time-domain methods (after the cheap checks have passed; see :func:`case_args`)."""
    g = lambda k, d=None: getattr(args, k, d)  # noqa: E731
    number("--u0", g("u0"), lo=0.0, lo_open=True, allowed="a finite speed > 0 (m/s)")
    number("--mu", g("mu"), lo=0.0, hi=1.0, hi_open=True, allowed="a number in [0, 1) (no reversed flow)")
    number("--omega-hz", g("omega_hz"), lo=0.0, lo_open=True, allowed="a finite frequency > 0 (Hz)")
    if g("advance_ratio") is not None:
        number("--advance-ratio", g("advance_ratio"), lo=0.0, hi=MAX_ADVANCE_RATIO,
               allowed=f"an advance ratio in [0, {MAX_ADVANCE_RATIO}] (the rotor model's range)")
    number("--theta0-deg", g("theta0_deg"), lo=-45.0, hi=45.0,
           allowed="an angle in [-45, 45] deg (linear aerodynamics)")
    number("--lambda", g("lam"), lo=0.0, lo_open=True, allowed="a finite ONERA lag coefficient > 0")
    number("--psd-deg2-hz", g("psd_deg2_hz"), lo=0.0, allowed="a finite PSD level >= 0 (deg^2/Hz)")
    if g("spectrum", "flat") in ("dryden", "von-karman"):
        number("--sigma", g("sigma"), lo=0.0, lo_open=True, allowed="a finite gust intensity > 0 (m/s)")
        number("--length-scale", g("length_scale"), lo=0.0, lo_open=True, allowed="a finite length scale > 0 (m)")
    f0, f1 = g("band_hz", (0.0, 40.0))
    bins_on_band(f0, f1, g("bins"), g("bin_width_hz"), names=BIN_FLAGS)
    number("--u-eta-rms-ratio", g("u_eta_rms_ratio", 0.0), lo=0.0, hi=0.5, allowed="a ratio in [0, 0.5]")
    mode_counts(g("n_flap", 3), g("n_torsion", 2), g("n_elements", 4), prefix="--")
    integer("--azimuth-bins", g("azimuth_bins", 100), lo=4, hi=100_000)
    seed(g("seed", 0), "--seed")
    method = g("method")
    integer("--realizations", g("realizations", 1), lo=1, hi=10_000_000)
    if g("chunk") is not None:
        integer("--chunk", g("chunk"), lo=1, hi=10_000_000)
    number("--dt", g("dt", 1.0 / 800.0), lo=0.0, lo_open=True, allowed="a finite time step > 0 (s)")
    d = number("--duration", g("duration", 15.0), lo=0.0, lo_open=True, allowed="a finite duration > 0 (s)")
    if method in TIME_DOMAIN_METHODS:
        duration(d, dt=g("dt", 1.0 / 800.0), period_s=1.0 / g("omega_hz"), name="--duration")
        # the band's Nyquist limit now (cheap); the model's in case_args, once the blade is built
        u_eta_on = (g("u_eta_rms_ratio", 0.0) or 0.0) > 0
        f_band = max(f1, Gust.u_eta_band_hz) if u_eta_on else f1
        time_step(g("dt", 1.0 / 800.0), f_band_hi_hz=f_band, name="--dt",
                  band_name="the u_eta components" if u_eta_on and f_band > f1 else "the alpha_G band")
    if g("resume", False) and not g("checkpoint"):
        raise InputError("--resume", True, "--resume together with --checkpoint FILE (the run to continue)")
    if g("checkpoint"):
        checkpoint_file(g("checkpoint"), resume=g("resume", False), name="--checkpoint")
    if g("pair_tol") is not None:
        number("--pair-tol", g("pair_tol"), lo=0.0, hi=0.5, allowed="a fraction in [0, 0.5] of the field's variance")
        if method not in ("classical-exact", "classical-tf"):
            raise InputError("--pair-tol", g("pair_tol"), "only with --method classical-exact or classical-tf")
    if g("single_record", False) and method != "onera-mc":
        raise InputError("--single-record", True, "only with --method onera-mc")
    if g("checkpoint") and method != "onera-mc":
        raise InputError("--checkpoint", g("checkpoint"), "only with --method onera-mc")
    if g("chunk") is not None and method != "onera-mc":
        raise InputError("--chunk", g("chunk"), "only with --method onera-mc")
    if g("discrete", False) and method != "onera-exact":
        raise InputError("--discrete", True, "only with --method onera-exact")
    if g("u_eta_rms_ratio", 0.0) > 0 and method in PERIODIC_METHODS:
        raise InputError("--u-eta-rms-ratio", g("u_eta_rms_ratio"),
                         f"0 with --method {method} (random coefficients are not periodic; use "
                         f"{PERIODIC_METHODS[method]})")


def case_args(case, args) -> None:
    """The checks of ``jaxblade variance`` that need the built case: --dt against the
    gust band's and the model's Nyquist limits for the time-domain methods."""
    if getattr(args, "method", None) in TIME_DOMAIN_METHODS:
        case_time_grid(case, args.dt, args.duration, names=("--dt", "--duration"))


# ------------------------------------------------------------ every command, before it runs

#: The figure formats written (matplotlib's, by the file's extension).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
#: Output paths of each command: (attribute, option, kind, extensions or None). Every
#: option that writes a file is here (tests/test_fuzz.py holds every parser to it).
OUTPUTS = {"paper": [("out", "--out", "dir", None)], "run": [("out", "--out", "dir", None)],
           "gust": [("out", "--out", "file", (".csv",))], "fit-onera": [("plot", "--plot", "file", FIGURE_SUFFIXES)],
           "fan": [("out", "--out", "file", FIGURE_SUFFIXES)],
           "flutter": [("csv", "--csv", "file", (".csv",)), ("plot", "--plot", "file", FIGURE_SUFFIXES)],
           "stall": [("csv", "--csv", "file", (".csv",)), ("plot", "--plot", "file", FIGURE_SUFFIXES)],
           "stall-flutter": [("csv", "--csv", "file", (".csv",)), ("plot", "--plot", "file", FIGURE_SUFFIXES)],
           "variance": [("csv", "--csv", "file", (".csv",)), ("checkpoint", "--checkpoint", "file", None),
                        ("distribution_csv", "--distribution-csv", "file", (".csv",)),
                        ("plot_distribution", "--plot-distribution", "file", FIGURE_SUFFIXES),
                        ("plot_crossings", "--plot-crossings", "file", FIGURE_SUFFIXES)]}


def _finite_pos(*vals) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0
               for v in vals)


def preflight(args) -> None:
    """The checks every command gets before it computes (cli/main.py): its output paths
    (:func:`jaxblade.checks.output_path`), the --checkpoint file (not overwritten unless
    it is a checkpoint or --overwrite is given) and the resource estimate of the sizes
    it was given (:mod:`jaxblade.limits`). Options that are not finite numbers are left
    to the command's own checks."""
    cmd = getattr(args, "command", None)
    for attr, opt, kind, suffixes in OUTPUTS.get(cmd, []):
        if getattr(args, attr, None) is not None:
            output_path(getattr(args, attr), name=opt, kind=kind, suffixes=suffixes)
    if cmd == "variance" and getattr(args, "checkpoint", None):
        path = args.checkpoint
        if os.path.exists(path) and not args.resume and not getattr(args, "overwrite", False):
            try:
                read_state(path)
            except InputError:
                raise InputError("--checkpoint", path, "a new file or a checkpoint of onera-mc (this existing file "
                                 "is not one: --overwrite replaces it)") from None
    for attr, opt, top in (("sigma", "--sigma", MAX_SIGMA), ("level", "--level", MAX_PSD),
                           ("psd_deg2_hz", "--psd-deg2-hz", MAX_PSD)):
        v = getattr(args, attr, None)
        if isinstance(v, float) and math.isfinite(v) and abs(v) > top:
            raise InputError(opt, v, f"a value of magnitude <= {top:g} (the records' powers and the variances "
                             "must stay finite in float64; jaxblade.limits)")
    if cmd == "gust":
        _gust_sizes(args)
    if cmd == "variance" and args.method in TIME_DOMAIN_METHODS:
        _mc_sizes(args)


def _gust_sizes(args):
    R, d, dt = args.realizations, args.duration, args.dt
    if not _finite_pos(R, d, dt):
        return
    f0, f1 = args.band_hz if _finite_pos(*[abs(x) + 1 for x in args.band_hz]) else (0.0, 40.0)
    bins = args.bins if isinstance(args.bins, int) and args.bins > 0 else max(1, round(abs(f1 - f0)))
    sizes = {"--realizations": (R, R / 1), "--duration": (d, d / 15), "--dt": (dt, (1 / 800) / dt),
             "--bins": (args.bins, bins / 40)}
    check_resources(*blame(sizes), **gust_records_estimate(R, d / dt, bins))


def _mc_sizes(args):
    R, d, dt = args.realizations, args.duration, args.dt
    if not _finite_pos(R, d, dt) or not all(isinstance(x, int) and x > 0 for x in
                                             (args.n_flap, args.n_torsion, args.n_elements)):
        return
    n = 2 * (args.n_flap + args.n_torsion) + args.n_elements
    runs = 1 if getattr(args, "single_record", False) else R  # the single record: realization 0 only
    sizes = {"--realizations": (R, runs / 256), "--duration": (d, d / 15), "--dt": (dt, (1 / 800) / dt),
             "--n-elements": (args.n_elements, args.n_elements / 4), "--n-flap": (args.n_flap, args.n_flap / 3),
             "--n-torsion": (args.n_torsion, args.n_torsion / 2)}
    check_resources(*blame(sizes), **monte_carlo_estimate(runs, d / dt, n, LANES))
