"""Case files: one TOML file per figure of the paper, and users' own cases.

A case file has these tables (all optional but ``[figure]``):

    [figure]  number (int), title (str), kind (str: see KINDS)
    [flow]    u0_m_s, mu, omega_hz, theta0_deg, k_omega, rho_kg_m3
    [blade]   n_flap, n_torsion, n_elements, and either the paper's blade:
              preset = "tang-dowell-1995", calibrated (bool), centroid ("ahead" | "aft")
              (or the older raw (bool) = not calibrated), or a blade of one's own (SI):
              span_m, semichord_m, EI_N_m2, GJ_N_m2, mass_kg_m, inertia_kg_m (about the
              elastic axis, per length), cg_ahead_of_ea_m, ea_aft_of_midchord (semichords),
              root ("clamped" | "spring", with root_spring_N_m_rad), gravity_m_s2
              (default 0), damping_ratio (a number or one per Galerkin coordinate)
    [blade.stations]  r_over_R (increasing, 0 to 1) and any of EI_N_m2, GJ_N_m2,
              mass_kg_m, inertia_kg_m, cg_ahead_of_ea_m, semichord_m,
              ea_aft_of_midchord as tables of the same length
    [onera]   lambda, a0, delta, s, apparent_mass_at ("quarter-chord" | "midchord")
    [gust]    psd_deg2_hz, band_hz = [f0, f1], bins, u_eta_rms_ratio, spectrum ("flat" |
              "dryden" | "von-karman" | "table"), sigma_m_s, length_scale_m (dryden,
              von-karman), table (a file of rows "f_hz G" of w_G in (m/s)^2/Hz,
              relative to the case file),
              psd_convention ("one-sided-per-hz" | "two-sided-per-rad-s" | "paper")
    [classical] gust_force ("u-u0" | "u2"), lift_slope_per_rad (the circulatory lift
              slope, default 2 pi)
    [rotor]   the blade rotating (absent: the paper's nonrotating blade): speed_rad_s or
              rpm (one of them, required), hub_radius_m (default 0), advance_ratio,
              inflow_ratio or thrust_coefficient (not both), collective_deg,
              cyclic_deg = [theta_1c, theta_1s], turbulence ("body-fixed" |
              "rotational"), sigma_m_s, length_scale_m, field_spectrum ("von-karman" |
              "dryden"); a rotor's blade has no gravity unless [blade] gravity_m_s2 says so
    [run]     methods (list), realizations, duration_s, dt_s, seed, azimuth_bins
    [sweep]   parameter (str), values (list of numbers)   -- one curve per value
    [lift]    k_min, k_max, k_points, tau_max, n_tau, lambdas, statistic
    [quick]   any [run] / [lift] key, bins, or sweep_values: the smaller sizes of --quick

Values are in the paper's units (m/s, Hz, deg, deg^2/Hz), the blade's in SI. The
[figure] table is needed by ``jaxblade run`` only (a case for ``--case`` has none). Reading is strict: an
unknown table or key, a wrong type or a value out of range raises CaseFileError
naming the key and the file. :func:`to_case` turns a read case into the
:class:`jaxblade.Case` (SI) and :func:`variance_options` its [run] table into the
options of :func:`jaxblade.variance`.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

import numpy as np

from .api import default_case
from .errors import InputError
from .files import read_toml
from .params import APPARENT_MASS_AT, FIELD_SPECTRA, GUST_FORCES, PSD_CONVENTIONS, ROTOR_TURBULENCE, Blade, Case, Rotor
from .turbulence.spectra import ALPHA_SPECTRA, alpha_spectrum_fields, read_table
from .units import deg2_per_hz_to_rad2_per_hz

KINDS = ("lift-history", "lift-sweep", "step-response", "gust-psd", "variance", "u-eta-spectrum")
#: the variance methods of jaxblade.variance, and "onera-mc-single" (onera-mc with one record)
METHODS = ("classical-tf", "classical-exact", "onera-exact", "onera-mc", "onera-mc-single", "onera-superposed")
#: The most values of one sweep (each is a run of every method).
MAX_SWEEP_VALUES = 1000
SWEEP_PARAMETERS = ("mu", "theta0_deg", "u_eta_rms_ratio", "lambda", "k_omega")


class CaseFileError(InputError):
    """A case file's key is unknown, of the wrong type or out of range."""

    def __init__(self, path, key, value, allowed):
        super().__init__(key, value, allowed, where=str(path))


