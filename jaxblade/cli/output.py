"""One output convention for every subcommand's JSON (docs/guide.md, "Output").

Every JSON result carries, beside the command's own keys:

- ``case``: the full case, part by part (blade, flow, onera, gust, sizes), every field
  under a key that names its unit (:func:`case_key`: ``u0`` -> ``u0_m_s``, ``omega`` ->
  ``omega_rad_s``), SI. Generic over the dataclass fields: a field this module's
  :data:`FIELD_UNITS` does not know is shown as ``<name>_si`` (SI, see the field's
  docstring), one that already ends in a unit (``f_lo_hz``) or is a count, a flag or a
  name as it is;
- ``options``: the command-line options as parsed (argparse's names, in the units of
  their help text).

The quantities are SI; where the paper reports in its own units (in, deg, lb) those
keys come alongside (``sigma_w_tip_m`` and ``sigma_w_tip_in``). :data:`KEYS` is the one
list of result keys and their units; tests/test_output.py holds every subcommand to it.
"""

from __future__ import annotations

import dataclasses

from ..lazy import deferred

# imported on first use: the parser (--help, argument errors) needs no JAX
params = deferred("jaxblade.params")


__all__ = ["FIELD_UNITS", "KEYS", "case_key", "case_echo", "options_echo", "unit_of_key"]

#: Parameter field name -> the unit suffix of its key ("" for a dimensionless number).
FIELD_UNITS = {
    # Blade
    "R": "m", "b": "m", "EI": "N_m2", "GJ": "N_m2", "m": "kg_per_m", "K_m": "m", "K_phi": "N_m_per_rad",
    "e": "m", "a": "semichords", "g": "m_per_s2", "zeta": "",
    # Flow
    "u0": "m_s", "mu": "", "omega": "rad_s", "theta0": "rad", "rho": "kg_per_m3",
    # Onera
    "a0": "per_rad", "lam": "", "delta": "", "s": "", "s_m": "",
    # Gust
    "alpha_psd": "rad2_per_hz", "u_eta_rms_ratio": "",
    # Rotor
    "speed": "rad_s", "hub_radius": "m", "advance_ratio": "", "inflow_ratio": "", "thrust_coefficient": "",
    "collective": "rad", "cyclic_cos": "rad", "cyclic_sin": "rad", "sigma_w": "m_s", "length_scale": "m",
}

#: Key suffix -> unit, longest first when matched (:func:`unit_of_key`).
SUFFIX_UNITS = {
    "_m": "m", "_m2": "m^2", "_in": "in", "_in2": "in^2", "_rad": "rad", "_rad2": "rad^2", "_deg": "deg",
    "_deg2": "deg^2", "_hz": "Hz", "_s": "s", "_m_s": "m/s", "_rad_s": "rad/s", "_per_s": "1/s",
    "_N_m2": "N m^2", "_N_m_per_rad": "N m/rad", "_kg_per_m": "kg/m", "_kg_per_m3": "kg/m^3",
    "_m_per_s2": "m/s^2", "_per_rad": "1/rad", "_rad2_per_hz": "rad^2/Hz", "_deg2_per_hz": "deg^2/Hz",
    "_lb_in2": "lb in^2", "_lb_in_per_rad": "lb in/rad", "_semichords": "semichords",
    "_m2_per_s2": "m^2/s^2", "_rad2_per_s2": "rad^2/s^2", "_m2_per_s": "m^2/s", "_rad2_per_s": "rad^2/s",
    "_kg": "kg", "_kg_m": "kg m", "_kg_m2": "kg m^2", "_N": "N", "_N_m": "N m", "_N_per_m": "N/m",
    "_over_pi": "pi", "_si": "SI", "_rad_per_m": "rad/m",
}

#: Field-name endings that already say the unit or that the value has none.
_AS_IS_SUFFIXES = tuple(SUFFIX_UNITS)
_AS_IS_PREFIXES = ("n_",)


def unit_of_key(key: str) -> str | None:
    """The unit a key's name says (by its longest known suffix), or None."""
    best = None
    for suf, unit in SUFFIX_UNITS.items():
        if key.endswith(suf) and (best is None or len(suf) > len(best[0])):
            best = (suf, unit)
    return None if best is None else best[1]


