"""One output convention for every subcommand's JSON (docs/guide.md, "Output").

Every JSON result carries, beside the command's own keys:

- ``case``: the full case as the tables of a case file ([blade] with the sizes, [flow],
  [onera], [gust], [classical], [rotor]; :func:`jaxblade.casefile.case_tables`), the case
  file's keys and units (``u0_m_s``, ``omega_hz``, ``inertia_kg_m``): written as TOML, it
  loads back to the same Case;
- ``options``: the command-line options (argparse's names, in the units of their help
  text), each with the value in effect, whoever set it: with ``--case``, the options the
  case sets (u0, mu, omega_hz, n_flap, centroid, ...) are read back from the Case run
  (:func:`options_in_effect`), not the command line's defaults.

The quantities are SI; where the paper reports in its own units (in, deg, lb) those
keys come alongside (``sigma_w_tip_m`` and ``sigma_w_tip_in``). :data:`KEYS` is the one
list of result keys and their units; tests/cli/test_output.py holds every subcommand to it.
"""

from __future__ import annotations

import dataclasses
import math

from ..lazy import deferred

# imported on first use: the parser (--help, argument errors) needs no JAX
casefile = deferred("jaxblade.casefile")
np = deferred("numpy")


from ..units import rad2_per_hz_to_deg2_per_hz

__all__ = ["KEYS", "case_echo", "options_echo", "options_in_effect", "unit_of_key"]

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

def unit_of_key(key: str) -> str | None:
    """The unit a key's name says (by its longest known suffix), or None."""
    best = None
    for suf, unit in SUFFIX_UNITS.items():
        if key.endswith(suf) and (best is None or len(suf) > len(best[0])):
            best = (suf, unit)
    return None if best is None else best[1]


def case_echo(case) -> dict:
    """The JSON echo of a Case (or of a dict part name -> parameter dataclass): the case
    file's tables and keys (:func:`jaxblade.casefile.case_tables`: one vocabulary; written
    as TOML, a Case's echo loads back to the same Case)."""
    return casefile.case_tables(case)


def stall_echo(echo: dict, stall) -> dict:
    """A case echo whose [onera] table carries the stall model's keys (model = "stall",
    its break point and coefficients: :func:`jaxblade.casefile.stall_table`)."""
    return {**echo, "onera": {**echo.get("onera", {}), **casefile.stall_table(stall)}}


def _shown(x: float) -> float:
    return float(f"{float(x):.15g}")  # a unit conversion's last-digit noise off (8.0 Hz, not 7.999...)


def centroid_side(e) -> str:
    """Where the mass centroid lies from the elastic axis, from e (m, > 0 ahead): "ahead",
    "aft", "on the elastic axis", or "ahead and aft" (a table that changes sign)."""
    a = np.asarray(e, dtype=float)
    if np.all(a > 0):
        return "ahead"
    if np.all(a < 0):
        return "aft"
    return "on the elastic axis" if np.all(a == 0) else "ahead and aft"


def options_in_effect(case) -> dict:
    """The options a Case sets, in the CLI's names and units (argparse dests): the flow,
    the ONERA lag and apparent mass, the sizes, the gust band and bins, the centroid's side."""
    f, g = case.flow, case.gust
    out = dict(u0=_shown(f.u0), mu=_shown(f.mu), omega_hz=_shown(f.omega / (2 * math.pi)),
               theta0_deg=_shown(math.degrees(float(f.theta0))), lam=_shown(case.onera.lam),
               apparent_mass_at=case.onera.apparent_mass_at, n_flap=case.sizes.n_flap,
               n_torsion=case.sizes.n_torsion, n_elements=case.sizes.n_elements, band_hz=[g.f_lo_hz, g.f_hi_hz],
               bins=g.n_bins, u_eta_rms_ratio=_shown(g.u_eta_rms_ratio), psd_convention=g.psd_convention,
               gust_force=case.classical.gust_force, centroid=centroid_side(case.blade.e),
               spectrum=g.alpha_spectrum)
    if np.ndim(g.alpha_psd) == 0:
        out["psd_deg2_hz"] = _shown(rad2_per_hz_to_deg2_per_hz(float(g.alpha_psd)))
    return out


def options_echo(args, case=None) -> dict:
    """The command-line options (argparse's names; not the private bookkeeping, such as
    ``_given``), each with the value in effect: with ``--case`` and the ``case`` run, the
    options that case sets (:func:`options_in_effect`; the file's or the command line's,
    never an unused default); the others as parsed."""
    out = {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(args).items()
           if k != "func" and not k.startswith("_") and not callable(v)}
    if case is not None and dataclasses.is_dataclass(case) and getattr(args, "case", None):
        out.update({k: v for k, v in options_in_effect(case).items() if k in out})
    return out