@dataclass(frozen=True)
class _Spec:
    kind: str  # "float", "int", "bool", "str", "floats", "strs", "pair", "two"
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    choices: tuple | None = None

    def check(self, path, key, v):
        def bad(allowed):
            raise CaseFileError(path, key, v, allowed)

        k = self.kind
        if k == "table":
            if not isinstance(v, dict):
                bad("a table of keys")
            return v
        if k == "floats" and isinstance(v, (int, float)) and not isinstance(v, bool):
            v = [v]  # one number for a list of one per mode: the same number for every one
        if k == "bool":
            if not isinstance(v, bool):
                bad("true or false")
            return v
        if k == "str":
            if not isinstance(v, str):
                bad("a string" + (f" in {list(self.choices)}" if self.choices else ""))
            if self.choices and v not in self.choices:
                bad(f"one of {list(self.choices)}")
            return v
        if k == "strs":
            if not isinstance(v, list) or not all(isinstance(x, str) for x in v) or not v:
                bad(f"a non-empty list of strings from {list(self.choices)}")
            for x in v:
                if self.choices and x not in self.choices:
                    bad(f"a list of names from {list(self.choices)}")
            return list(v)
        if k == "int":
            if isinstance(v, bool) or not isinstance(v, int):
                bad(self._range_text("an integer"))
            self._range(bad, v, "an integer")
            return v
        if k == "float":
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                bad(self._range_text("a finite number"))
            self._range(bad, v, "a finite number")
            return float(v)
        if k in ("floats", "pair", "two"):
            ok = isinstance(v, list) and v and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)
            if not ok or (k in ("pair", "two") and len(v) != 2):
                bad(self._range_text("a list of two finite numbers") if k != "floats"
                    else "a non-empty list of finite numbers")
            for x in v:
                self._range(bad, x, "numbers")
            if k == "pair" and not v[1] > v[0]:
                bad("[low, high] with high > low")
            return [float(x) for x in v]
        raise AssertionError(k)

    def _range_text(self, what):
        parts = []
        if self.lo is not None:
            parts.append(f"> {self.lo}" if self.lo_open else f">= {self.lo}")
        if self.hi is not None:
            parts.append(f"<= {self.hi}")
        return what + (" " + " and ".join(parts) if parts else "")

    def _range(self, bad, x, what):
        if self.lo is not None and (x <= self.lo if self.lo_open else x < self.lo):
            bad(self._range_text(what))
        if self.hi is not None and x > self.hi:
            bad(self._range_text(what))