def case_key(name: str, value) -> str:
    """The JSON key of a parameter field: its name and the unit of :data:`FIELD_UNITS`;
    as it is for a name that already ends in a unit, a count (``n_``), a flag or a
    string; ``<name>_si`` for any other number (SI, unit not tabulated here)."""
    if name in FIELD_UNITS:
        u = FIELD_UNITS[name]
        return f"{name}_{u}" if u else name
    if (name.endswith(_AS_IS_SUFFIXES) or name.startswith(_AS_IS_PREFIXES) or not _numeric(value)
            or isinstance(value, int)):  # a count
        return name
    return f"{name}_si"


def _numeric(v) -> bool:
    if isinstance(v, bool):
        return False
    if isinstance(v, (int, float)):
        return True
    if isinstance(v, (list, tuple)):
        return bool(v) and all(_numeric(x) for x in v)
    return False


def _echo_part(part) -> dict:
    out = {}
    shown = params.as_dict(part)  # floats for the concrete leaves
    for f in dataclasses.fields(part):
        raw = getattr(part, f.name)
        v = _echo_part(raw) if dataclasses.is_dataclass(raw) else \
            raw if isinstance(raw, (bool, int, str)) or raw is None else shown[f.name]
        out[case_key(f.name, v)] = v
    return out


def case_echo(case) -> dict:
    """The JSON echo of a Case (or of a dict part name -> parameter dataclass): part ->
    {unit-named key -> value}, SI."""
    parts = {f.name: getattr(case, f.name) for f in dataclasses.fields(case)} if dataclasses.is_dataclass(case) \
        else dict(case)
    return {name: _echo_part(p) for name, p in parts.items() if p is not None}  # rotor None: nonrotating


