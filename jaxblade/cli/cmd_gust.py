"""``jaxblade gust``: synthesized turbulence records (Shinozuka), to CSV or JSON.

Spectra (one-sided, units^2/Hz, bins at (i - 1/2) df on the band):
- flat: the paper's lateral gust angle alpha_G, ``--psd-deg2-hz`` in deg^2/Hz (default
  0.0027) on ``--band-hz`` (default 0 40); records in deg (synthesized in rad with
  the same key and phases a solver uses, then converted);
- dryden / von-karman: MIL-F-8785C forms, ``--sigma`` (m/s), ``--length-scale`` (m),
  ``--airspeed`` (m/s), ``--component``; records in m/s;
- table: ``--table FILE`` of rows "f_hz G" (comma or blank separated, # comments),
  interpolated onto the bins; records in the table's units;
- sweep: the paper's deterministic alternative, a linear frequency sweep over the
  band repeated every ``--sweep-s`` (default the duration), amplitude
  sqrt(2 level (F1 - F0)) so that its mean square is the flat band's variance;
  records in deg, one realization.

For dryden, von-karman and table the bins' target variance is compared with the
spectrum's integral over the band (``spectra.resolution``): more than 1 % apart, the
JSON's ``resolution`` says so and stderr carries a warning.

``--psd-convention`` says how the numbers of --level and of a --table are read
(one-sided per Hz by default; turbulence.spectra.to_one_sided_per_hz); the Dryden and
von Karman forms are physical (from sigma) and take the default only.

Realization r (0..N-1) uses jax.random.fold_in(PRNGKey(seed), r), stream 0 (alpha_G).

``--case ROTOR.toml`` (a case file with a [rotor] table): the rotor's own turbulence
instead, the frozen two-dimensional field of vertical gust velocity (m/s) of its
[rotor] sigma, length scale and field spectrum (turbulence.rotational), sampled at the
hub (body-fixed, Taylor's frozen turbulence at the forward speed) and at each ONERA
element's moving midpoint (rotationally sampled), the phases those of the solvers'
realizations (stream 2, the field). The spectrum options are then the file's.
"""

from __future__ import annotations

import os

from ..errors import InputError
from ..lazy import deferred
from ..report.io import atomic_write_csv
from ..units import DEG
from .common import (add_case_option, add_json_flag, add_psd_convention_option, add_spectrum_options, bins_type,
                     check_resolved, emit)

# imported on first use: the parser (--help, argument errors) needs no JAX
checks = deferred("jaxblade.checks")
jax = deferred("jax")
np = deferred("numpy")
spectra = deferred("jaxblade.turbulence.spectra")
sweep = deferred("jaxblade.turbulence.sweep")
synthesis = deferred("jaxblade.turbulence.synthesis")


def register(sub) -> None:
    p = sub.add_parser("gust", help="synthesized turbulence records (Shinozuka), CSV or JSON")
    add_spectrum_options(p, extra=("sweep",),
                         spectrum_help="one-sided spectrum of the records: flat (the paper's alpha_G, --psd-deg2-hz), "
                         "dryden / von-karman (--sigma, --length-scale, --airspeed), table (--table FILE), or the "
                         "paper's deterministic sweep (default flat)",
                         table_help="table: file of rows 'f_hz G'")
    p.add_argument("--psd-deg2-hz", "--level", dest="psd_deg2_hz", type=float, default=None, metavar="L",
                   help="flat, sweep: alpha_G one-sided PSD level, deg^2/Hz (default 0.0027); the name "
                   "jaxblade variance uses (--level: the old spelling, deprecated)")
    p.add_argument("--sweep-s", type=float, default=None, metavar="S",
                   help="sweep: duration of one sweep over the band, s (default --duration)")
    p.add_argument("--bins", type=bins_type, default=None, metavar="N",
                   help="number of bins on the band (default: 1 Hz bins, at least 1), or auto: dryden / "
                   "von-karman / table, non-uniform bins that capture the spectrum's variance on the band to 1 "
                   "percent")
    p.add_argument("--duration", type=float, default=15.0, metavar="S", help="record length, s (default 15)")
    p.add_argument("--dt", type=float, default=1.0 / 800.0, metavar="S", help="time step, s (default 1/800)")
    p.add_argument("--realizations", type=int, default=1, metavar="N", help="records to draw (default 1)")
    p.add_argument("--seed", type=int, default=0, help="PRNG seed (default 0)")
    p.add_argument("--method", choices=["auto", "direct", "fft"], default="auto",
                   help="synthesis: the direct sum, one FFT per record, or auto (default)")
    p.add_argument("--airspeed", type=float, default=23.0, metavar="M_S",
                   help="dryden/von-karman: airspeed V, m/s (default 23, the paper's u0)")
    p.add_argument("--component", choices=["longitudinal", "lateral"], default="longitudinal",
                   help="dryden/von-karman: longitudinal (u) or lateral (v, w) form")
    add_psd_convention_option(p)
    add_case_option(p)
    p.add_argument("--out", default=None, metavar="FILE.csv",
                   help="write t_s and one column per realization to this CSV (atomically)")
    add_json_flag(p)
    p.set_defaults(func=run)