_POS = dict(lo=0.0, lo_open=True)
_RUN = {
    "methods": _Spec("strs", choices=METHODS),
    "realizations": _Spec("int", lo=1, hi=10_000_000),
    "duration_s": _Spec("float", lo=0.0, lo_open=True, hi=3600.0),
    "dt_s": _Spec("float", lo=0.0, lo_open=True, hi=0.1),
    "seed": _Spec("int", lo=0, hi=2**31 - 1),
    "azimuth_bins": _Spec("int", lo=4, hi=10_000),
}
_LIFT = {
    "k_min": _Spec("float", **_POS),
    "k_max": _Spec("float", **_POS),
    "k_points": _Spec("int", lo=2, hi=10_000),
    "tau_max": _Spec("float", **_POS),
    "n_tau": _Spec("int", lo=2, hi=1_000_000),
    "lambdas": _Spec("floats", lo=0.0, lo_open=True),
    "statistic": _Spec("str", choices=("mean", "rms", "amplitude")),
}
SCHEMA: dict[str, dict[str, _Spec]] = {
    "figure": {
        "number": _Spec("int", lo=1, hi=99),
        "title": _Spec("str"),
        "kind": _Spec("str", choices=KINDS),
        "paper": _Spec("str"),
    },
    "flow": {
        "u0_m_s": _Spec("float", **_POS),
        "mu": _Spec("float", lo=0.0, hi=0.99),
        "omega_hz": _Spec("float", **_POS),
        "theta0_deg": _Spec("float", lo=-45.0, hi=45.0),
        "k_omega": _Spec("float", **_POS),
        "rho_kg_m3": _Spec("float", **_POS),
    },
    "blade": {
        "raw": _Spec("bool"),
        "centroid": _Spec("str", choices=("ahead", "aft")),
        "n_flap": _Spec("int", lo=1, hi=20),
        "n_torsion": _Spec("int", lo=1, hi=20),
        "n_elements": _Spec("int", lo=1, hi=200),
        "preset": _Spec("str", choices=("tang-dowell-1995",)),
        "calibrated": _Spec("bool"),
        "span_m": _Spec("float", **_POS),
        "semichord_m": _Spec("float", **_POS),
        "EI_N_m2": _Spec("float", **_POS),
        "GJ_N_m2": _Spec("float", **_POS),
        "mass_kg_m": _Spec("float", **_POS),
        "inertia_kg_m": _Spec("float", **_POS),
        "cg_ahead_of_ea_m": _Spec("float"),
        "ea_aft_of_midchord": _Spec("float", lo=-0.999, hi=0.999),
        "root": _Spec("str", choices=("clamped", "spring")),
        "root_spring_N_m_rad": _Spec("float", **_POS),
        "gravity_m_s2": _Spec("float"),
        "damping_ratio": _Spec("floats", lo=0.0, hi=0.999),
        "stations": _Spec("table"),
    },
    "onera": {
        "lambda": _Spec("float", **_POS),
        "a0": _Spec("float", **_POS),
        "delta": _Spec("float"),
        "s": _Spec("float"),
        "apparent_mass_at": _Spec("str", choices=APPARENT_MASS_AT),
    },
    "gust": {
        "psd_deg2_hz": _Spec("float", lo=0.0),
        "band_hz": _Spec("pair", lo=0.0),
        "bins": _Spec("int", lo=1, hi=100_000),
        "u_eta_rms_ratio": _Spec("float", lo=0.0, hi=0.5),
        "spectrum": _Spec("str", choices=ALPHA_SPECTRA),
        "sigma_m_s": _Spec("float", **_POS),
        "length_scale_m": _Spec("float", **_POS),
        "table": _Spec("str"),
        "psd_convention": _Spec("str", choices=PSD_CONVENTIONS),
    },
    "classical": {"gust_force": _Spec("str", choices=GUST_FORCES), "lift_slope_per_rad": _Spec("float", **_POS)},
    "rotor": {
        "speed_rad_s": _Spec("float", lo=0.0),
        "rpm": _Spec("float", lo=0.0),
        "hub_radius_m": _Spec("float", lo=0.0),
        "advance_ratio": _Spec("float", lo=0.0, hi=1.0),
        "inflow_ratio": _Spec("float", lo=-1.0, hi=1.0),
        "thrust_coefficient": _Spec("float", lo=0.0, hi=0.1),
        "collective_deg": _Spec("float", lo=-45.0, hi=45.0),
        "cyclic_deg": _Spec("two", lo=-45.0, hi=45.0),
        "turbulence": _Spec("str", choices=ROTOR_TURBULENCE),
        "sigma_m_s": _Spec("float", lo=0.0),
        "length_scale_m": _Spec("float", **_POS),
        "field_spectrum": _Spec("str", choices=FIELD_SPECTRA),
    },
    "run": _RUN,
    "sweep": {
        "parameter": _Spec("str", choices=SWEEP_PARAMETERS),
        "values": _Spec("floats"),
    },
    "lift": _LIFT,
    "quick": {**_RUN, **_LIFT, "sweep_values": _Spec("floats"), "bins": _Spec("int", lo=1, hi=100_000)},
}

