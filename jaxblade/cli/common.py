"""Options and output shared by the subcommands."""

from __future__ import annotations

import argparse
import json
import math
import sys

from ..choices import ALPHA_SPECTRA, APPARENT_MASS_AT, GUST_FORCES, PSD_CONVENTIONS
from ..errors import InputError
from ..files import read_toml
from ..lazy import deferred
from .output import case_echo, options_echo, stall_echo, unit_of_key

# imported on first use: the parser (--help, argument errors) needs no JAX
api = deferred("jaxblade.api")
casefile = deferred("jaxblade.casefile")
checks = deferred("jaxblade.checks")
np = deferred("numpy")

#: the command line's names of the gust band and its bins (checks.bins_on_band's names)
BIN_FLAGS = ("--band-hz", "--bins", "--bin-width-hz")


def add_json_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object to stdout")


#: --units: the text output's units; the JSON carries both (the unit in each key's name)
#: (the unit of the tip flap w and of the twist phi, as the JSON's key names write them)
TEXT_UNITS = {"si": ("m", "rad"), "paper": ("in", "deg")}


def add_units_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--units", choices=list(TEXT_UNITS), default=None,
                   help="units of the text output: si (m, rad) or paper (in, deg); default si for a --case file "
                   "with its own blade (blade.span_m or [blade.stations]: SI keys), paper for the paper's blade. "
                   "--json carries both")


def text_units(args) -> str:
    """--units, or its default: "si" for a --case file that describes its own blade (SI
    keys), "paper" for the paper's blade (Table 1, in inches and degrees)."""
    if getattr(args, "units", None):
        return args.units
    if getattr(args, "case", None):
        blade = casefile.load_case(args.case, figure=False)["blade"]
        if "stations" in blade or any(k in blade for k in casefile.BLADE_KEYS):
            return "si"
    return "paper"


#: the SI suffix of a JSON key -> the suffix of the same quantity in the paper's units
#: (every dimensional result key comes in both: cli/output.py)
PAPER_SUFFIX = {"_m": "_in", "_rad": "_deg", "_m2": "_in2", "_rad2": "_deg2", "_N_m2": "_lb_in2",
                "_N_m_per_rad": "_lb_in_per_rad"}


def text_quantity(payload: dict, si_key: str, units: str):
    """(value, unit) of the result key ``si_key`` (an SI key of ``payload``) in the text's
    ``units`` (:func:`text_units`): the payload's own key of that quantity in the paper's
    units for "paper" (it carries both), the SI one for "si". The one helper every
    command's text uses."""
    if units == "paper":
        suf = max((s for s in PAPER_SUFFIX if si_key.endswith(s)), key=len, default=None)
        if suf is not None:
            si_key = si_key[: -len(suf)] + PAPER_SUFFIX[suf]
    return payload[si_key], unit_of_key(si_key)


def add_flow_options(p: argparse.ArgumentParser, *, u0=23.0, mu=0.1, omega_hz=8.0, theta0_deg=0.0) -> None:
    """The flow and ONERA options every physics subcommand shares (paper's units)."""
    p.add_argument("--u0", type=float, default=u0, metavar="M_S", help=f"mean flow speed, m/s (default {u0})")
    p.add_argument("--mu", type=float, default=mu, help=f"pulsation amplitude u_s/u0 (default {mu})")
    p.add_argument("--omega-hz", type=float, default=omega_hz, metavar="HZ",
                   help=f"pulsation frequency Omega, Hz (default {omega_hz})")
    p.add_argument("--theta0-deg", type=float, default=theta0_deg, metavar="DEG",
                   help=f"root pitch theta0, deg (default {theta0_deg})")
    p.add_argument("--lambda", dest="lam", type=float, default=0.15, metavar="LAM",
                   help="ONERA lag coefficient lambda_l (default 0.15)")
    add_apparent_mass_option(p)


def add_apparent_mass_option(p: argparse.ArgumentParser) -> None:
    """``--apparent-mass-at``: where the ONERA apparent-mass lift acts (params.Onera)."""
    p.add_argument("--apparent-mass-at", choices=list(APPARENT_MASS_AT), default=APPARENT_MASS_AT[0],
                   help="where the ONERA apparent-mass lift acts: quarter-chord (the paper's Eq. 14, "
                   "default) or midchord (Theodorsen's; damps pitch on ordinary wings)")


def add_blade_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--raw", action="store_true",
                   help="Table 1 as printed (EI from omega_z, K_phi as printed) instead of the "
                   "calibrated blade (coupled 10.0 / 17.8 Hz)")
    p.add_argument("--centroid", choices=["ahead", "aft"], default="ahead",
                   help="side of the elastic axis the mass centroid lies on (default ahead)")
    add_case_option(p)