def options_echo(args) -> dict:
    """The parsed command-line options (argparse's names and values; not the private
    bookkeeping, such as ``_given``, the options typed beside --case)."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(args).items()
            if k != "func" and not k.startswith("_") and not callable(v)}


# --------------------------------------------------------------- the one list of keys
#
# key -> unit ("-": dimensionless; "": not a quantity: a name, a flag, a count, a
# table). "info.<key>": the method's details under "info". A key whose name ends in a
# unit suffix must carry that unit (tests/test_output.py checks both).

_VARIANCE = {
    "method": "", "psi_over_pi": "pi",
    "var_w_tip_m2": "m^2", "var_phi_tip_rad2": "rad^2",
    "stderr_var_w_tip_m2": "m^2", "stderr_var_phi_tip_rad2": "rad^2",
    "sigma_w_tip_m": "m", "sigma_phi_tip_rad": "rad", "sigma_w_tip_in": "in", "sigma_phi_tip_deg": "deg",
    "stderr_sigma_w_tip_m": "m", "stderr_sigma_phi_tip_rad": "rad",
    "stderr_sigma_w_tip_in": "in", "stderr_sigma_phi_tip_deg": "deg",
    "var_wdot_tip_m2_per_s2": "m^2/s^2", "var_phidot_tip_rad2_per_s2": "rad^2/s^2",
    "cov_w_wdot_tip_m2_per_s": "m^2/s", "cov_phi_phidot_tip_rad2_per_s": "rad^2/s",
    "mean_w_tip_m": "m", "mean_phi_tip_rad": "rad", "mean_w_tip_in": "in", "mean_phi_tip_deg": "deg",
    "peak_sigma_w_tip_m": "m", "peak_sigma_w_tip_in": "in", "peak_w_psi_over_pi": "pi",
    "peak_sigma_phi_tip_rad": "rad", "peak_sigma_phi_tip_deg": "deg", "peak_phi_psi_over_pi": "pi",
    "csv": "", "info": "",
    # the methods' details: one name per quantity across methods (realizations, steps_per_cycle,
    # settle_cycles, floquet_* mean the same in every method that has them)
    "info.n_bins": "", "info.bin_width_hz": "Hz", "info.integrator": "",
    "info.floquet_max_modulus": "-", "info.floquet_growth_rate_per_s": "1/s", "info.floquet_of": "",
    "info.azimuth": "", "info.settle_tol": "-", "info.cycles_to_settle_max": "",
    "info.settle_error_estimate_max": "-", "info.u_eta": "", "info.seed": "",
    "info.settle_cycles": "", "info.record_cycles": "", "info.note": "",
    "info.steps_per_cycle": "", "info.cycles": "", "info.settle_time_s": "s", "info.stat_cycles": "",
    "info.realizations": "", "info.dt_s": "s", "info.duration_s": "s", "info.single_record": "",
    "info.groups": "", "info.deterministic_runs": "", "info.stderr": "", "info.psd_convention": "",
    "info.gust_force": "",
    # onera-mc with target_stderr
    "info.target_stderr": "-", "info.target_reached": "", "info.realizations_max": "",
    "info.peak_var_w_rel_stderr": "-",
    # how well the gust bins resolve the spectrum (docs/model.md section 4)
    "info.gust_spectrum": "", "info.gust_spectrum.spectrum": "", "info.gust_spectrum.units": "",
    "info.gust_spectrum.captured_variance": "rad^2", "info.gust_spectrum.band_variance": "rad^2",
    "info.gust_spectrum.relative_difference": "-", "info.gust_spectrum.resolved": "",
    "info.gust_spectrum.tolerance": "-", "info.gust_spectrum.df_hz": "Hz", "info.gust_spectrum.f_lo_hz": "Hz",
    "info.gust_spectrum.f_hi_hz": "Hz", "info.gust_spectrum.n_bins": "",
    "info.rotor": "", "info.rotor.inflow_ratio": "-", "info.rotor.inflow": "", "info.rotor.reference_radius_m": "m",
    "info.rotor.reference_speed_m_s": "m/s", "info.rotor.turbulence": "", "info.rotor.gust": "",
    "info.rotor.mean": "",
    "info.rotational": "", "info.rotational.field": "", "info.rotational.spectrum": "",
    "info.rotational.components": "", "info.rotational.harmonics": "", "info.rotational.max_separation_m": "m",
    "info.rotational.memory_time_s": "s", "info.rotational.memory_separation_m": "m",
    "info.rotational.correlation_error_memory": "-", "info.rotational.sigma_w2_m2_per_s2": "m^2/s^2",
    "info.rotational.grid_variance_m2_per_s2": "m^2/s^2", "info.rotational.field_dropped_m2_per_s2": "m^2/s^2",
    "info.rotational.field_dropped_fraction": "-", "info.rotational.harmonic_dropped_fraction_max": "-",
    "info.rotational.harmonic_dropped_fraction": "-", "info.rotational.element_radii_m": "m",
    "info.rotational.max_input_frequency_rad_s": "rad/s",
    "info.rotational.station_radii_m": "m", "info.rotational.pairs_total": "", "info.rotational.pairs": "",
    "info.rotational.pair_tol": "-", "info.rotational.chunk": "", "info.rotational.input_dropped_fraction_max": "-",
    "info.rotational.input_dropped_fraction": "-", "info.rotational.pairs_unstable_realization": "",
    "info.rotational.unstable_realization_input_fraction": "-",
    "info.rotational.unstable_realization_max_frequency_rad_s": "rad/s",
    "info.rotational.pair_multiplier_max_modulus": "-", "info.rotational.pairs_periodic_solution": "",
}

_MODES = {
    "blade": "", "root": "", "frequencies_hz": "Hz", "mode_labels": "", "EI_N_m2": "N m^2", "K_phi_N_m_per_rad": "N m/rad",
    "EI_lb_in2": "lb in^2", "K_phi_lb_in_per_rad": "lb in/rad",
    # a case with a [rotor]: the rotation, and the frequencies over the rotation frequency
    "rotor_speed_rad_s": "rad/s", "rotor_speed_rpm": "rpm", "hub_radius_m": "m", "frequencies_per_rev": "-",
}

_FAN = {
    "blade": "", "speeds_rad_s": "rad/s", "speeds_rpm": "rpm", "hub_radius_m": "m", "frequencies_hz": "Hz",
    "frequencies_per_rev": "-", "mode_labels": "", "png": "",
}

_LIFT = {
    "model": "", "omega_hz": "Hz", "k_omega": "-", "t_s": "s", "psi_over_pi": "pi", "lift_ratio": "-",
    "mean": "-", "rms": "-", "amplitude": "-", "rms_total": "-", "rms_definition": "", "settle": "",
    "settle.cycles": "", "settle.cycle_change": "-", "settle.tol": "-", "settle.max_cycles": "",
    "settle.n_steps": "", "theta0_deg": "deg", "flow_of": "",
}

_GUST = {
    "spectrum": "", "units": "", "psd_units": "", "f_lo_hz": "Hz", "f_hi_hz": "Hz", "df_hz": "Hz", "n_bins": "",
    "dt_s": "s", "seed": "", "method": "", "target_variance": "record units^2", "sample_variance": "record units^2",
    "t_s": "s", "records": "record units", "out": "", "psd_convention": "",
    # --case ROTOR: the rotor's field at the hub and the elements (m/s)
    "turbulence": "", "sigma_w_m_s": "m/s", "length_scale_m": "m", "forward_speed_m_s": "m/s",
    "rotor_speed_rad_s": "rad/s", "element_radii_m": "m", "field_components": "", "kappa_max_rad_per_m": "rad/m",
    "element_sample_variance": "(m/s)^2", "element_records": "m/s",
}

_FLUTTER = {
    "model": "", "kind": "", "flutter_speed_m_s": "m/s", "flutter_frequency_hz": "Hz",
    "unstable_branch": "", "dominant_mode": "", "energy_shares": "", "flap_energy_fraction": "-",
    "eigenvalue_re_per_s": "1/s", "eigenvalue_im_rad_s": "rad/s", "bracket_m_s": "m/s",
    "residual_re_per_s": "1/s", "grid_u_m_s": "m/s", "grid_max_re_per_s": "1/s", "branches": "", "note": "",
    "blade": "", "centroid": "", "descriptions": "",
    # a rotor case: the Floquet sweep over the rotation speed (analysis.rotor_stability)
    "speeds_rad_s": "rad/s", "growth_rate_per_s": "1/s", "max_modulus": "-", "instability_speed_rad_s": "rad/s",
    "instability_speed_rpm": "rpm", "instability_speed_check_rad_s": "rad/s", "multiplier_modulus": "-",
    "multiplier_angle_rad": "rad", "steps_per_period": "", "advance_ratio": "-", "boundaries": "",
}

_SENSITIVITY = {
    "method": "", "peak_var_w_tip_m2": "m^2", "mean_var_w_tip_m2": "m^2", "peak_var_phi_tip_rad2": "rad^2",
    "mean_var_phi_tip_rad2": "rad^2", "peak_var_w_tip_in2": "in^2", "mean_var_w_tip_in2": "in^2",
    "peak_var_phi_tip_deg2": "deg^2", "mean_var_phi_tip_deg2": "deg^2",
    "derivatives": "", "elasticities": "", "notes": "",
}

_FIT = {
    "target": "", "fit": "", "lambda_l": "-", "a0_l_per_rad": "1/rad", "s_l": "-", "delta_l": "-",
    "loss": "-", "loss_start": "-", "iterations": "", "converged": "", "grad_norm": "-", "history": "-",
    "paper_lambda_l": "-", "start": "", "optimizer": "", "normalize": "", "plot": "",
}

_RUN = {"out": "", "csv": "", "png": "", "comparisons": "", "case_file": "", "sweep": "", "sweep.parameter": "",
        "sweep.values": "the parameter's case-file unit"}
_PAPER = {"out": "", "report": "", "seconds": "s", "cases": "", "failed": ""}

#: The one list: subcommand -> {key -> unit}; "case" and "options" are on every one.
KEYS = {
    "variance": _VARIANCE, "modes": _MODES, "fan": _FAN, "lift": _LIFT, "gust": _GUST, "flutter": _FLUTTER,
    "sensitivity": _SENSITIVITY, "fit-onera": _FIT, "run": _RUN, "paper": _PAPER,
}
for _k in KEYS.values():
    _k.update({"case": "", "options": ""})