DEFAULTS = {
    "flow": {"u0_m_s": 23.0, "mu": 0.1, "omega_hz": 8.0, "theta0_deg": 0.0},
    "blade": {"raw": False, "centroid": "ahead", "n_flap": 3, "n_torsion": 2, "n_elements": 4},
    "onera": {"lambda": 0.15, "a0": 5.9, "delta": 3.245, "s": 5.16, "apparent_mass_at": "quarter-chord"},
    "gust": {"psd_deg2_hz": 0.0027, "band_hz": [0.0, 40.0], "bins": 40, "u_eta_rms_ratio": 0.0,
             "psd_convention": "one-sided-per-hz", "spectrum": "flat"},
    "classical": {"gust_force": "u-u0"},
    "run": {"methods": ["classical-exact"], "realizations": 512, "duration_s": 15.0, "dt_s": 1.0 / 800.0,
            "seed": 0, "azimuth_bins": 100},
    "lift": {"k_min": 0.01, "k_max": 1.0, "k_points": 60, "tau_max": 60.0, "n_tau": 601,
             "lambdas": [0.15, 0.3], "statistic": "mean"},
}


#: the explicit blade's keys (SI) -> the Blade field they set (the section keys may be tables)
BLADE_KEYS = {"span_m": "R", "semichord_m": "b", "EI_N_m2": "EI", "GJ_N_m2": "GJ", "mass_kg_m": "m",
              "inertia_kg_m": "I", "cg_ahead_of_ea_m": "e", "ea_aft_of_midchord": "a"}
#: the keys [blade.stations] may hold, besides r_over_R
STATION_KEYS = ("EI_N_m2", "GJ_N_m2", "mass_kg_m", "inertia_kg_m", "cg_ahead_of_ea_m", "semichord_m",
                "ea_aft_of_midchord")
_BLADE_EXTRA = ("root", "root_spring_N_m_rad", "gravity_m_s2", "damping_ratio", "stations")
_PRESET_KEYS = ("raw", "centroid", "preset", "calibrated")


def _check_blade(path, blade: dict) -> None:
    """The [blade] table's rules across keys: the paper's blade or one's own, each section
    value given once (a number or a station table), the stations increasing over [0, 1]."""
    own = [k for k in (*BLADE_KEYS, *_BLADE_EXTRA) if k in blade]
    if not own:
        return
    paper = [k for k in _PRESET_KEYS if k in blade]
    if paper:
        raise CaseFileError(path, f"blade.{paper[0]}", blade[paper[0]],
                            f"no preset/raw/centroid key beside an explicit blade (blade.{own[0]} is given)")
    st = blade.get("stations", {})
    for key, v in st.items():
        name = f"blade.stations.{key}"
        if key != "r_over_R" and key not in STATION_KEYS:
            raise CaseFileError(path, name, v, f"one of the keys {['r_over_R', *STATION_KEYS]}")
        if key == "ea_aft_of_midchord":  # the scalar key's range, per station
            spec = _Spec("floats", lo=-0.999, hi=0.999)
        else:
            spec = _Spec("floats", lo=None if key == "cg_ahead_of_ea_m" else 0.0, lo_open=key != "r_over_R")
        st[key] = spec.check(path, name, v)
    if st:
        if "r_over_R" not in st:
            raise CaseFileError(path, "blade.stations.r_over_R", None, "the stations x/R of the tables (required)")
        r = np.asarray(st["r_over_R"])
        if r.size < 2 or r[0] != 0.0 or r[-1] != 1.0 or np.any(np.diff(r) <= 0):
            raise CaseFileError(path, "blade.stations.r_over_R", st["r_over_R"],
                                "at least two stations, strictly increasing from 0 to 1")
        for key, v in st.items():
            if len(v) != r.size:
                raise CaseFileError(path, f"blade.stations.{key}", v, f"one value per station ({r.size})")
    for key in BLADE_KEYS:
        if key in blade and key in st:
            raise CaseFileError(path, f"blade.stations.{key}", st[key], f"either blade.{key} or a station table")
        if key not in blade and key not in st:
            raise CaseFileError(path, f"blade.{key}", None, "a value (required for an explicit blade)")
    root = blade.get("root", "clamped")
    if (root == "spring") != ("root_spring_N_m_rad" in blade):
        raise CaseFileError(path, "blade.root_spring_N_m_rad", blade.get("root_spring_N_m_rad"),
                            'a root spring with root = "spring", and none with root = "clamped"')