# --------------------------------------------------------------- the one list of keys
#
# key -> unit ("-": dimensionless; "": not a quantity: a name, a flag, a count, a
# table). "info.<key>": the method's details under "info". A key whose name ends in a
# unit suffix must carry that unit (tests/cli/test_output.py checks both).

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
    # onera-mc --distribution: the tip responses' distribution (analysis.distribution.TipDistribution)
    "distribution": "", "distribution.realizations": "", "distribution.record_s": "s",
    "distribution.levels_sigma": "sigma", "distribution.pdf_edges_sigma": "sigma",
    "distribution.peak_edges_sigma": "sigma", "distribution.notes": "", "distribution.csv": "",
    "distribution.png": "", "distribution.crossings_png": "",
    **{f"distribution.{o}.{k}": u for o, su in (("w_tip", "m"), ("phi_tip", "rad")) for k, u in (
        (f"sigma_{su}", su), (f"sigma_rate_{su}_s", f"{su}/s"), ("skewness", "-"), ("skewness_se", "-"),
        ("kurtosis", "-"), ("kurtosis_se", "-"), ("pdf", "1/sigma"), ("crossing_rate_hz", "Hz"),
        ("crossing_rate_se_hz", "Hz"), ("rice_rate_hz", "Hz"), ("peak_rate_hz", "Hz"), ("irregularity", "-"),
        ("peak_pdf", "1/sigma"), ("rice_peak_pdf", "1/sigma"), ("rayleigh_pdf", "1/sigma"),
        ("mean_peak_sigma", "sigma"), ("mean_peak_se_sigma", "sigma"), ("rice_mean_peak_sigma", "sigma"))},
    **{f"distribution.{o}": "" for o in ("w_tip", "phi_tip")},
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
    "info.gust_force": "", "info.stall_model": "",
    # onera-mc with target_stderr
    "info.target_stderr": "-", "info.target_reached": "", "info.realizations_max": "",
    "info.peak_var_w_rel_stderr": "-",
    # how well the gust bins resolve the spectrum (docs/model.md section 4)
    "info.gust_spectrum": "", "info.gust_spectrum.spectrum": "", "info.gust_spectrum.units": "",
    "info.gust_spectrum.captured_variance": "rad^2", "info.gust_spectrum.band_variance": "rad^2",
    "info.gust_spectrum.relative_difference": "-", "info.gust_spectrum.resolved": "",
    "info.gust_spectrum.tolerance": "-", "info.gust_spectrum.df_hz": "Hz", "info.gust_spectrum.f_lo_hz": "Hz",
    "info.gust_spectrum.f_hi_hz": "Hz", "info.gust_spectrum.n_bins": "",
    "info.gust_spectrum.non_uniform": "", "info.gust_spectrum.df_max_hz": "Hz",
    # classical-exact: the bins' solves and the blade's p-k verdict (docs/model.md section 9.3)
    "info.period_map_bins": "", "info.harmonic_balance_bins": "", "info.harmonic_balance_harmonics": "",
    "info.harmonic_balance_max_cond": "-", "info.harmonic_balance_bins_hz": "Hz",
    "info.stability": "", "info.stability.verdict": "", "info.stability.model": "",
    "info.stability.u_range_m_s": "m/s", "info.stability.u_m_s": "m/s", "info.stability.mode": "",
    "info.stability.growth_rate_per_s": "1/s", "info.stability.frequency_hz": "Hz", "info.stability.criterion": "",
    # how well the modes asked for hold the response band's frequencies (analysis.truncation)
    "info.mode_truncation": "", "info.mode_truncation.band_top_hz": "Hz", "info.mode_truncation.band_top": "", "info.mode_truncation.added_modes": "",
    "info.mode_truncation.tolerance": "-", "info.mode_truncation.modes_in_band": "",
    "info.mode_truncation.truncation_rel": "-", "info.mode_truncation.modes_missing": "",
    "info.mode_truncation.converged": "", "info.mode_truncation.note": "",
    "info.rotor": "", "info.rotor.inflow_ratio": "-", "info.rotor.inflow": "", "info.rotor.reference_radius_m": "m",
    "info.rotor.reference_speed_m_s": "m/s", "info.rotor.turbulence": "", "info.rotor.gust": "",
    "info.rotor.mean": "", "info.rotor.floquet_rk4_damping_per_s": "1/s", "info.rotor.floquet_converged_in_step": "",
    "info.rotor.floquet_note": "",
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
    "info.rotational.pair_system": "",
}

_MODES = {
    "blade": "", "root": "", "frequencies_hz": "Hz", "mode_labels": "", "EI_N_m2": "N m^2", "K_phi_N_m_per_rad": "N m/rad",
    "EI_lb_in2": "lb in^2", "K_phi_lb_in_per_rad": "lb in/rad",
    # a case with a [rotor]: the rotation, and the frequencies over the rotation frequency
    "rotor_speed_rad_s": "rad/s", "rotor_speed_rpm": "rpm", "hub_radius_m": "m", "frequencies_per_rev": "-",
}

_FAN = {
    "blade": "", "speeds_rad_s": "rad/s", "speeds_rpm": "rpm", "hub_radius_m": "m", "frequencies_hz": "Hz",
    "frequencies_per_rev": "-", "mode_labels": "", "png": "", "truncation_rel": "-", "note": "",
}

