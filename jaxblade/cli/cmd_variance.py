"""``jaxblade variance --method M``: cyclostationary tip variance against azimuth, by
:func:`jaxblade.variance` (every method of ``jaxblade.api.METHODS``).

The gust is any one-sided spectrum of alpha_G (``--spectrum``, the options of
``jaxblade gust``: cli/common.py ``add_spectrum_options``); where the bins do not
resolve it, stderr says so (``info.gust_spectrum`` of the result).

The options are checked first, in the CLI's names and paper units (cli/checks.py),
then the Case and the method's options are built and handed to the API.
"""

from __future__ import annotations

import argparse

import math
import os
import sys

from ..choices import DEFAULT_TIMEOUT_S, ENV, METHOD_NAMES
from ..errors import InputError
from ..lazy import deferred
from ..report.io import atomic_savefig, atomic_write_csv
from ..units import deg2_per_hz_to_rad2_per_hz
from .cmd_stall import add_stall_model_options, describe_stall, stall_from_args
from .common import (BIN_FLAGS, add_blade_options, add_flow_options, add_gust_force_option, add_json_flag,
                     add_psd_convention_option, add_spectrum_options, add_units_option, case_from_args, emit,
                     bins_type, text_quantity, text_units, check_resolved, read_case_file)
from .options import check_case
from .progress import Progress

# imported on first use: the parser (--help, argument errors) needs no JAX
build = deferred("jaxblade.systems.build")
api = deferred("jaxblade.api")
casefile = deferred("jaxblade.casefile")
checks = deferred("jaxblade.cli.checks")
discretize = deferred("jaxblade.integrate.discretize")
input_checks = deferred("jaxblade.checks")
np = deferred("numpy")
processes = deferred("jaxblade.mc.processes")
spectra = deferred("jaxblade.turbulence.spectra")
distribution = deferred("jaxblade.analysis.distribution")
dist_plots = deferred("jaxblade.plots.distribution")

