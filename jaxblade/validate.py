"""Entry-point checks shared by the CLI and the Python API (issue 10).

Every function here runs on the host, on concrete values, before anything is traced
or compiled, and raises :class:`jaxblade.errors.InputError` naming the parameter, the
value and what is allowed. The CLI prints that as one line and exits 2.

What is checked and why:

- numbers: finite (no NaN, no infinity) and in range (:func:`number`, :func:`integer`);
- mode counts: 1..20 flap and torsion modes (the clamped-free roots and the Galerkin
  quadrature are accurate there), 1..200 ONERA elements (:func:`mode_counts`);
- PSD levels and tables: finite and >= 0 everywhere (:func:`psd`);
- gust bands: 0 <= F0 < F1, bins an integer >= 1 or a width that divides the band
  (:func:`band`, :func:`bins_on_band`);
- the time step of a time-domain run (:func:`time_step`), two Nyquist limits:

  * dt <= 1 / (2 f_band): Shinozuka components above 1/(2 dt) alias onto lower
    frequencies, so the record would not have the requested spectrum;
  * dt <= 1 / (2 f_model), f_model the highest frequency in the model (the largest
    coupled natural frequency of the Galerkin blade, or the ONERA lag's rate
    lambda u0 (1 + mu) / b / (2 pi) if that is higher; :func:`highest_frequency_hz`):
    with fewer than two samples per period of its fastest mode the sampled response
    aliases that mode and the linear hold of the input between samples misrepresents
    its forcing. The paper's 1/800 s passes for the default 3 flap + 2 torsion modes
    (highest 185.8 Hz: dt <= 2.69 ms) and for 4 flap modes (350.8 Hz), not for 5
    (579 Hz): raise the sampling with the mode count;
- record lengths: at least one cycle 2 pi / Omega and at least one step
  (:func:`duration`);
- seeds: integers in [0, 2^31 - 1] (jax.random.PRNGKey wraps negatives silently);
- the ``jaxblade variance`` options all at once (:func:`variance_args`).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError

__all__ = [
    "number",
    "numbers",
    "integer",
    "lift_inputs",
    "stream_inputs",
    "lift_cycle_inputs",
    "seed",
    "mode_counts",
    "psd",
    "band",
    "bins_on_band",
    "highest_frequency_hz",
    "time_step",
    "duration",
    "case_time_grid",
    "variance_args",
    "case_args",
    "checkpoint_file",
    "SEED_MAX",
]

SEED_MAX = 2**31 - 1


def _fmt(x):
    return str(x) if isinstance(x, (int, np.integer)) else f"{x:g}"


def _range_text(what, lo, hi, lo_open, hi_open):
    parts = []
    if lo is not None:
        parts.append(f"> {_fmt(lo)}" if lo_open else f">= {_fmt(lo)}")
    if hi is not None:
        parts.append(f"< {_fmt(hi)}" if hi_open else f"<= {_fmt(hi)}")
    return what + (" " + " and ".join(parts) if parts else "")


def number(name, value, *, lo=None, hi=None, lo_open=False, hi_open=False, allowed=None) -> float:
    """``value`` as a float if it is a finite real number in the range, else InputError.

    lo/hi: bounds (closed unless lo_open/hi_open); allowed: the text of the error
    (default: built from the bounds). bool is refused (True is not a number here).
    """
    text = allowed or _range_text("a finite number", lo, hi, lo_open, hi_open)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(name, value, text)
    v = float(value)
    if not math.isfinite(v):
        raise InputError(name, value, text)
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise InputError(name, value, text)
    if hi is not None and (v >= hi if hi_open else v > hi):
        raise InputError(name, value, text)
    return v


def _traced(v) -> bool:
    import jax

    return any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(v))


def numbers(name, values, *, lo=None, hi=None, lo_open=False, hi_open=False, allowed=None):
    """A scalar or array of real numbers, every one finite and in the range (see
    :func:`number`); returned as a float NumPy array. Traced values pass unchecked
    (they were checked where they were made, or cannot be here)."""
    if _traced(values):
        return values
    text = allowed or _range_text("finite numbers", lo, hi, lo_open, hi_open)
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, values, text) from None
    if a.size == 0:
        raise InputError(name, a.tolist(), "at least one value: " + text)
    bad = ~np.isfinite(a)
    if lo is not None:
        bad |= (a <= lo) if lo_open else (a < lo)
    if hi is not None:
        bad |= (a >= hi) if hi_open else (a > hi)
    if np.any(bad):
        i = int(np.flatnonzero(bad.ravel())[0])
        shown = a.item() if a.ndim == 0 else f"{float(a.ravel()[i])!r} at index {i}"
        raise InputError(name, shown, text)
    return a


def lift_inputs(k_omega, *, mu, u0, theta0, b, rho, n_steps, model="onera"):
    """The inputs of the lift comparison (``aero.lift.lift_sweep``, Figs. 4-5; SI):
    k_omega > 0 (-), mu in [0, 1) (-), u0 > 0 (m/s), theta0 in [-pi/4, pi/4] (rad),
    b > 0 (m), rho > 0 (kg/m^3), n_steps an integer in [8, 100000], model "onera" or
    "classical". Traced values pass unchecked."""
    if model not in ("onera", "classical"):
        raise InputError("model", model, "'onera' or 'classical'")
    numbers("k_omega", k_omega, lo=0.0, lo_open=True, allowed="reduced frequencies k_Omega > 0, finite")
    numbers("mu", mu, lo=0.0, hi=1.0, hi_open=True, allowed="a number in [0, 1) (no reversed flow)")
    numbers("u0", u0, lo=0.0, lo_open=True, allowed="a finite speed > 0 (m/s)")
    numbers("theta0", theta0, lo=-math.pi / 4, hi=math.pi / 4, allowed="an angle in [-pi/4, pi/4] rad")
    numbers("b", b, lo=0.0, lo_open=True, allowed="a finite semichord > 0 (m)")
    numbers("rho", rho, lo=0.0, lo_open=True, allowed="a finite air density > 0 (kg/m^3)")
    integer("n_steps", n_steps, lo=8, hi=100_000)


def stream_inputs(*, u0=None, mu=None, omega=None, theta0=None, b=None, rho=None) -> None:
    """The pulsating stream and section of the aero functions (SI; each optional):
    u0 > 0 (m/s), mu in [0, 1) (-), omega > 0 (rad/s), theta0 in [-pi/4, pi/4] (rad),
    b > 0 (m), rho > 0 (kg/m^3); all finite. Traced values pass unchecked."""
    pos = dict(lo=0.0, lo_open=True)
    for name, v, kw, text in (
            ("u0", u0, pos, "a finite speed > 0 (m/s)"),
            ("mu", mu, dict(lo=0.0, hi=1.0, hi_open=True), "a number in [0, 1) (no reversed flow)"),
            ("omega", omega, pos, "a finite pulsation > 0 (rad/s)"),
            ("theta0", theta0, dict(lo=-math.pi / 4, hi=math.pi / 4), "an angle in [-pi/4, pi/4] rad"),
            ("b", b, pos, "a finite semichord > 0 (m)"),
            ("rho", rho, pos, "a finite air density > 0 (kg/m^3)")):
        if v is not None:
            numbers(name, v, allowed=text, **kw)


def lift_cycle_inputs(*, u0, mu, omega, theta0, b, rho) -> None:
    """:func:`stream_inputs`, and theta0 != 0: L/L0 divides by L0 = rho b a0 theta0 u0^2."""
    stream_inputs(u0=u0, mu=mu, omega=omega, theta0=theta0, b=b, rho=rho)
    if not _traced(theta0) and np.any(np.asarray(theta0, dtype=float) == 0):
        raise InputError("theta0", theta0, "a nonzero root pitch (rad): L/L0 divides by L0 = rho b a0 theta0 u0^2")


def integer(name, value, *, lo=None, hi=None, allowed=None) -> int:
    """``value`` as an int if it is an integer (not bool, not float) in [lo, hi]."""
    text = allowed or _range_text("an integer", lo, hi, False, False)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(name, value, text)
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise InputError(name, value, text)
    return v


def seed(value, name="--seed") -> int:
    """A PRNG seed: an integer in [0, 2^31 - 1]."""
    return integer(name, value, lo=0, hi=SEED_MAX)


def mode_counts(n_flap, n_torsion, n_elements=None, *, prefix="--"):
    """Galerkin flap and torsion mode counts in [1, 20], ONERA elements in [1, 200].

    Names are ``{prefix}n-flap`` etc. (the CLI's); pass prefix="" for the API names
    n_flap, n_torsion, n_elements.
    """
    sep = "-" if prefix else "_"
    integer(f"{prefix}n{sep}flap", n_flap, lo=1, hi=20)
    integer(f"{prefix}n{sep}torsion", n_torsion, lo=1, hi=20)
    if n_elements is not None:
        integer(f"{prefix}n{sep}elements", n_elements, lo=1, hi=200)


def psd(values, name="psd") -> np.ndarray:
    """A one-sided PSD (a level or an array, units^2/Hz): finite and >= 0 everywhere.

    Returns it as a float NumPy array. Traced values cannot be checked here: check
    them where they are made, before ``jit``.
    """
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, values, "a PSD level or array of levels >= 0 (units^2/Hz)") from None
    if a.size == 0:
        raise InputError(name, a.tolist(), "at least one PSD value")
    bad = ~np.isfinite(a) | (a < 0)
    if np.any(bad):
        i = int(np.flatnonzero(bad.ravel())[0])
        shown = a.item() if a.ndim == 0 else f"{a.ravel()[i]!r} at index {i}"
        raise InputError(name, shown, "a PSD >= 0 and finite everywhere (units^2/Hz)")
    return a


def band(f0, f1, name="--band-hz"):
    """A frequency band [f0, f1] (Hz) with 0 <= f0 < f1, both finite."""
    ok = all(isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)
             and math.isfinite(x) for x in (f0, f1))
    if not ok or not 0 <= f0 < f1:
        raise InputError(name, (f0, f1), "two finite frequencies 0 <= F0 < F1 (Hz)")
    return float(f0), float(f1)


def bins_on_band(f0, f1, bins=None, bin_width_hz=None, *, names=("--bins", "--bin-width-hz"),
                 default_width_hz=1.0) -> int:
    """The number of Shinozuka bins on [f0, f1]: ``bins`` (an integer in [1, 100000]) or
    the band divided by ``bin_width_hz`` (which must divide it), not both; neither
    gives 1 Hz bins (``default_width_hz``), at least one."""
    f0, f1 = band(f0, f1)
    if bins is not None and bin_width_hz is not None:
        raise InputError(names[1], bin_width_hz, f"either {names[0]} or {names[1]}, not both")
    if bins is not None:
        return integer(names[0], bins, lo=1, hi=100_000)
    if bin_width_hz is not None:
        w = number(names[1], bin_width_hz, lo=0.0, lo_open=True, allowed="a finite bin width > 0 (Hz)")
        n = (f1 - f0) / w
        if round(n) < 1 or abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) > 100_000:
            raise InputError(names[1], bin_width_hz,
                             f"a width dividing the band {f0:g}-{f1:g} Hz into 1 to 100000 bins")
        return int(round(n))
    return max(1, int(round((f1 - f0) / default_width_hz)))


def highest_frequency_hz(case):
    """(f_max in Hz, what it is): the highest frequency in the model of ``case``.

    The largest coupled natural frequency of the Galerkin blade (``case.blade``,
    ``case.sizes``; in vacuo, gravity included) or the ONERA circulation lag's rate
    lambda_l U_max / b / (2 pi), U_max = u0 (1 + mu), whichever is higher. Host side:
    evaluated eagerly on concrete parameters (a few small kernels, no solver compiled).
    InputError if the blade buckles under its own weight (an imaginary frequency).
    """
    from ._jit import jitted
    from .structure import natural_frequencies

    f, _ = jitted(natural_frequencies)(case.blade, case.sizes)  # eager, it would compile its loops per call
    f = np.asarray(f)
    if not np.all(np.isfinite(f)):
        raise InputError("blade", "buckled under gravity (imaginary natural frequency)",
                         "a blade that stands under its own weight (m g R^3 / EI < 7.837)")
    fl = float(case.onera.lam) * float(case.flow.u0) * (1.0 + float(case.flow.mu)) / float(case.blade.b)
    fl /= 2.0 * math.pi
    fs = float(np.max(f))
    if fl > fs:
        return fl, "the ONERA lag rate lambda u0 (1 + mu) / b"
    return fs, f"the highest natural frequency ({case.sizes.n_flap} flap + {case.sizes.n_torsion} torsion modes)"


def time_step(dt, *, f_model_hz=None, f_band_hi_hz=None, name="--dt", model_what="the highest model frequency",
              band_name="the gust band"):
    """Check a time step dt (s): finite, > 0, and within both Nyquist limits,
    dt <= 1/(2 f_band_hi_hz) and dt <= 1/(2 f_model_hz) (either may be None).
    Returns dt as a float."""
    dt = number(name, dt, lo=0.0, lo_open=True, allowed="a finite time step > 0 (s)")
    tol = 1.0 + 1e-12
    if f_band_hi_hz is not None and dt * 2.0 * f_band_hi_hz > tol:
        raise InputError(name, dt, f"a step <= 1/(2 x {f_band_hi_hz:g} Hz) = {0.5 / f_band_hi_hz:.6g} s "
                         f"(the Nyquist limit of {band_name}, up to {f_band_hi_hz:g} Hz)")
    if f_model_hz is not None and dt * 2.0 * f_model_hz > tol:
        raise InputError(name, dt, f"a step <= 1/(2 x {f_model_hz:.6g} Hz) = {0.5 / f_model_hz:.6g} s "
                         f"(two samples per period of {model_what})")
    return dt


def duration(value, *, dt=None, period_s=None, name="--duration") -> float:
    """A record length (s): finite, > 0, at least one step ``dt`` and one cycle
    ``period_s`` = 2 pi / Omega (either may be None)."""
    d = number(name, value, lo=0.0, lo_open=True, allowed="a finite duration > 0 (s)")
    if dt is not None and d < dt * (1.0 - 1e-12):
        raise InputError(name, value, f"a duration >= one step dt = {dt:g} s")
    if period_s is not None and d < period_s * (1.0 - 1e-12):
        raise InputError(name, value, f"a duration >= one cycle 2 pi / Omega = {period_s:.6g} s "
                         "(variances are taken per azimuth over whole cycles)")
    return d


def case_time_grid(case, dt, duration_s=None, *, names=("dt", "duration")):
    """Python-API check of a time-domain run of ``case``: dt within the Nyquist limits of
    the gust band (and of u_eta's band when u_eta is on) and of the model's highest
    frequency; duration_s (if given) at least one step and one cycle. Returns
    (dt, f_model_hz)."""
    g = case.gust
    f_band = float(g.f_hi_hz)
    band_name = "the alpha_G band"
    if float(np.asarray(g.u_eta_rms_ratio)) > 0 and g.u_eta_band_hz > f_band:
        f_band, band_name = float(g.u_eta_band_hz), "the u_eta components"
    number(names[0], dt, lo=0.0, lo_open=True, allowed="a finite time step > 0 (s)")
    f_model, what = highest_frequency_hz(case)
    dt = time_step(dt, f_model_hz=f_model, f_band_hi_hz=f_band, name=names[0], model_what=what,
                   band_name=band_name)
    if duration_s is not None:
        duration(duration_s, dt=dt, period_s=2.0 * math.pi / float(case.flow.omega), name=names[1])
    return dt, f_model


#: Methods of ``jaxblade variance`` that integrate in time with --dt and --duration.
TIME_DOMAIN_METHODS = ("onera-mc",)


def variance_args(args) -> None:
    """Every option of ``jaxblade variance`` (cli/cmd_variance.py), in the CLI's names
    and paper units, checked before any model is built or compiled. The time-step and
    duration checks against the model need the blade and run only for the
    time-domain methods (after the cheap checks have passed; see :func:`case_args`)."""
    g = lambda k, d=None: getattr(args, k, d)  # noqa: E731
    number("--u0", g("u0"), lo=0.0, lo_open=True, allowed="a finite speed > 0 (m/s)")
    number("--mu", g("mu"), lo=0.0, hi=1.0, hi_open=True, allowed="a number in [0, 1) (no reversed flow)")
    number("--omega-hz", g("omega_hz"), lo=0.0, lo_open=True, allowed="a finite frequency > 0 (Hz)")
    number("--theta0-deg", g("theta0_deg"), lo=-45.0, hi=45.0,
           allowed="an angle in [-45, 45] deg (linear aerodynamics)")
    number("--lambda", g("lam"), lo=0.0, lo_open=True, allowed="a finite ONERA lag coefficient > 0")
    number("--psd-deg2-hz", g("psd_deg2_hz"), lo=0.0, allowed="a finite PSD level >= 0 (deg^2/Hz)")
    f0, f1 = g("band_hz", (0.0, 40.0))
    bins_on_band(f0, f1, g("bins"), g("bin_width_hz"))
    number("--u-eta-rms-ratio", g("u_eta_rms_ratio", 0.0), lo=0.0, hi=0.5, allowed="a ratio in [0, 0.5]")
    mode_counts(g("n_flap", 3), g("n_torsion", 2), g("n_elements", 4))
    integer("--azimuth-bins", g("azimuth_bins", 100), lo=4, hi=100_000)
    seed(g("seed", 0))
    method = g("method")
    integer("--realizations", g("realizations", 1), lo=1, hi=10_000_000)
    if g("chunk") is not None:
        integer("--chunk", g("chunk"), lo=1, hi=10_000_000)
    number("--dt", g("dt", 1.0 / 800.0), lo=0.0, lo_open=True, allowed="a finite time step > 0 (s)")
    d = number("--duration", g("duration", 15.0), lo=0.0, lo_open=True, allowed="a finite duration > 0 (s)")
    if method in TIME_DOMAIN_METHODS:
        duration(d, dt=g("dt", 1.0 / 800.0), period_s=1.0 / g("omega_hz"))
        # the band's Nyquist limit now (cheap); the model's in case_args, once the blade is built
        u_eta_on = (g("u_eta_rms_ratio", 0.0) or 0.0) > 0
        from .params import Gust

        f_band = max(f1, Gust.u_eta_band_hz) if u_eta_on else f1
        time_step(g("dt", 1.0 / 800.0), f_band_hi_hz=f_band,
                  band_name="the u_eta components" if u_eta_on and f_band > f1 else "the alpha_G band")
    if g("resume", False) and not g("checkpoint"):
        raise InputError("--resume", True, "--resume together with --checkpoint FILE (the run to continue)")
    if g("checkpoint"):
        checkpoint_file(g("checkpoint"), resume=g("resume", False))
    if g("single_record", False) and method != "onera-mc":
        raise InputError("--single-record", True, "only with --method onera-mc")
    if g("checkpoint") and method != "onera-mc":
        raise InputError("--checkpoint", g("checkpoint"), "only with --method onera-mc")
    if g("u_eta_rms_ratio", 0.0) > 0 and method == "classical-exact":
        raise InputError("--u-eta-rms-ratio", g("u_eta_rms_ratio"),
                         "0 with --method classical-exact (random coefficients are not periodic; use classical-tf)")


def checkpoint_file(path, *, resume=False, name="--checkpoint") -> None:
    """A Monte Carlo checkpoint path: its directory exists (the file is written after
    every chunk, so a bad path would fail only after the first chunk's work), and with
    ``resume`` an existing file is a readable checkpoint (a NumPy .npz archive with a
    run fingerprint; whether it is of the same run is the solver's check)."""
    import os
    import zipfile

    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise InputError(name, path, "a file in an existing directory")
    if os.path.isdir(path):
        raise InputError(name, path, "a file, not a directory")
    if resume and os.path.exists(path):
        try:
            with np.load(path, allow_pickle=False) as st:
                ok = hasattr(st, "files") and "fingerprint" in st.files
        except (OSError, ValueError, EOFError, zipfile.BadZipFile):
            ok = False
        if not ok:
            raise InputError(name, path, "a checkpoint written by jaxblade variance --method onera-mc "
                             "(this file is not one)")


def case_args(case, args) -> None:
    """The checks of ``jaxblade variance`` that need the built case: --dt against the
    gust band's and the model's Nyquist limits for the time-domain methods."""
    if getattr(args, "method", None) in TIME_DOMAIN_METHODS:
        case_time_grid(case, args.dt, args.duration, names=("--dt", "--duration"))
