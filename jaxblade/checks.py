"""The one family of input checks, shared by the parameter pytrees, the core's entry
points, the Python API and the CLI (issue 10).

Every function here runs on the host, on concrete values, before anything is traced
or compiled, and raises :class:`jaxblade.errors.InputError` naming the parameter, the
value and what is allowed. The CLI prints that as one line and exits 2. Traced values
(inside ``jit``/``vmap``/``grad``) pass unchecked where a function says so: they were
checked where they were made, or cannot be.

What is checked and why:

- numbers: finite (no NaN, no infinity) and in range (:func:`number`, :func:`integer`,
  :func:`numbers`; options: :func:`optional_integer`, :func:`choice`, :func:`flag`);
- the leaves of the parameter pytrees (:func:`leaf`, :func:`count`; used by
  :mod:`jaxblade.params` at construction): a concrete scalar or array, finite and in
  range; a tracer passes; :func:`scalar` is a leaf that must be a scalar;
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
- Monte Carlo checkpoint files (:func:`checkpoint_file`).

The CLI's own checks (option names such as ``--dt``, combinations of options) are in
:mod:`jaxblade.cli.checks`, built from these.
"""

from __future__ import annotations

import io
import math
import os
import zipfile

import jax
import numpy as np

from . import jax_config  # noqa: F401  (float64 before any of our computations)
from .errors import InputError
from .files import output_target, read_input

__all__ = [
    "number",
    "numbers",
    "integer",
    "optional_integer",
    "choice",
    "flag",
    "traced",
    "concrete",
    "shown",
    "leaf",
    "scalar",
    "count",
    "lift_inputs",
    "stream_inputs",
    "lift_cycle_inputs",
    "seed",
    "mode_counts",
    "psd",
    "band",
    "bins_on_band",
    "time_step",
    "duration",
    "checkpoint_file",
    "output_path",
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


def traced(tree) -> bool:
    """Whether any leaf of ``tree`` is a JAX tracer (inside jit, vmap, grad, ...)."""
    return any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(tree))


def concrete_values(tree):
    """``tree`` with each traced leaf replaced by the value its trace carries (forward or
    reverse mode over concrete inputs: the primal), or None where some leaf has none
    (under jit or vmap). For host-side choices (static sizes) that depend on traced
    parameters, made the same as for the concrete call."""
    leaves, treedef = jax.tree_util.tree_flatten(tree)
    out = []
    for x in leaves:
        if isinstance(x, jax.core.Tracer):
            x = x.to_concrete_value()
            if x is None:
                return None
        out.append(x)
    return jax.tree_util.tree_unflatten(treedef, out)


def numbers(name, values, *, lo=None, hi=None, lo_open=False, hi_open=False, allowed=None):
    """A scalar or array of real numbers, every one finite and in the range (see
    :func:`number`); returned as a float NumPy array. Traced values pass unchecked
    (they were checked where they were made, or cannot be here)."""
    if traced(values):
        return values
    text = allowed or _range_text("finite numbers", lo, hi, lo_open, hi_open)
    if isinstance(values, (bool, np.bool_)) or np.asarray(values).dtype.kind == "b":
        raise InputError(name, values, text)  # True is not a number here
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
    """The inputs of the lift comparison (``analysis.lift.lift_sweep``, Figs. 4-5; SI):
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
    if not traced(theta0) and np.any(np.asarray(theta0, dtype=float) == 0):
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


def optional_integer(name, value, *, lo=None, hi=None, allowed=None):
    """None, or an integer as :func:`integer`."""
    return None if value is None else integer(name, value, lo=lo, hi=hi, allowed=allowed)


def choice(name, value, choices):
    """``value`` if it is one of ``choices`` (strings compared exactly)."""
    if not isinstance(value, str) or value not in choices:
        raise InputError(name, value, "one of " + ", ".join(repr(c) for c in choices))
    return value


def flag(name, value) -> bool:
    """A bool (True or False; not 0/1 or a string)."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(name, value, "True or False")
    return bool(value)


# ------------------------------------------------------------ the parameter pytrees' leaves


def concrete(v):
    """``v`` as a float NumPy array if it is a concrete real number or array, else None
    (a tracer, a bool, anything not numeric)."""
    if isinstance(v, jax.core.Tracer) or isinstance(v, (bool, np.bool_)):
        return None
    if isinstance(v, (int, float, np.integer, np.floating)):
        return np.asarray(v, dtype=float)
    if isinstance(v, (np.ndarray, jax.Array)):
        try:
            a = np.asarray(v)
        except Exception:  # noqa: BLE001 - not materializable (a deleted buffer, ...): not concrete
            return None
        if a.dtype.kind in "fiu":
            return a.astype(float)
    return None