#: --bins when neither --bins nor --bin-width-hz is given
DEFAULT_BINS = 40
DEFAULT_AZIMUTH_BINS = 100
def register(sub) -> None:
    p = sub.add_parser("variance", help="tip flap and twist variance against azimuth")
    p.add_argument("--method", choices=sorted(METHOD_NAMES), default="onera-exact",
                   help="classical-tf (the paper's time-frequency method), classical-exact / onera-exact (the exact "
                   "periodic steady state), onera-mc (direct time-domain Monte Carlo), onera-superposed (the same "
                   "Monte Carlo by superposition); default onera-exact")
    add_flow_options(p)
    add_blade_options(p)
    add_spectrum_options(p, spectrum_help="one-sided spectrum of alpha_G = w_G/u0: flat (the paper's, "
                         "--psd-deg2-hz), dryden / von-karman (the transverse form of a gust w_G: --sigma, "
                         "--length-scale; frozen at the airspeed --u0) or table (--table FILE of w_G) (default flat)",
                         table_help="table: file of rows 'f_hz G', G the one-sided PSD of the gust velocity w_G, "
                         "(m/s)^2/Hz (alpha_G's is G/u0^2)")
    p.add_argument("--psd-deg2-hz", type=float, default=0.0027, metavar="L",
                   help="flat: alpha_G PSD level, flat on the band, read in --psd-convention (default 0.0027)")
    add_psd_convention_option(p)
    add_gust_force_option(p)
    p.add_argument("--bins", type=bins_type, default=None,
                   help=f"frequency bins on the band (default {DEFAULT_BINS}), or auto: non-uniform bins, denser "
                   "where a dryden / von-karman / table spectrum bends, that capture its variance on the band to 1 "
                   "percent (flat: the default bins)")
    p.add_argument("--bin-width-hz", type=float, default=None, help="bin width, Hz (alternative to --bins)")
    p.add_argument("--u-eta-rms-ratio", type=float, default=0.0, metavar="R",
                   help="rms of the longitudinal turbulence u_eta over u0 (paper: 0.02)")
    p.add_argument("--realizations", type=int, default=256, metavar="N",
                   help="Monte Carlo realizations (default 256; classical-tf with u_eta: realizations of u_eta, "
                   "2 to 64)")
    p.add_argument("--seed", type=int, default=0, help="PRNG seed, an integer in [0, 2^31 - 1] (default 0)")
    p.add_argument("--dt", type=float, default=1.0 / 800.0, metavar="S", help="time step, s (default 1/800)")
    p.add_argument("--duration", type=float, default=15.0, metavar="S", help="record length, s (default 15)")
    p.add_argument("--advance-ratio", type=float, default=None, metavar="MU_R",
                   help="a --case file's [rotor] advance ratio mu_R (forward speed over tip speed), in [0, 0.5], "
                   "in place of the file's (e.g. 0.3 or 0.4, cruise)")
    p.add_argument("--azimuth-bins", type=int, default=DEFAULT_AZIMUTH_BINS,
                   help="azimuth bins per cycle (default 100; onera-exact --discrete: a divisor of the T/dt steps "
                   "of a cycle, or every step where 100 is not one)")
    p.add_argument("--chunk", type=int, default=None,
                   help="onera-mc: realizations per checkpoint and progress step (rounded up to whole lane "
                        "batches of 128 for u_eta = 0); the result does not depend on it")
    p.add_argument("--pair-tol", type=float, default=None, metavar="F",
                   help="classical-exact / classical-tf in a rotationally sampled field ([rotor] turbulence = "
                   "\"rotational\"): drop the (component, harmonic) pairs whose input variance is below this "
                   "fraction of the field's at every station (default 1e-4; larger: fewer pairs, a coarser and "
                   "faster run; the dropped variance is reported)")
    p.add_argument("--single-record", action="store_true",
                   help="onera-mc: the paper's single long record (variance over its cycles)")
    p.add_argument("--discrete", action="store_true",
                   help="onera-exact: the exact variance of the Monte Carlo's discrete-time system at --dt "
                   "(alpha_G sampled, first-order hold) instead of the continuous-time one")
    p.add_argument("--n-elements", type=int, default=4, help="ONERA spanwise elements NN (default 4)")
    p.add_argument("--n-flap", type=int, default=3, help="flap modes (default 3)")
    p.add_argument("--n-torsion", type=int, default=2, help="torsion modes (default 2)")
    p.add_argument("--checkpoint", default=None, metavar="FILE", help="onera-mc: checkpoint file")
    p.add_argument("--resume", action="store_true", help="onera-mc: continue from --checkpoint")
    p.add_argument("--overwrite", action="store_true", help="onera-mc: let --checkpoint replace a file that is not one")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_units_option(p)
    p.add_argument("--target-stderr", type=float, default=None, metavar="REL",
                   help="onera-mc: stop at the first lane batch after which the peak flap variance's relative "
                   "standard error is at most REL (e.g. 0.02), or at --realizations; the result says which")
    g = p.add_argument_group("onera-mc across processes (jax.distributed; docs/cluster.md)")
    g.add_argument("--coordinator", default=None, metavar="HOST:PORT",
                   help=f"address of process 0, which all processes meet (also {ENV['coordinator']}; default: "
                   "one process, or JAX's cluster detection, e.g. SLURM)")
    g.add_argument("--num-processes", type=int, default=None, metavar="N",
                   help=f"processes of the run (also {ENV['num_processes']})")
    g.add_argument("--process-id", type=int, default=None, metavar="I",
                   help=f"this process, 0..N-1; process 0 prints the result and writes the files (also "
                   f"{ENV['process_id']})")
    g.add_argument("--connect-timeout", type=float, default=None, metavar="S",
                   help=f"seconds for all processes to join before exit 2 (also {ENV['timeout_s']}; default "
                   f"{DEFAULT_TIMEOUT_S:g})")
    g = p.add_argument_group("onera-mc through stall (the nonlinear ONERA model; docs/model.md section 6.2)")
    g.add_argument("--stall", action="store_true",
                   help="onera-mc: the blade through stall, its static lift curve and coefficients from the options "
                   "below (over a case file's [onera] model); needs --dt with h_tau = dt U_max / b <= 0.25 "
                   "(e.g. 1/3200 s for the paper's blade)")
    add_stall_model_options(g, table="--stall-table")
    p.add_argument("--csv", default=None, metavar="FILE",
                   help="also write the psi grid and every curve (one column each, units in the header) to "
                   "this CSV, atomically")
    g = p.add_argument_group("onera-mc: the tip responses' distribution (what a linear method cannot give)")
    g.add_argument("--distribution", action="store_true",
                   help="onera-mc (with or without --stall): also run the RK4 records of the same realizations "
                   "(--realizations, --seed, --dt, --duration; the default Floquet transient dropped) and report the "
                   "tip flap and twist's density, skewness and kurtosis with standard errors, level-crossing rates "
                   "beside Rice's formula and the peak distribution (the JSON's distribution)")
    g.add_argument("--distribution-csv", default=None, metavar="FILE.csv",
                   help="onera-mc: write the distribution (implies --distribution): one row per output, quantity and "
                   "abscissa in standard deviations, with its standard error and the Gaussian reference")
    g.add_argument("--plot-distribution", default=None, metavar="FILE.png",
                   help="onera-mc: draw the tip responses' density beside the Gaussian (implies --distribution)")
    g.add_argument("--plot-crossings", default=None, metavar="FILE.png",
                   help="onera-mc: draw the level-crossing rates against the level beside Rice's "
                   "nu0 exp(-a^2/2), and the peak density beside Rice's (implies --distribution)")
    add_json_flag(p)
    p.set_defaults(func=run)