def _finite_positive(name, v):
    checks.number(name, v, lo=0.0, lo_open=True, allowed="a finite number > 0")


def bins_from_args(args):
    """The PsdBins (in the synthesis units), the output scale and the output unit."""
    f0, f1 = checks.band(*args.band_hz, name="--band-hz")
    auto = args.bins == "auto"
    n_bins = max(1, int(round(f1 - f0))) if args.bins is None or auto else checks.integer("--bins", args.bins, lo=1)
    if args.psd_deg2_hz is not None and args.spectrum not in ("flat", "sweep"):
        raise InputError("--psd-deg2-hz", args.psd_deg2_hz, "only with --spectrum flat or sweep (the others take --sigma etc.)")
    if args.table is not None and args.spectrum != "table":
        raise InputError("--table", args.table, "only with --spectrum table")
    conv = getattr(args, "psd_convention", "one-sided-per-hz")
    if args.spectrum in ("flat", "sweep"):
        level = 0.0027 if args.psd_deg2_hz is None else args.psd_deg2_hz
        checks.number("--psd-deg2-hz", level, lo=0.0, allowed="a PSD level >= 0 (deg^2/Hz)")
        level = float(spectra.to_one_sided_per_hz(level, conv))  # one-sided deg^2/Hz
        bins = spectra.paper_alpha_g(level, (f0, f1), n_bins)  # rad^2/Hz
        return bins, 1.0 / DEG, "deg"
    if args.spectrum in ("dryden", "von-karman"):
        if conv != "one-sided-per-hz":
            raise InputError("--psd-convention", conv, f"one-sided-per-hz with --spectrum {args.spectrum} "
                             "(its PSD is computed from --sigma, in no other convention)")
        for name, v in (("--sigma", args.sigma), ("--length-scale", args.length_scale),
                        ("--airspeed", args.airspeed)):
            _finite_positive(name, v)
        if auto:
            return spectra.auto_psd_bins(args.spectrum, f0, f1, sigma=args.sigma, length_scale=args.length_scale,
                                         airspeed=args.airspeed, component=args.component, units="m/s")[0], 1.0, "m/s"
        bins = spectra.gust_spectrum_bins(args.spectrum, args.sigma, args.length_scale, args.airspeed,
                                          args.component, f_lo_hz=f0, f_hi_hz=f1, n_bins=n_bins)
        return bins, 1.0, "m/s"
    if args.table is None:
        raise InputError("--table", None, "a file of rows 'f_hz G' with --spectrum table")
    f, g = spectra.read_table(args.table)
    g = spectra.to_one_sided_per_hz(g, conv)
    if auto:
        return spectra.auto_psd_bins("table", f0, f1, table=(f, np.asarray(g)), units="table units")[0], 1.0, \
            "table units"
    bins = spectra.table_psd(f, g, f_lo_hz=f0, f_hi_hz=f1, n_bins=n_bins, units="table units")
    return bins, 1.0, "table units"


def bins_resolution(args, bins):
    """``spectra.resolution`` of the shaped spectra's bins against the spectrum's
    integral over the band; None for flat and sweep (the bins are the spectrum)."""
    if args.spectrum in ("flat", "sweep"):
        return None
    if args.spectrum == "table":
        # the table read in its convention, as the bins are (bins_from_args)
        f, g = spectra.read_table(args.table)
        kw = dict(table=(f, np.asarray(spectra.to_one_sided_per_hz(g, getattr(args, "psd_convention",
                                                                               "one-sided-per-hz")))))
    else:
        kw = dict(sigma=args.sigma, length_scale=args.length_scale, airspeed=args.airspeed, component=args.component)
    target = spectra.band_variance(args.spectrum, bins.f_lo_hz, bins.f_hi_hz, **kw)
    res = spectra.resolution(bins, target)
    if not res["resolved"]:
        res["bins_needed"] = spectra.bins_needed(args.spectrum, bins.f_lo_hz, bins.f_hi_hz, target, **kw)
    return res