def shown(v):
    """A value as an error message shows it: a Python scalar or a nested list."""
    try:
        a = np.asarray(v)
    except Exception:  # noqa: BLE001 - not array-like: show it as it is
        return v
    if a.dtype.kind not in "biufc":
        return v
    return a.item() if a.ndim == 0 else a.tolist()


def leaf(name, value, *, lo=None, hi=None, lo_open=False, hi_open=False, allowed=None) -> None:
    """A physical leaf of a parameter pytree (a scalar or an array): real, finite and
    within [lo, hi] (open ends with lo_open/hi_open) everywhere. ``name`` is as the
    user wrote it (``"Blade.e"``). A tracer passes (it is checked where it was made);
    a bool, a string, None or a complex value is refused."""
    if isinstance(value, jax.core.Tracer):
        return
    a = concrete(value)
    text = allowed or _range_text("a finite number", lo, hi, lo_open, hi_open)
    if a is None and isinstance(value, (list, tuple)):  # a pytree leaf is a number or an array, never a list
        text += f", as a number or a NumPy/JAX array (this is a Python {type(value).__name__})"
    if a is None or not np.all(np.isfinite(a)):
        raise InputError(name, shown(value), text)
    bad = np.zeros(a.shape, bool)
    if lo is not None:
        bad |= (a <= lo) if lo_open else (a < lo)
    if hi is not None:
        bad |= (a >= hi) if hi_open else (a > hi)
    if np.any(bad):
        raise InputError(name, shown(value), text)


def scalar(name, value, **kw) -> None:
    """:func:`leaf` (real, finite, in range; keywords as there; a tracer passes) for a
    value that must be a scalar (a PSD level, an rms): an array is refused."""
    leaf(name, value, **kw)
    if not traced(value) and np.ndim(value) != 0:
        raise InputError(name, shown(value), "a scalar: " + kw.get("allowed", "a number"))


def count(name, value, lo, hi) -> int:
    """A size of a parameter pytree (a static field): an integer in [lo, hi]."""
    return integer(name, value, lo=lo, hi=hi, allowed=f"an integer in [{lo}, {hi}]")


def seed(value, name: str) -> int:
    """A PRNG seed: an integer in [0, 2^31 - 1]."""
    return integer(name, value, lo=0, hi=SEED_MAX)