def join(args):
    """The ``mc.processes.Group`` of a run across processes (None: one process), joined
    before anything starts JAX's backends; InputError for the options with another
    method than onera-mc."""
    given = [o for o, v in (("--coordinator", args.coordinator), ("--num-processes", args.num_processes),
                            ("--process-id", args.process_id), ("--connect-timeout", args.connect_timeout))
             if v is not None]
    if args.method != "onera-mc":
        if given:
            raise InputError(given[0], getattr(args, given[0][2:].replace("-", "_")), "only with --method onera-mc")
        return None
    return processes.connect(args.coordinator, args.num_processes, args.process_id, args.connect_timeout)


def variance_case(args):
    """The Case of the ``jaxblade variance`` options (checked already)."""
    f0, f1 = args.band_hz
    n_bins = DEFAULT_BINS
    if args.bins is not None or args.bin_width_hz is not None:
        n_bins = input_checks.bins_on_band(f0, f1, args.bins, args.bin_width_hz, names=BIN_FLAGS)
    return case_from_args(args, **gust_fields(args, f0, f1, n_bins), u_eta_rms_ratio=args.u_eta_rms_ratio,
                          n_flap=args.n_flap, n_torsion=args.n_torsion, n_elements=args.n_elements)


def _resolution(args, case):
    """``spectra.alpha_resolution`` of the case's gust bins, with ``bins_needed`` where
    they do not resolve a spectrum of the options (Dryden / von Karman at u0, a table)."""
    res = spectra.alpha_resolution(case.gust)
    spectrum = case.gust.alpha_spectrum
    if res is None or res["resolved"] or spectrum not in ("dryden", "von-karman", "table"):
        return res
    # the spectrum's parameters: the options given, else the case file's [gust] table
    given = getattr(args, "_given", None) or ()
    filed = casefile.load_case(args.case, figure=False).get("gust", {}) if getattr(args, "case", None) else {}
    pick = lambda dest, key: getattr(args, dest) if dest in given or key not in filed else filed[key]  # noqa: E731
    if spectrum == "table":
        if args.table is None:
            return res  # a case file's table: the refusal without the count
        kw = dict(table=spectra.read_table(args.table))
    else:
        kw = dict(sigma=pick("sigma", "sigma_m_s"), length_scale=pick("length_scale", "length_scale_m"),
                  airspeed=float(case.flow.u0))
    u2 = float(case.flow.u0) ** 2  # alpha_G = w_G / u0: the same bins resolve both
    return dict(res, bins_needed=spectra.bins_needed(spectrum, res["f_lo_hz"], res["f_hi_hz"], res["band_variance"] * u2,
                                                     **kw))


def gust_fields(args, f0, f1, n_bins) -> dict:
    """The Gust fields of the spectrum options (``spectra.alpha_spectrum_fields``): flat
    --psd-deg2-hz, or Dryden / von Karman / a table of w_G over u0^2."""
    if args.table is not None and args.spectrum != "table":
        raise InputError("--table", args.table, "only with --spectrum table")
    table = None
    if args.spectrum == "table":
        if args.table is None:
            raise InputError("--table", None, "a file of rows 'f_hz G' with --spectrum table")
        table = spectra.read_table(args.table)
    try:
        return spectra.alpha_spectrum_fields(args.spectrum, u0=args.u0, f_lo_hz=f0, f_hi_hz=f1, n_bins=n_bins,
                                     level=deg2_per_hz_to_rad2_per_hz(args.psd_deg2_hz), sigma=args.sigma,
                                     length_scale=args.length_scale, table=table)
    except InputError as exc:
        if args.spectrum != "table":
            raise
        raise InputError("--table", exc.value, exc.allowed, args.table) from None