def parse_case(data: dict, path="<case>", quick: bool = False, figure: bool = True) -> dict:
    """Validate a parsed TOML dict; return it with defaults filled (and --quick applied).
    figure: whether the [figure] table is required (``jaxblade run``; a case for
    ``--case`` needs none)."""
    if not isinstance(data, dict):
        raise CaseFileError(path, "<top>", type(data).__name__, "a TOML table")
    out: dict = {}
    for section, table in data.items():
        if section not in SCHEMA:
            raise CaseFileError(path, f"[{section}]", "(table)", f"one of the tables {sorted(SCHEMA)}")
        if not isinstance(table, dict):
            raise CaseFileError(path, f"[{section}]", table, "a table of keys")
        spec = SCHEMA[section]
        out[section] = {}
        for key, v in table.items():
            if key not in spec:
                raise CaseFileError(path, f"{section}.{key}", v, f"one of the keys {sorted(spec)}")
            out[section][key] = spec[key].check(path, f"{section}.{key}", v)
    if not figure and "figure" not in out:
        out["figure"] = {"kind": "variance", "number": 0, "title": ""}
    if "figure" not in out or "kind" not in out["figure"]:
        raise CaseFileError(path, "figure.kind", None, f"one of {list(KINDS)} (required)")
    _check_blade(path, out.get("blade", {}))
    _check_rotor(path, out.get("rotor"))
    for section, d in DEFAULTS.items():
        merged = dict(d)
        merged.update(out.get(section, {}))
        out[section] = merged
    if "sweep" in out and set(out["sweep"]) != {"parameter", "values"}:
        raise CaseFileError(path, "sweep", sorted(out["sweep"]), "both sweep.parameter and sweep.values")
    if "sweep" in out and len(out["sweep"]["values"]) > MAX_SWEEP_VALUES:  # one run per value (issue 21)
        raise CaseFileError(path, "sweep.values", f"{len(out['sweep']['values'])} values",
                            f"at most {MAX_SWEEP_VALUES} values (one run each)")
    if "k_omega" in out["flow"] and "omega_hz" in data.get("flow", {}):
        raise CaseFileError(path, "flow.k_omega", out["flow"]["k_omega"], "either flow.omega_hz or flow.k_omega")
    if "k_omega" in out["flow"] and "semichord_m" in out["blade"].get("stations", {}):
        raise CaseFileError(path, "flow.k_omega", out["flow"]["k_omega"],
                            "flow.omega_hz with a semichord table (k_omega = Omega b / u0 needs one semichord)")
    _check_gust_keys(path, data.get("gust", {}), out["gust"]["spectrum"])
    if quick and "quick" in out:
        for key, v in out["quick"].items():
            if key == "sweep_values":
                if "sweep" not in out:
                    raise CaseFileError(path, "quick.sweep_values", v, "a [sweep] table to shorten")
                out["sweep"]["values"] = v
            elif key == "bins":
                out["gust"]["bins"] = v
            elif key in _RUN:
                out["run"][key] = v
            else:
                out["lift"][key] = v
    lift = out["lift"]
    if not lift["k_max"] > lift["k_min"]:
        raise CaseFileError(path, "lift.k_max", lift["k_max"], f"a value above lift.k_min = {lift['k_min']}")
    return out