def add_case_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--case", default=None, metavar="FILE.toml",
                   help="a case file (TOML: [blade], [flow], [onera], [gust], [run] tables; see README); the "
                   "options given on the command line override it ([run] keys a subcommand has no option for are "
                   "named on stderr)")


#: CLI option (argparse dest) -> (table, key) of a case file, for --case
CASE_KEYS = {"u0": ("flow", "u0_m_s"), "mu": ("flow", "mu"), "omega_hz": ("flow", "omega_hz"),
             "theta0_deg": ("flow", "theta0_deg"), "lam": ("onera", "lambda"), "n_flap": ("blade", "n_flap"),
             "n_torsion": ("blade", "n_torsion"), "n_elements": ("blade", "n_elements"),
             "raw": ("blade", "raw"), "centroid": ("blade", "centroid"),
             "psd_deg2_hz": ("gust", "psd_deg2_hz"), "band_hz": ("gust", "band_hz"),
             "u_eta_rms_ratio": ("gust", "u_eta_rms_ratio"), "apparent_mass_at": ("onera", "apparent_mass_at"),
             "advance_ratio": ("rotor", "advance_ratio")}


#: the subcommands that take a case file's aerodynamics but only the linear ONERA model:
#: a case file's [onera] model = "stall" is refused there, by name
LINEAR_ONERA_COMMANDS = ("flutter", "lift", "sensitivity")


def given(args, dest: str) -> bool:
    """Whether option ``dest`` was written on the command line (main sets
    ``args._given``; without it, every option counts as given)."""
    g = getattr(args, "_given", None)
    return g is None or dest in g


def read_case_file(args) -> dict:
    """The case file of ``--case`` (:func:`jaxblade.casefile.load_case`, no [figure]
    needed) with the options given on the command line written over it (CASE_KEYS;
    --bins / --bin-width-hz set the gust bins on the final band)."""
    data = casefile.load_case(args.case, figure=False)
    if data["onera"]["model"] == "stall" and getattr(args, "command", None) in LINEAR_ONERA_COMMANDS:
        raise casefile.CaseFileError(data["_path"], "onera.model", "stall", f'model = "linear" for `jaxblade '
                                     f'{args.command}` (a linear analysis; the blade through stall runs with '
                                     '`jaxblade variance --method onera-mc`)')
    for dest, (table, key) in CASE_KEYS.items():
        if hasattr(args, dest) and given(args, dest) and data.get(table) is not None:  # (no [rotor]: options.RULES)
            v = getattr(args, dest)
            data[table][key] = list(v) if isinstance(v, tuple) else v
            if dest == "omega_hz":
                data["flow"].pop("k_omega", None)
    if any(hasattr(args, d) and given(args, d) and getattr(args, d) is not None for d in ("bins", "bin_width_hz")):
        f0, f1 = data["gust"]["band_hz"]
        data["gust"]["bins"] = checks.bins_on_band(f0, f1, getattr(args, "bins", None), getattr(args, "bin_width_hz", None),
                                                     names=BIN_FLAGS)
    return data


#: a case file's [run] key -> the option (argparse dest) it sets, for --case
RUN_OPTIONS = {"methods": "method", "realizations": "realizations", "duration_s": "duration", "dt_s": "dt",
               "seed": "seed", "azimuth_bins": "azimuth_bins"}


def apply_run_table(args, parser: argparse.ArgumentParser) -> list:
    """Write the ``--case`` file's [run] keys onto ``args`` (the subcommand's options,
    ``parser`` its parser), each where the subcommand has that option and it was not
    typed on the command line (typed options win; a key the file does not write keeps
    the option's default). run.methods must then name one method, one of the
    subcommand's (``onera-mc-single`` is ``--method onera-mc --single-record``), else
    a CaseFileError. Returns the [run] keys the subcommand has no option for (the
    caller says so on stderr: the same case file serves every subcommand)."""
    data = casefile.load_case(args.case, figure=False)
    path, run, unused = data["_path"], data["run"], []
    choices = {a.dest: a.choices for a in parser._actions}
    for key in data["_run_keys"]:
        dest = RUN_OPTIONS[key]
        if dest not in choices:
            unused.append(key)
            continue
        if given(args, dest):
            continue
        v = run[key]
        if key == "methods":
            single = len(v) == 1 and v[0] == "onera-mc-single"
            m = "onera-mc" if single else (v[0] if len(v) == 1 else None)
            if m is None or (choices[dest] is not None and m not in choices[dest]):
                allowed = list(choices[dest] or [])
                raise casefile.CaseFileError(path, "run.methods", v, f"one method of `jaxblade {args.command}`, {allowed} "
                                    "(or --method on the command line)")
            args.method = m
            if single and "single_record" in choices and not given(args, "single_record"):
                args.single_record = True
            continue
        setattr(args, dest, v)
    return unused