def variance_opts(args, case) -> dict:
    """The options of :func:`jaxblade.variance` for ``args.method``: the case file's
    mapping of realizations, seed, dt, duration and azimuth bins
    (:func:`jaxblade.casefile.variance_options`), and the CLI's own (--discrete,
    --chunk, --single-record, --checkpoint, --resume)."""
    run = dict(realizations=args.realizations, seed=args.seed, dt_s=args.dt, duration_s=args.duration,
               azimuth_bins=args.azimuth_bins)
    _, opts = casefile.variance_options(args.method, run, u_eta=float(case.gust.u_eta_rms_ratio) > 0)
    if args.method == "onera-exact" and args.discrete:
        opts = dict(discrete_dt=float(args.dt), n_azimuth=opts["n_azimuth"])
        P = discretize.steps_per_cycle(build.rotor_case(case).flow, float(args.dt))  # a rotor's cycle: its turn
        if opts["n_azimuth"] == DEFAULT_AZIMUTH_BINS and P % DEFAULT_AZIMUTH_BINS:
            # the default is not a divisor of this cycle's steps: every step, said (a typed one is checked)
            print(f"jaxblade: onera-exact --discrete: {P} steps a cycle, not a multiple of the default "
                  f"--azimuth-bins {DEFAULT_AZIMUTH_BINS}: reporting every step", file=sys.stderr)
            opts["n_azimuth"] = P
    if args.pair_tol is not None:
        opts["pair_tol"] = args.pair_tol
    if args.method == "onera-mc":
        opts.update(chunk=args.chunk, single_record=args.single_record, checkpoint=args.checkpoint,
                    resume=args.resume, target_stderr=args.target_stderr)
    return opts


#: --stall's options (argparse dests) and the [onera] keys they stand for
STALL_OPTION_KEYS = {"alpha_stall_deg": "alpha_stall_deg", "post_stall_slope": "post_stall_slope_per_rad",
                     "coefficients": "stall_coefficients",
                     **{f"stall_{n}": f"stall_{n}" for n in ("r0", "r2", "a0", "a2", "e2")}}


def stall_of_args(args, case):
    """The stall model of the run: ``--stall``'s options, else a ``--case`` file's
    [onera] model (:func:`jaxblade.casefile.stall_of`), else None (the linear model).
    Both: the file's model with the options given over it (each option replaces its own
    key only; the file's other stall keys stay)."""
    from_file = None
    if getattr(args, "case", None):
        file_case = read_case_file(args)
        from_file = casefile.stall_of(file_case, case.onera)  # the file's values checked in its names
    if not args.stall:
        return from_file
    curve = moment = None
    if from_file is not None:
        table = file_case["onera"]
        merged = vars(args).copy()
        for dest, key in STALL_OPTION_KEYS.items():
            if merged[dest] is None and key in table:
                merged[dest] = table[key]
        args = argparse.Namespace(**merged)
        moment = from_file.moment
        given = args.stall_table is not None or args.alpha_stall_deg is not None or args.post_stall_slope is not None
        if not given:  # the file's lift table stays unless an option names another curve
            curve = from_file.lift.curve
    return stall_from_args(args, case.onera, curve=curve, moment=moment)[0]