def _check_rotor(path, rotor) -> None:
    """The [rotor] table's rules across keys: its speed given once (speed_rad_s or rpm),
    the inflow given once (inflow_ratio or thrust_coefficient) if at all."""
    if rotor is None:
        return
    speed = [k for k in ("speed_rad_s", "rpm") if k in rotor]
    if len(speed) != 1:
        raise CaseFileError(path, "rotor.speed_rad_s", [rotor[k] for k in speed] or None,
                            "the rotation speed, once: rotor.speed_rad_s or rotor.rpm (required)")
    if "inflow_ratio" in rotor and "thrust_coefficient" in rotor:
        raise CaseFileError(path, "rotor.thrust_coefficient", rotor["thrust_coefficient"],
                            "either rotor.inflow_ratio or rotor.thrust_coefficient (momentum theory), not both")


def rotor_of(rotor: dict, path="<case>") -> Rotor:
    """The :class:`jaxblade.Rotor` (SI) of a read [rotor] table (:func:`parse_case`);
    a value the Rotor refuses is a CaseFileError naming the file."""
    speed = rotor["speed_rad_s"] if "speed_rad_s" in rotor else rotor["rpm"] * 2 * math.pi / 60
    c, s = rotor.get("cyclic_deg", [0.0, 0.0])
    fields = dict(speed=speed, hub_radius=rotor.get("hub_radius_m", 0.0),
                  advance_ratio=rotor.get("advance_ratio", 0.0), inflow_ratio=rotor.get("inflow_ratio", 0.0),
                  thrust_coefficient=rotor.get("thrust_coefficient"),
                  collective=math.radians(rotor.get("collective_deg", 0.0)), cyclic_cos=math.radians(c),
                  cyclic_sin=math.radians(s), sigma_w=rotor.get("sigma_m_s", 0.0),
                  turbulence=rotor.get("turbulence", "body-fixed"),
                  field_spectrum=rotor.get("field_spectrum", "von-karman"))
    if "length_scale_m" in rotor:
        fields["length_scale"] = rotor["length_scale_m"]
    try:
        return Rotor(**fields)
    except InputError as exc:
        raise CaseFileError(path, f"rotor ({exc.name})", exc.value, exc.allowed) from None


#: the [gust] keys each spectrum takes (beyond band_hz, bins, u_eta_rms_ratio), and must have
_SPECTRUM_KEYS = {"flat": ({"psd_deg2_hz"}, set()), "dryden": ({"sigma_m_s", "length_scale_m"},) * 2,
                  "von-karman": ({"sigma_m_s", "length_scale_m"},) * 2, "table": ({"table"},) * 2}


def _check_gust_keys(path, given: dict, spectrum: str) -> None:
    """CaseFileError for a [gust] key of another spectrum, or a missing one of this one."""
    takes, needs = _SPECTRUM_KEYS[spectrum]
    own = {k for keys, _ in _SPECTRUM_KEYS.values() for k in keys}
    for key in sorted((own - takes) & set(given)):
        raise CaseFileError(path, f"gust.{key}", given[key], f"no value with gust.spectrum = {spectrum!r} "
                            f"(it takes {sorted(takes)})")
    for key in sorted(needs - set(given)):
        raise CaseFileError(path, f"gust.{key}", None, f"a value with gust.spectrum = {spectrum!r} (required)")