_LIFT = {
    "model": "", "omega_hz": "Hz", "k_omega": "-", "t_s": "s", "psi_over_pi": "pi", "lift_ratio": "-",
    "mean": "-", "rms": "-", "amplitude": "-", "rms_total": "-", "rms_definition": "", "settle": "",
    "settle.cycles": "", "settle.cycle_change": "-", "settle.tol": "-", "settle.max_cycles": "",
    "settle.n_steps": "", "theta0_deg": "deg", "flow_of": "",
}

_STALL = {
    "model": "", "k": "-", "alpha_mean_deg": "deg", "alpha_amp_deg": "deg", "static_curve": "", "coefficients": "",
    "coefficients.r0": "-", "coefficients.r2": "-", "coefficients.a0": "-", "coefficients.a2": "-",
    "coefficients.e2": "-", "coefficients_source": "", "tau": "reduced time u0 t / b (-)", "alpha_deg": "deg",
    "cl": "-", "cl_static": "-", "cl_max": "-", "alpha_at_cl_max_deg": "deg", "cl_static_max": "-",
    "cl_overshoot": "-", "loop_area_rad": "rad", "downstroke_min_excess": "-", "upstroke_max_excess": "-",
    "stalled_fraction": "-", "settle": "", "settle.cycles": "", "settle.cycle_change": "-", "settle.n_steps": "",
    "moment": "", "csv": "", "png": "",
    "fit": "", "fit.target": "", "fit.coefficients": "", "fit.status": "", "fit.converged": "", "fit.start": "",
    **{f"fit.start.{n}": "-" for n in ("r0", "r2", "a0", "a2", "e2")},
    "fit.values": "", "fit.values.r0": "-", "fit.values.r2": "-", "fit.values.a0": "-", "fit.values.a2": "-",
    "fit.values.e2": "-", "fit.loss": "-", "fit.loss_start": "-", "fit.rms_cl": "-",
    "fit.iterations": "", "fit.grad_norm": "-", "fit.history": "-", "fit.optimizer": "", "fit.settle": "",
    "fit.settle.cycles": "", "fit.settle.n_steps": "", "fit.settle.cycle_change": "-", "fit.settle.settled": "",
    "fit.settle.converged_lbfgs": "",
}

_STALL_FLUTTER = {
    "model": "", "stream": "", "static_curve": "", "coefficients": "",
    **{f"coefficients.{n}": "-" for n in ("r0", "r2", "a0", "a2", "e2")}, "coefficients_source": "",
    "centroid": "", "zeta": "-", "status": "", "moment": "", "csv": "", "png": "",
    # one row a (u0, theta0) point: u0_m_s, theta0_deg, status, amp_w_m, amp_phi_rad, rms_w_m, rms_phi_rad,
    # mean_w_m, mean_phi_rad, frequency_hz, drift (-), growth_per_s, linear_max_re_per_s (1/s)
    "points": "per point: the unit its key names",
    "settings": "", "settings.dt_s": "s", "settings.duration_s": "s", "settings.settle_s": "s",
    "settings.window_s": "s", "settings.perturbation_rad": "rad", "settings.drift_tol": "-",
    "settings.decay_ratio": "-", "settings.max_twist_rad": "rad", "settings.h_tau_max": "-", "settings.n_steps": "",
    "settings.stream": "", "settings.stall_states_per_element": "",
}

_GUST = {
    "spectrum": "", "units": "", "psd_units": "", "f_lo_hz": "Hz", "f_hi_hz": "Hz", "df_hz": "Hz", "n_bins": "",
    "dt_s": "s", "seed": "", "method": "", "target_variance": "record units^2", "sample_variance": "record units^2",
    "t_s": "s", "records": "record units", "out": "", "psd_convention": "",
    # a shaped or tabulated spectrum: the band's integral and how the bins resolve it
    "band_variance": "record units^2", "resolution": "", "resolution.f_lo_hz": "Hz", "resolution.f_hi_hz": "Hz",
    "resolution.n_bins": "", "resolution.df_hz": "Hz", "resolution.captured_variance": "record units^2",
    "resolution.band_variance": "record units^2", "resolution.non_uniform": "", "resolution.df_max_hz": "Hz",
    "resolution.relative_difference": "-", "resolution.tolerance": "-", "resolution.resolved": "",
    "resolution.bins_needed": "",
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
    "status": "", "unstable_at_u_min": "", "remedy": "", "csv": "", "png": "",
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
    "variance": _VARIANCE, "modes": _MODES, "fan": _FAN, "lift": _LIFT, "stall": _STALL, "stall-flutter": _STALL_FLUTTER,
    "gust": _GUST,
    "flutter": _FLUTTER,
    "sensitivity": _SENSITIVITY, "fit-onera": _FIT, "run": _RUN, "paper": _PAPER,
}
for _k in KEYS.values():
    _k.update({"case": "", "options": ""})