def run(args) -> int:
    checks.variance_args(args)  # every option, before any model is built
    if args.target_stderr is not None and args.method != "onera-mc":
        raise InputError("--target-stderr", args.target_stderr, "only with --method onera-mc")
    if args.csv is not None and not os.path.isdir(os.path.dirname(os.path.abspath(args.csv))):
        raise InputError("--csv", args.csv, "a file in an existing directory")
    grp = join(args)  # before JAX's backends start
    lead = grp is None or grp.index == 0  # prints and writes
    case = variance_case(args)
    check_case(args, case, getattr(args, "_given", ()))  # options a rotor does not use
    checks.case_args(case, args)  # --dt against the band's and the model's Nyquist limits
    check_resolved(args, _resolution(args, case), "rad^2")  # before any compile
    opts = variance_opts(args, case)
    stall = stall_of_args(args, case)
    if stall is not None:
        opts["stall"] = stall  # a linear method refuses it by name (the API)
    if wants_distribution(args):  # before the run: its records are the nonrotating blade's
        build.not_for_rotor(case, "--distribution (the tip distribution's RK4 records)")
    bar = None
    if args.method == "onera-mc" and lead and not args.no_progress and sys.stderr.isatty():
        bar = Progress("onera-mc", total=1 if args.single_record else args.realizations)
        opts["progress"] = bar.update
    try:
        result = api.variance(case, args.method, **opts)  # its errors' API names: the flags (cli/main.py)
    finally:
        if bar is not None:
            bar.close()
    if not lead:
        return 0  # process 0 prints
    payload = result.to_json()
    if args.csv is not None:
        payload["csv"] = write_curves_csv(args.csv, payload)
    dist_lines = distribution_outputs(args, case, stall, payload)
    units = text_units(args)
    sw, w_unit = text_quantity(payload, "sigma_w_tip_m", units)
    peak_w, _ = text_quantity(payload, "peak_sigma_w_tip_m", units)
    peak_p, p_unit = text_quantity(payload, "peak_sigma_phi_tip_rad", units)
    sw = np.asarray(sw)
    lines = [f"method {args.method}: peak sigma_w = {_g(peak_w, units)}"
             f"{_pm(payload, 'w', w_unit, units)} {w_unit} at psi = {payload['peak_w_psi_over_pi']:.2f} pi; "
             f"peak sigma_phi = {_g(peak_p, units)}{_pm(payload, 'phi', p_unit, units)} {p_unit}",
             f"  cycle-mean sigma_w = {_g(math.sqrt(float(np.mean(sw**2))), units)} {w_unit}"]
    info = payload.get("info", {})
    if stall is not None:
        lines.append(f"  through stall ({payload['method']}): {describe_stall(stall)}")
    if args.target_stderr is not None:
        lines.append(f"  target stderr {info['target_stderr']:g} of the peak flap variance "
                     f"{'reached' if info['target_reached'] else 'not reached'} at {info['realizations']} "
                     f"realizations (relative stderr {info['peak_var_w_rel_stderr'] or math.inf:.4g})")
    if args.csv is not None:
        lines.append(f"  curves written to {args.csv}")
    lines += dist_lines
    trunc = info.get("mode_truncation") or {}
    if trunc.get("note"):
        lines.append(f"note: {trunc['note']}")
    if (info.get("rotor") or {}).get("floquet_note"):
        lines.append(f"note: {info['rotor']['floquet_note']}")
    return emit(args, payload, "\n".join(lines), case=case, stall=stall)


#: The levels (in standard deviations) of the distribution's crossing rates (0 included:
#: the irregularity factor is the zero crossings' rate over the maxima's)
CROSSING_LEVELS = tuple(x / 2.0 for x in range(-6, 7))


def wants_distribution(args) -> bool:
    """Whether the run reports the tip distribution (--distribution or one of its files)."""
    return bool(getattr(args, "distribution", False) or args.distribution_csv or args.plot_distribution
                or args.plot_crossings)


def distribution_outputs(args, case, stall, payload) -> list[str]:
    """The tip distribution of an onera-mc run where asked (:func:`wants_distribution`):
    ``analysis.distribution.tip_distribution`` on the run's realizations, into
    payload["distribution"] and the files asked for. Returns the text lines."""
    if not wants_distribution(args):
        return []
    dist = distribution.tip_distribution(case, stall=stall, dt=float(args.dt), duration=float(args.duration),
                            realizations=int(args.realizations), seed=int(args.seed), levels=CROSSING_LEVELS)
    d = dist.to_json()
    payload["distribution"] = d
    lines = [f"  distribution ({dist.realizations} RK4 records of {dist.record_s:g} s):"]
    for name, label in (("w_tip", "tip flap"), ("phi_tip", "tip twist")):
        o = d[name]
        lines.append(f"    {label}: skewness {o['skewness']:+.3f} +- {o['skewness_se']:.3f}, kurtosis "
                     f"{o['kurtosis']:.3f} +- {o['kurtosis_se']:.3f}; zero up-crossings "
                     f"{o['crossing_rate_hz'][CROSSING_LEVELS.index(0.0)]:.4g} Hz (Rice "
                     f"{o['rice_rate_hz'][CROSSING_LEVELS.index(0.0)]:.4g}), irregularity {o['irregularity']:.3f}")
    if args.distribution_csv:
        d["csv"] = write_distribution_csv(args.distribution_csv, dist)
        lines.append(f"  distribution written to {args.distribution_csv}")
    for path, draw, key in ((args.plot_distribution, dist_plots.plot_tip_pdf, "png"),
                            (args.plot_crossings, dist_plots.plot_crossings, "crossings_png")):
        if path:
            atomic_savefig(draw(dist), path)
            d[key] = str(path)
            lines.append(f"  figure written to {path}")
    return lines