def load_case(path, quick: bool = False, figure: bool = True) -> dict:
    """Read and validate one case file (TOML). Raises CaseFileError. figure: whether
    the [figure] table is required (see :func:`parse_case`)."""
    path = Path(path)
    try:
        data = read_toml(path)  # regular files only, sizes and nesting limited
    except InputError as exc:
        raise CaseFileError(path, "path", str(path), exc.allowed) from None
    except UnicodeDecodeError as exc:
        raise CaseFileError(path, "syntax", f"byte {exc.start} is not UTF-8", "a UTF-8 TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseFileError(path, "syntax", str(exc), "valid TOML") from None
    case = parse_case(data, path, quick=quick, figure=figure)
    case["_run_keys"] = [k for k in case["run"] if k in data.get("run", {})]  # the file's own, not defaults
    case["_path"] = str(path)
    case["_name"] = path.stem
    return case


def paper_case_paths() -> list[Path]:
    """The packaged case files, one per figure of the paper, in figure order."""
    root = resources.files("jaxblade") / "cases"
    return sorted(Path(str(p)) for p in root.iterdir() if p.name.endswith(".toml"))


#: where each sweep parameter lives in a case file
_SWEEP_TABLE = {"mu": "flow", "theta0_deg": "flow", "k_omega": "flow", "u_eta_rms_ratio": "gust",
                "lambda": "onera"}


def to_case(case: dict, sweep_value=None) -> Case:
    """The :class:`jaxblade.Case` (SI) of a read case file (:func:`load_case`), on the
    calibrated (or ``raw``) blade; with ``sweep_value``, at that value of the case's
    sweep parameter. flow.k_omega, if given, sets Omega = k_omega u0 / b. A [rotor]
    table puts a :class:`jaxblade.Rotor` on the case (:func:`rotor_of`) and turns the
    paper's blade's gravity off (an explicit blade has none unless it says so)."""
    tables = {k: dict(case[k]) for k in ("flow", "blade", "onera", "gust")}
    if sweep_value is not None:
        name = case["sweep"]["parameter"]
        tables[_SWEEP_TABLE[name]][name] = sweep_value
    flow, blade, onera, gust = (tables[k] for k in ("flow", "blade", "onera", "gust"))
    f0, f1 = gust["band_hz"]
    own = any(k in blade for k in (*BLADE_KEYS, *_BLADE_EXTRA))
    raw = own or blade["raw"] or blade.get("calibrated", True) is False  # an own blade: nothing to calibrate
    c = default_case(raw=raw, centroid=blade["centroid"], n_flap=blade["n_flap"],
                     n_torsion=blade["n_torsion"], n_elements=blade["n_elements"],
                     u0=flow["u0_m_s"], mu=flow["mu"], omega=2 * math.pi * flow["omega_hz"],
                     theta0=math.radians(flow["theta0_deg"]),
                     lam=onera["lambda"], a0=onera["a0"], delta=onera["delta"], s=onera["s"],
                     apparent_mass_at=onera["apparent_mass_at"],
                     u_eta_rms_ratio=gust["u_eta_rms_ratio"], **_gust_fields(case, gust, flow["u0_m_s"], f0, f1),
                     psd_convention=gust.get("psd_convention", "one-sided-per-hz"),
                     gust_force=case.get("classical", {}).get("gust_force", "u-u0"))
    if own:
        c = replace(c, blade=explicit_blade(blade, case.get("_path", "<case>")))
    if "rho_kg_m3" in flow:
        c = replace(c, flow=replace(c.flow, rho=flow["rho_kg_m3"]))
    if "lift_slope_per_rad" in case.get("classical", {}):
        c = replace(c, classical=replace(c.classical, lift_slope=case["classical"]["lift_slope_per_rad"]))
    if "k_omega" in flow:
        c = replace(c, flow=replace(c.flow, omega=flow["k_omega"] * flow["u0_m_s"] / float(c.blade.b)))
    if case.get("rotor") is not None:
        c = replace(c, rotor=rotor_of(case["rotor"], case.get("_path", "<case>")))
        if not own:
            c = replace(c, blade=replace(c.blade, g=0.0))  # gravity off: the rotor's default
    return c


def explicit_blade(blade: dict, path="<case>") -> Blade:
    """The :class:`jaxblade.Blade` of an explicit [blade] table (SI; checked by
    :func:`parse_case`): the section values as numbers or, from [blade.stations], tables
    over r_over_R; the inertia about the elastic axis I (kg m) becomes the radius of
    gyration K_m = sqrt(I / m) at each station. Defaults: root clamped, no gravity, no
    damping. A value the Blade refuses is a CaseFileError naming the file."""
    st = blade.get("stations", {})
    val = {f: np.asarray(st[k]) if k in st else blade[k] for k, f in BLADE_KEYS.items()}
    I, m = val.pop("I"), val["m"]
    val["K_m"] = np.sqrt(np.asarray(I) / np.asarray(m)) if (np.ndim(I) or np.ndim(m)) else math.sqrt(I / m)
    root = blade.get("root", "clamped")
    zeta = blade.get("damping_ratio", [0.0])
    n = blade["n_flap"] + blade["n_torsion"]
    if len(zeta) not in (1, n):
        raise CaseFileError(path, "blade.damping_ratio", zeta, f"one ratio, or one per Galerkin coordinate "
                            f"(n_flap + n_torsion = {n}: flap 1..n_flap, then torsion)")
    try:
        return Blade(**val, K_phi=blade.get("root_spring_N_m_rad", 0.0), g=blade.get("gravity_m_s2", 0.0),
                     zeta=zeta[0] if len(zeta) == 1 else np.asarray(zeta), root=root,
                     r_stations=np.asarray(st["r_over_R"]) if st else None)
    except CaseFileError:
        raise
    except InputError as exc:
        raise CaseFileError(path, f"blade ({exc.name})", exc.value, exc.allowed) from None


def _gust_fields(case: dict, gust: dict, u0: float, f0: float, f1: float) -> dict:
    """The Gust fields of a [gust] table (``spectra.alpha_spectrum_fields``); the
    table file is read relative to the case file."""
    path = case.get("_path", "<case>")
    if gust["spectrum"] == "table":
        file = Path(path).parent / gust["table"] if "_path" in case else Path(gust["table"])
        try:
            table = read_table(file, name="gust.table")
            return alpha_spectrum_fields("table", u0=u0, f_lo_hz=f0, f_hi_hz=f1, n_bins=gust["bins"], table=table)
        except InputError as exc:
            raise CaseFileError(path, "gust.table", f"{file}: {exc.value}", exc.allowed) from None
    return alpha_spectrum_fields(gust["spectrum"], u0=u0, f_lo_hz=f0, f_hi_hz=f1, n_bins=gust["bins"],
                                 level=deg2_per_hz_to_rad2_per_hz(gust["psd_deg2_hz"]),
                                 sigma=gust.get("sigma_m_s"), length_scale=gust.get("length_scale_m"))


#: classical-tf with u_eta: realizations of u_eta, at least 2 (a standard error) and at most 64
TF_REALIZATIONS = (2, 64)


def variance_options(method: str, run: dict, *, u_eta: bool) -> tuple[str, dict]:
    """(method, options) of :func:`jaxblade.variance` for ``method`` in :data:`METHODS`
    and a [run] table (realizations, seed, dt_s, duration_s, azimuth_bins); ``u_eta``:
    whether the case has longitudinal turbulence (classical-tf then averages over
    min(realizations, 64), at least 2, realizations of it)."""
    if method in ("classical-exact", "onera-exact"):
        return method, dict(n_azimuth=run["azimuth_bins"])
    if method == "classical-tf":
        opts = dict(n_azimuth=run["azimuth_bins"])
        if u_eta:
            lo, hi = TF_REALIZATIONS
            opts.update(n_realizations=max(lo, min(run["realizations"], hi)), seed=run["seed"])
        return method, opts
    opts = dict(realizations=run["realizations"], seed=run["seed"], dt=run["dt_s"], duration=run["duration_s"],
                azimuth_bins=run["azimuth_bins"])
    if method == "onera-mc-single":
        return "onera-mc", dict(opts, single_record=True)
    return method, opts