def _whole_variance(args):
    """sigma^2 ((m/s)^2) of a Dryden / von Karman spectrum (its integral over [0, inf)),
    None for a table."""
    return float(args.sigma) ** 2 if args.spectrum in ("dryden", "von-karman") else None


def write_csv_atomic(path, t, records, unit):
    """t_s and one column r<k>_<unit> per realization; temp file then os.replace."""
    tag = unit.replace("/", "_per_").replace(" ", "_")
    columns = ["t_s"] + [f"r{k}_{tag}" for k in range(records.shape[0])]
    # one writer for every CSV: atomic, NaN refused, repr floats (read back exactly)
    atomic_write_csv(path, columns, np.column_stack([t, records.T]).tolist())


def run(args) -> int:
    for name, v in (("--duration", args.duration), ("--dt", args.dt)):
        _finite_positive(name, v)
    checks.integer("--realizations", args.realizations, lo=1)
    checks.seed(args.seed, "--seed")
    if args.out is not None and not os.path.isdir(os.path.dirname(os.path.abspath(args.out))):
        raise InputError("--out", args.out, "a file in an existing directory")
    grid = synthesis.TimeGrid.from_duration(args.duration, args.dt)
    if args.case is not None:
        return _rotor_records(args, grid)
    bins, scale, unit = bins_from_args(args)
    synthesis.check_nyquist(bins, grid, name="--band-hz")
    res = bins_resolution(args, bins)
    u2 = f"({unit})^2" if ("/" in unit or " " in unit) else f"{unit}^2"
    check_resolved(args, res, u2)  # before any synthesis
    t = grid.t()
    if args.spectrum == "sweep":
        if args.realizations != 1:
            raise InputError("--realizations", args.realizations, "1 with --spectrum sweep (it is deterministic)")
        if args.method != "auto":
            raise InputError("--method", args.method, "auto with --spectrum sweep (no synthesis)")
        sweep_s = args.duration if args.sweep_s is None else args.sweep_s
        _finite_positive("--sweep-s", sweep_s)
        level = float(bins.psd[0])  # the flat level, rad^2/Hz
        rec = np.asarray(sweep.sweep_for_band(t, level, (bins.f_lo_hz, bins.f_hi_hz), sweep_s))[None] * scale
        method = "sweep"
    else:
        if args.sweep_s is not None:
            raise InputError("--sweep-s", args.sweep_s, "only with --spectrum sweep")
        method = synthesis.choose_method(bins, grid, args.method)
        key = jax.random.PRNGKey(args.seed)
        rec = np.asarray(synthesis.synthesize_records(key, np.arange(args.realizations), grid, bins, method=method)) * scale
    target = float(bins.variance()) * scale**2
    sample = float(np.var(rec))
    if args.out is not None:
        write_csv_atomic(args.out, t, rec, unit)
    payload = {
        "spectrum": args.spectrum,
        "psd_convention": args.psd_convention,
        "units": unit,
        "psd_units": (f"({unit})^2/Hz" if ("/" in unit or " " in unit) else f"{unit}^2/Hz"),
        "f_lo_hz": bins.f_lo_hz,
        "f_hi_hz": bins.f_hi_hz,
        "df_hz": bins.df_hz,
        "n_bins": bins.n_bins,
        "dt_s": grid.dt_s,
        "seed": args.seed,
        "method": method,
        "target_variance": target,
        "sample_variance": sample,
        "t_s": t,
        "records": rec,
    }
    if res is not None:
        payload["band_variance"] = res["band_variance"]
        payload["resolution"] = res
    if args.out is not None:
        payload["out"] = args.out
    held = ""
    if res is not None:
        whole = _whole_variance(args)
        held = (f" = {100 * target / res['band_variance']:.1f} % of the spectrum's {res['band_variance']:.6g} {u2} "
                f"on the band" + ("" if whole is None else f" ({100 * res['band_variance'] / whole:.1f} % of sigma^2 "
                                  f"= {whole:.6g} {u2})"))
    text = (f"{args.realizations} record(s) of {grid.n_t} samples (dt = {grid.dt_s:g} s), {args.spectrum} "
            f"spectrum on {bins.f_lo_hz:g}-{bins.f_hi_hz:g} Hz "
            + (f"in {bins.n_bins} bins ({method})" if method != "sweep" else "(linear sweep)")
            + f"; units {unit}\n"
            f"  target variance {target:.6g} {u2}{held}, sample variance {sample:.6g} {u2}"
            + (f"\n  written to {args.out}" if args.out else ""))
    return emit(args, payload, text)