def write_distribution_csv(path, dist) -> str:
    """The tip distribution (:class:`jaxblade.analysis.distribution.TipDistribution`) as
    rows output, quantity, x_sigma, value, stderr, reference (the Gaussian's: the
    standard normal density, Rice's crossing rate, Rice's peak density; empty where none):
    pdf (1/sigma at the bin centres), crossing_rate_hz (Hz at the levels), peak_pdf
    (1/sigma at the peak bins' centres), skewness, kurtosis, mean_peak_sigma. Atomically."""
    rows = []
    pc = 0.5 * (dist.pdf_edges[1:] + dist.pdf_edges[:-1])
    kc = 0.5 * (dist.peak_edges[1:] + dist.peak_edges[:-1])
    for k, name in enumerate(("w_tip", "phi_tip")):
        for x, v in zip(pc, dist.pdf[k]):
            rows.append([name, "pdf", x, v, "", math.exp(-0.5 * x * x) / math.sqrt(2.0 * math.pi)])
        for x, v, se, ref in zip(dist.levels, dist.crossing_rate_hz[k], dist.crossing_rate_se_hz[k],
                                 dist.rice_rate_hz[k]):
            rows.append([name, "crossing_rate_hz", x, v, se, ref])
        for x, v, ref in zip(kc, dist.peak_pdf[k], dist.rice_peak_pdf[k]):
            rows.append([name, "peak_pdf", x, v, "", ref])
        rows.append([name, "skewness", "", dist.skewness[k], dist.skewness_se[k], 0.0])
        rows.append([name, "kurtosis", "", dist.kurtosis[k], dist.kurtosis_se[k], 3.0])
        rows.append([name, "mean_peak_sigma", "", dist.mean_peak[k], dist.mean_peak_se[k], dist.rice_mean_peak[k]])
    fmt = [[r[0], r[1], *("" if isinstance(v, str) else f"{float(v):.10g}" for v in r[2:])] for r in rows]
    atomic_write_csv(path, ["output", "quantity", "x_sigma", "value", "stderr", "reference"], fmt)
    return str(path)


def write_curves_csv(path, payload) -> str:
    """psi_over_pi and every per-azimuth curve of a variance payload (the JSON's keys,
    units in the names), one column each; atomically. Returns the path."""
    n = len(payload["psi_over_pi"])
    columns = ["psi_over_pi"] + [k for k, v in payload.items()
                                 if k != "psi_over_pi" and isinstance(v, list) and len(v) == n]
    rows = [[float(payload[c][i]) for c in columns] for i in range(n)]
    atomic_write_csv(path, columns, rows)
    return str(path)


def _g(x: float, units: str) -> str:
    """A standard deviation for the text: 4 decimals in the paper's units (in, deg), 4
    significant digits in SI (m, rad: small numbers)."""
    return f"{x:.4f}" if units == "paper" else f"{x:.4g}"


def _pm(payload, which, unit_key, units) -> str:
    """" +- se" of the peak standard deviation (in the unit ``unit_key`` of the JSON's
    names) where the method estimates one (the Monte Carlo methods), else ""."""
    se = payload.get(f"stderr_sigma_{which}_tip_{unit_key}")
    sig = payload[f"sigma_{which}_tip_{unit_key}"]
    if not se or not any(se):
        return ""
    i = int(np.argmax(sig))
    return f" +- {_g(se[i], units)}"