def mode_counts(n_flap, n_torsion, n_elements=None, *, prefix: str):
    """Galerkin flap and torsion mode counts in [1, 20], ONERA elements in [1, 200].

    Names are ``{prefix}n-flap`` etc. with prefix="--" (the CLI's), ``n_flap``,
    ``n_torsion``, ``n_elements`` with prefix="" (the API's).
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
        shown = a.item() if a.ndim == 0 else f"{float(a.ravel()[i])!r} at index {i}"
        raise InputError(name, shown, "a PSD >= 0 and finite everywhere (units^2/Hz)")
    return a


def band(f0, f1, name: str):
    """A frequency band [f0, f1] (Hz) with 0 <= f0 < f1, both finite."""
    ok = all(isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)
             and math.isfinite(x) for x in (f0, f1))
    if not ok or not 0 <= f0 < f1:
        raise InputError(name, (f0, f1), "two finite frequencies 0 <= F0 < F1 (Hz)")
    return float(f0), float(f1)


def bins_on_band(f0, f1, bins=None, bin_width_hz=None, *, names: tuple, default_width_hz=1.0) -> int:
    """The number of Shinozuka bins on [f0, f1]: ``bins`` (an integer in [1, 100000], or
    "auto": returned as it is, the program's non-uniform bins) or the band divided by
    ``bin_width_hz`` (which must divide it), not both; neither gives 1 Hz bins
    (``default_width_hz``), at least one. ``names``: the names of (the band, bins,
    bin_width_hz) in the caller's vocabulary."""
    f0, f1 = band(f0, f1, names[0])
    names = names[1:]
    if bins is not None and bin_width_hz is not None:
        raise InputError(names[1], bin_width_hz, f"either {names[0]} or {names[1]}, not both")
    if isinstance(bins, str) and bins == "auto":
        return bins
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


def time_step(dt, *, f_model_hz=None, f_band_hi_hz=None, name: str, model_what="the highest model frequency",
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


def duration(value, *, dt=None, period_s=None, name: str) -> float:
    """A record length (s): finite, > 0, at least one step ``dt`` and one cycle
    ``period_s`` = 2 pi / Omega (either may be None)."""
    d = number(name, value, lo=0.0, lo_open=True, allowed="a finite duration > 0 (s)")
    if dt is not None and d < dt * (1.0 - 1e-12):
        raise InputError(name, value, f"a duration >= one step dt = {dt:g} s")
    if period_s is not None and d < period_s * (1.0 - 1e-12):
        raise InputError(name, value, f"a duration >= one cycle 2 pi / Omega = {period_s:.6g} s "
                         "(variances are taken per azimuth over whole cycles)")
    return d


def checkpoint_file(path, *, resume=False, name="checkpoint") -> str:
    """A Monte Carlo checkpoint path: its directory exists (the file is written after
    every chunk, so a bad path would fail only after the first chunk's work), and with
    ``resume`` an existing file is a readable checkpoint (a NumPy .npz archive with a
    run fingerprint; whether it is of the same run is the solver's check)."""
    if not isinstance(path, (str, os.PathLike)):
        raise InputError(name, path, "a file path (str or os.PathLike)")
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise InputError(name, path, "a file in an existing directory")
    if os.path.isdir(path):
        raise InputError(name, path, "a file, not a directory")
    output_target(path, name=name)  # the run's writes replace it: never a device or a FIFO
    if resume and os.path.exists(path):
        raw = read_input(path, name=name, what="checkpoint file")  # regular files only, size limited
        try:
            with np.load(io.BytesIO(raw), allow_pickle=False) as st:
                ok = hasattr(st, "files") and "fingerprint" in st.files
        except (OSError, ValueError, EOFError, zipfile.BadZipFile):
            ok = False
        if not ok:
            raise InputError(name, path, "a checkpoint written by the onera-mc method (this file is not one)")
    return str(path)


#: Where no output may go: the kernel's virtual file systems.
_VIRTUAL_ROOTS = ("/proc", "/sys")


def _writable_dir(d) -> bool:
    """Whether a file can be created in the directory d (tried: permission bits do not
    tell for root or a read-only mount)."""
    import tempfile

    try:
        with tempfile.NamedTemporaryFile(dir=d, prefix=".jaxblade-probe-"):
            return True
    except OSError:
        return False


def output_path(path, *, name, kind="file", suffixes=None) -> str:
    """An output path, checked before any computation: a non-empty path, not under
    /proc or /sys; ``kind`` "file": a new path or a regular file (never a directory, a
    device, a FIFO, a socket or a link to one: :func:`jaxblade.files.output_target`),
    in an existing directory where a file can be created, its extension one of
    ``suffixes`` (e.g. (".csv",); None: any); "dir": not an existing file, and either
    an existing writable directory or one that can be made (its nearest existing
    parent a writable directory). InputError naming ``name`` otherwise. Returns the
    path."""
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InputError(name, path, "a file path (a non-empty string)")
    a = os.path.realpath(os.path.abspath(path))
    if any(a == r or a.startswith(r + os.sep) for r in _VIRTUAL_ROOTS):
        raise InputError(name, str(path), "a path outside /proc and /sys (kernel file systems)")
    if kind == "dir":
        if os.path.exists(a) and not os.path.isdir(a):
            raise InputError(name, str(path), "a directory (this is an existing file)")
        d = a
        while not os.path.exists(d):
            d = os.path.dirname(d)
        if not os.path.isdir(d):
            raise InputError(name, str(path), f"a directory that can be made ({d} is a file)")
        if not _writable_dir(d):
            raise InputError(name, str(path), f"a writable directory ({d} is not writable)")
        return str(path)
    if os.path.isdir(a):
        raise InputError(name, str(path), "a file, not a directory")
    output_target(path, name=name)
    if suffixes is not None and os.path.splitext(str(path))[1].lower() not in suffixes:
        raise InputError(name, str(path), f"a file name ending in {' or '.join(suffixes)} (the formats written)")
    d = os.path.dirname(a)
    if not os.path.isdir(d):
        raise InputError(name, str(path), "a file in an existing directory")
    if not _writable_dir(d):
        raise InputError(name, str(path), f"a file in a writable directory ({d} is not writable)")
    return str(path)


def bin_edges(name, edges, n_bins, f_lo_hz, f_hi_hz=None) -> tuple:
    """``edges`` checked: a tuple of n_bins + 1 finite, strictly increasing frequencies
    (Hz) from f_lo_hz (to f_hi_hz where given), else InputError naming ``name``."""
    e = np.asarray(edges, dtype=float) if isinstance(edges, tuple) else None
    if e is None or e.ndim != 1 or e.size != int(n_bins) + 1 or not np.all(np.isfinite(e)) \
            or np.any(np.diff(e) <= 0) or e[0] != float(f_lo_hz) or (f_hi_hz is not None and e[-1] != float(f_hi_hz)):
        raise InputError(name, edges if e is None else f"{e.size} edges",
                         f"None (uniform bins) or a tuple of n_bins + 1 = {int(n_bins) + 1} strictly increasing bin "
                         f"edges (Hz) from {float(f_lo_hz):g}" + ("" if f_hi_hz is None else f" to {float(f_hi_hz):g}"))
    return edges