def note_unused_run_keys(args, keys) -> None:
    """One line on stderr naming the --case file's [run] keys the subcommand does not use."""
    if keys:
        sys.stderr.write(f"jaxblade: note: {args.case}: [run] {', '.join(keys)} not used by `jaxblade "
                         f"{args.command}` (it has no such option)\n")


#: a case file's tables that only ``jaxblade run`` reads
RUN_ONLY_TABLES = ("sweep", "lift", "quick")


def note_run_only_tables(args) -> None:
    """One line on stderr naming the --case file's tables that only ``jaxblade run``
    reads ([sweep], [lift], [quick]): a subcommand's --case run does not apply them."""
    tables = [f"[{t}]" for t in RUN_ONLY_TABLES if t in read_toml(args.case, name="--case")]
    if tables:
        sys.stderr.write(f"jaxblade: note: {args.case}: {', '.join(tables)} not used by `jaxblade {args.command} "
                         f"--case` (only `jaxblade run` reads {'it' if len(tables) == 1 else 'them'})\n")


#: the commands whose result is a gust response (a body-fixed rotor's field keys do nothing there)
GUST_RESPONSE_COMMANDS = ("variance", "sensitivity")


def note_rotor_unused(args) -> None:
    """One line on stderr naming the --case file's keys that its [rotor] makes do
    nothing for this command (:func:`jaxblade.casefile.rotor_unused_keys`): the [flow]
    keys the rotor's stream replaces; the body-fixed field's keys for a gust response."""
    keys = casefile.load_case(args.case, figure=False)["_rotor_unused"]
    keys = {k: why for k, why in keys.items() if k.startswith("flow.") or args.command in GUST_RESPONSE_COMMANDS}
    if keys:
        sys.stderr.write(f"jaxblade: note: {args.case}: " + "; ".join(f"{k} not used ({why})" for k, why in keys.items())
                         + "\n")


def blade_label(args) -> str:
    """The blade of a subcommand's options, for its output: the case file's name, or the
    paper's blade raw / calibrated."""
    if getattr(args, "case", None):
        return f"case {args.case}"
    return "raw" if getattr(args, "raw", False) else "calibrated"


def bins_type(text: str):
    """--bins: a bin count, or "auto" (the program's non-uniform bins that resolve the
    spectrum: ``turbulence.spectra.auto_bin_edges``)."""
    if text == "auto":
        return text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: a bin count (an integer), or auto") from None


def add_spectrum_options(p: argparse.ArgumentParser, *, extra=(), spectrum_help: str, table_help: str) -> None:
    """The gust spectrum options of ``gust`` and ``variance`` (one definition):
    --spectrum (flat, dryden, von-karman, table, and ``extra``), --sigma,
    --length-scale, --table and --band-hz."""
    p.add_argument("--spectrum", choices=[*ALPHA_SPECTRA, *extra], default="flat", help=spectrum_help)
    p.add_argument("--sigma", type=float, default=1.0, metavar="M_S",
                   help="dryden/von-karman: gust intensity sigma, m/s (default 1)")
    p.add_argument("--length-scale", type=float, default=1.0, metavar="M",
                   help="dryden/von-karman: turbulence length scale L, m (default 1)")
    p.add_argument("--table", default=None, metavar="FILE", help=table_help)
    p.add_argument("--band-hz", type=float, nargs=2, default=(0.0, 40.0), metavar=("F0", "F1"),
                   help="band of the Shinozuka bins, Hz (default 0 40)")
    p.add_argument("--allow-unresolved", action="store_true",
                   help="dryden/von-karman/table: go on with bins that miss the spectrum's variance on the band by "
                   "more than 1 percent (refused otherwise, naming the bin count that resolves it); the result then says "
                   "resolved: false")


def warn_unresolved(res: dict, unit: str) -> None:
    """One line on stderr where the bins do not resolve the spectrum (``res``: a
    ``turbulence.spectra.resolution`` dict, with ``bins_needed`` where known; unit: the
    variance's unit)."""
    if res is None or res["resolved"]:
        return
    sys.stderr.write(f"warning: {unresolved_text(res, unit)}; going on with this grid (--allow-unresolved)\n")


def unresolved_text(res: dict, unit: str) -> str:
    """What unresolved bins miss and how many would do (``res`` as :func:`warn_unresolved`'s)."""
    need = res.get("bins_needed")
    fix = ("no uniform grid of up to 4 million bins does: narrow --band-hz, or" if need is None else
           f"{need} uniform bins on the band resolve it to {100 * res['tolerance']:g} % (--bins {need}), or")
    fix += (f" --bins auto (non-uniform bins, denser where the spectrum bends, chosen to resolve it to "
            f"{100 * res['tolerance']:g} %)")
    return (f"the {res['n_bins']} bins of {res['df_hz']:g} Hz capture a variance of {res['captured_variance']:.4g} "
            f"{unit} where the spectrum has {res['band_variance']:.4g} {unit} over {res['f_lo_hz']:g}-"
            f"{res['f_hi_hz']:g} Hz ({100 * res['relative_difference']:+.1f} %, more than {100 * res['tolerance']:g} "
            f"%): the bins do not resolve the spectrum; {fix}")