#: gust's spectrum options: a --case file's own with --case
_SPECTRUM_DESTS = ("spectrum", "sigma", "length_scale", "table", "band_hz", "bins", "psd_deg2_hz", "sweep_s",
                   "airspeed", "component", "psd_convention", "method")


def _rotor_records(args, grid) -> int:
    """``gust --case ROTOR.toml``: the rotor field's records at the hub and the elements."""
    from .. import casefile, limits
    from ..aero.rotor import element_radii, tip_radius
    from ..turbulence.rotational import body_fixed_gust, grid_for_rotor, sample_gusts

    written = getattr(args, "_given", None) or ()
    for dest in _SPECTRUM_DESTS:
        if dest in written:
            raise InputError(f"--{dest.replace('_', '-')}", getattr(args, dest),
                             "not given with --case (the rotor's field is the case file's [rotor] table)")
    case = casefile.to_case(casefile.load_case(args.case, figure=False))
    rot = case.rotor
    if rot is None:
        raise InputError("--case", args.case, "a case file with a [rotor] table (its turbulence field); the paper's "
                         "alpha_G records: --spectrum flat --psd-deg2-hz L")
    R_tip = float(tip_radius(case))
    V = float(rot.advance_ratio) * float(rot.speed) * R_tip
    field = grid_for_rotor(rot, R_tip, grid.dt_s)
    radii = np.asarray(element_radii(case))
    n_real, n_t = args.realizations, grid.n_t
    limits.check_resources("--realizations", n_real, memory_bytes=48.0 * n_real * n_t * (radii.size + 1),
                           work=2.0 * n_real * n_t * (radii.size + 1) * field.n,
                           what=f"rotor gust records ({n_real} x {n_t} samples x {radii.size + 1} points, "
                           f"{field.n} field components)")
    key = jax.random.PRNGKey(args.seed)
    t = grid.t()
    rs = np.arange(n_real)
    el = np.asarray(sample_gusts(key, rs, field, radii, t, float(rot.speed), V))  # (n_real, n_t, NN)
    hub = np.asarray(body_fixed_gust(key, rs, field, t, V))  # (n_real, n_t)
    kept = float(field.variance())
    if args.out is not None:
        cols = ["t_s"]
        data = [t]
        for r in range(n_real):
            cols += [f"r{r}_hub_m_s"] + [f"r{r}_element{j + 1}_m_s" for j in range(radii.size)]
            data += [hub[r]] + [el[r, :, j] for j in range(radii.size)]
        atomic_write_csv(args.out, cols, np.column_stack(data).tolist())
    payload = {
        "spectrum": rot.field_spectrum, "units": "m/s", "turbulence": rot.turbulence,
        "sigma_w_m_s": float(rot.sigma_w), "length_scale_m": float(rot.length_scale),
        "forward_speed_m_s": V, "rotor_speed_rad_s": float(rot.speed), "element_radii_m": radii,
        "field_components": field.n, "kappa_max_rad_per_m": float(field.kappa_max),
        "dt_s": grid.dt_s, "seed": args.seed, "target_variance": kept,
        "sample_variance": float(np.var(hub)), "element_sample_variance": np.var(el, axis=(0, 1)),
        "t_s": t, "records": hub, "element_records": np.transpose(el, (0, 2, 1)),
    }
    if args.out is not None:
        payload["out"] = args.out
    text = (f"{n_real} record(s) of {n_t} samples (dt = {grid.dt_s:g} s) of the rotor's {rot.field_spectrum} field "
            f"(sigma_w = {float(rot.sigma_w):g} m/s, L = {float(rot.length_scale):g} m, {field.n} components): the "
            f"hub (body-fixed at V = {V:.4g} m/s) and {radii.size} element(s) at r = "
            + ", ".join(f"{r:.4g}" for r in radii) + " m (rotationally sampled); units m/s\n"
            f"  field variance kept {kept:.6g} (m/s)^2 of sigma_w^2 = {float(rot.sigma_w) ** 2:.6g}; sample variance "
            f"hub {float(np.var(hub)):.6g}, elements " + ", ".join(f"{v:.4g}" for v in np.var(el, axis=(0, 1)))
            + (f"\n  written to {args.out}" if args.out else ""))
    return emit(args, payload, text, case=case)