def check_resolved(args, res: dict | None, unit: str) -> None:
    """Refuse (InputError naming --bins) bins that do not resolve the spectrum, before
    any compile, unless --allow-unresolved; with it, ``res`` (the result's) says
    resolved false and stderr warns."""
    if res is None or res["resolved"]:
        return
    if getattr(args, "allow_unresolved", False):
        warn_unresolved(res, unit)
        return
    raise InputError("--bins", res["n_bins"], unresolved_text(res, unit) + ", or --allow-unresolved for this grid")


def add_psd_convention_option(p: argparse.ArgumentParser) -> None:
    """--psd-convention: how a spectrum input's numbers are read (params.PSD_CONVENTIONS)."""
    p.add_argument("--psd-convention", choices=PSD_CONVENTIONS, default="one-sided-per-hz",
                   help="how the PSD numbers given are read: one-sided-per-hz (default), two-sided-per-rad-s "
                   "(G = 4 pi S), or paper (the paper's Eqs. 25-26 applied to its printed level: 4 pi times "
                   "the default's variance); see docs/model.md, The paper's numbers")


def add_gust_force_option(p: argparse.ArgumentParser) -> None:
    """--gust-force: the classical gust lift's stream scaling (params.GUST_FORCES)."""
    p.add_argument("--gust-force", choices=GUST_FORCES, default="u-u0",
                   help="classical methods: gust lift 2 pi rho b U u0 S alpha_G (u-u0, the paper's Eq. 8; "
                   "default) or 2 pi rho b U^2 S alpha_G (u2, as the paper's ONERA model)")


def case_from_args(args, **overrides):
    """The Case of a subcommand's options: its blade (``--raw``, ``--centroid``), its
    flow and ONERA options where it has them (paper units, converted to SI) and
    ``overrides`` (fields by name, see :func:`jaxblade.default_case`). With ``--case``,
    the case file's, with the options given on the command line over it
    (:func:`read_case_file`; ``overrides`` are then not used: they restate options)."""
    if getattr(args, "case", None):
        return casefile.to_case(read_case_file(args))
    opts = dict(raw=getattr(args, "raw", False), centroid=getattr(args, "centroid", "ahead"))
    if hasattr(args, "u0"):
        opts.update(u0=args.u0, mu=args.mu, omega=2 * math.pi * args.omega_hz, theta0=math.radians(args.theta0_deg))
    if hasattr(args, "lam"):
        opts.update(lam=args.lam)
    if hasattr(args, "apparent_mass_at"):
        opts.update(apparent_mass_at=args.apparent_mass_at)
    if hasattr(args, "psd_convention"):
        opts.update(psd_convention=args.psd_convention)
    if hasattr(args, "gust_force"):
        opts.update(gust_force=args.gust_force)
    opts.update(overrides)
    return api.default_case(**opts)


def _jsonable(x):
    """json.dumps's ``default``: arrays as lists, NumPy scalars as Python ones (json's
    protocol: a TypeError for anything else)."""
    if isinstance(x, np.ndarray) or hasattr(x, "__array__"):
        return np.asarray(x).tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    raise TypeError(f"not JSON serializable: {type(x)}")


def check_finite_payload(payload, path="result"):
    """Refuse to print a NaN or an infinity as a result."""
    if isinstance(payload, dict):
        for k, v in payload.items():
            check_finite_payload(v, f"{path}.{k}")
    elif isinstance(payload, (list, tuple)):
        for i, v in enumerate(payload):
            check_finite_payload(v, f"{path}[{i}]")
    elif isinstance(payload, float) and not math.isfinite(payload):
        raise InputError(path, payload, "a finite result (the computation produced a non-finite value)")


def emit(args, payload: dict, text: str, case=None, stall=None) -> int:
    """Print ``payload`` as one JSON object with ``--json``, else ``text``. The JSON
    echoes ``case`` (a Case, or part name -> parameter dataclass; unit-named keys), with
    ``stall`` (None or a break-point OneraStall) in its [onera] table, and the options
    (cli/output.py's convention)."""
    payload = dict(payload)
    if getattr(args, "json", False):
        if case is not None:
            payload["case"] = case_echo(case) if stall is None else stall_echo(case_echo(case), stall)
        payload["options"] = options_echo(args, case)
    s = json.dumps(payload, default=_jsonable)
    check_finite_payload(json.loads(s))  # with or without --json: never a NaN as a result
    if getattr(args, "json", False):
        sys.stdout.write(s + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")
    return 0
