"""The public API: the paper's case, the variance by any method, modes, flutter, lift,
identification and sensitivities. The CLI and the report call these and nothing else
of the core's solvers.

    case = default_case(mu=0.2)                     # the paper's case, overrides by name
    r = variance(case, "onera-exact", n_azimuth=50)  # one registry of methods (METHODS)

Every function checks its input on the host first (:mod:`jaxblade.checks`; bad input is
an :class:`jaxblade.errors.InputError` naming it) and calls the one entry point of its
module. :func:`variance` is also differentiable: when the case's leaves are tracers
(inside ``jax.grad``, ``jax.jacfwd``, ``jax.jit``, ``jax.vmap``) the exact and
time-frequency methods skip the host-side checks (stability included) and build their
result from the pure curve functions, a :class:`jaxblade.results.VarianceResult` of
JAX arrays. The time-frequency method integrates from rest in a ``while_loop`` until
the response settles, so it differentiates in forward mode only (``jax.jacfwd``,
``jax.jvp``); the exact methods in both.

Importing this module (or any computing part of the package) switches JAX's
``jax_enable_x64`` on for the whole process (:mod:`jaxblade.jax_config`): the results
are float64, and so is the caller's own JAX code in the same process from then on.
The long calls take ``progress=``, a function ``progress(done, total)`` they call as
the work goes on (the command line's bars).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from typing import Callable, NamedTuple

import numpy as np

from . import checks, limits
from .compiled import jitted
from .analysis.lift import (
    B_TABLE1,
    classical_lift_cycle,
    cycle_stats,
    cycles_to_settle,
    omega_from_k,
    onera_lift_cycle,
    required_steps,
)
from .analysis import identify
from .aero import rotor
from .analysis.flutter import FlutterResult, flutter_speed
from .analysis.rotor_stability import rotor_stability as rotor_stability_sweep
from .analysis.tracking import assign
from .analysis.sensitivity import sensitivities
from .analysis import truncation
from .errors import InputError
from .integrate.discretize import steps_per_cycle
from .integrate.maps import METHODS as INTEGRATORS
from .integrate.timegrid import standing_frequencies
from .mc.driver import onera_mc_variance
from .mc.kernel import LANES
from .mc.superposed import superposed_variance
from .params import Case, Classical, Flow, Gust, Onera, Sizes
from .periodic import classical_rotational, exact, rotational, stepcount, timefreq
from .periodic.responses import sample_grid_over_pi, variance_result
from .results import Fan, LiftCycle, Modes, VarianceResult
from .systems import build
from .structure import default_blade, flap_energy_fraction, labels_from_flap_fraction, structural_matrices
from .turbulence.spectra import alpha_resolution
from .units import RHO_AIR

__all__ = [
    "METHODS",
    "default_case",
    "variance",
    "modes",
    "flutter",
    "lift",
    "fit_onera",
    "sensitivity",
    "fan",
    "rotor_stability",
]


# ------------------------------------------------------------ the case

_PARTS = {"flow": Flow, "onera": Onera, "gust": Gust, "sizes": Sizes, "classical": Classical}
#: field name -> the part of the Case it sets (the names are unique across the parts)
_FIELD_PART = {f.name: part for part, cls in _PARTS.items() for f in dataclasses.fields(cls)}
_BLADE_CHOICES = ("raw", "centroid")


def default_case(**overrides) -> Case:
    """The paper's case on the calibrated blade (Table 1 with EI and K_phi calibrated to
    coupled 10.0 / 17.8 Hz): u0 = 23 m/s, mu = 0.1, Omega = 8 Hz, theta0 = 0,
    alpha_G flat 0.0027 deg^2/Hz on 0-40 Hz in 40 bins, lambda_l = 0.15, 3 flap +
    2 torsion modes, 4 ONERA elements.

    overrides: any field of :class:`Flow` (u0, mu, omega, theta0, rho), :class:`Onera`
    (a0, lam, delta, s, s_m, apparent_mass_at), :class:`Gust` (alpha_psd, u_eta_rms_ratio, f_lo_hz,
    f_hi_hz, n_bins, psd_convention, ...), :class:`Sizes` (n_flap, n_torsion, n_elements,
    n_quad) or :class:`Classical` (lift_slope, gust_force), by name and in SI; and the blade's ``raw=True`` (Table 1 as printed) and
    ``centroid="aft"`` (the mass centroid behind the elastic axis). The blade is
    calibrated for the given sizes. An unknown name is an InputError naming it.
    """
    for k in overrides:
        if k not in _FIELD_PART and k not in _BLADE_CHOICES:
            raise InputError(k, overrides[k], "a field of Flow, Onera, Gust, Sizes or Classical, or raw / centroid "
                             "(see jaxblade.default_case)")
    raw = checks.flag("raw", overrides.get("raw", False))
    centroid = checks.choice("centroid", overrides.get("centroid", "ahead"), ("ahead", "aft"))
    parts = {part: cls(**{k: v for k, v in overrides.items() if _FIELD_PART.get(k) == part})
             for part, cls in _PARTS.items()}
    blade = default_blade(raw=raw, sizes=parts["sizes"])
    if centroid == "aft":
        blade = dataclasses.replace(blade, e=-blade.e)
    return Case(blade=blade, **parts)


# ------------------------------------------------------------ option checks


def _integer(lo, hi=None):
    return lambda name, v: checks.integer(name, v, lo=lo, hi=hi)


def _optional_integer(lo, hi=None):
    return lambda name, v: checks.optional_integer(name, v, lo=lo, hi=hi)


def _positive(name, v):
    return checks.number(name, v, lo=0.0, lo_open=True, allowed="a finite number > 0")


def _optional_positive(name, v):
    return None if v is None else _positive(name, v)


def _optional_time(name, v):
    return None if v is None else checks.number(name, v, lo=0.0, allowed="a finite time >= 0 (s)")


def _tolerance(name, v):
    return checks.number(name, v, lo=0.0, hi=1.0, lo_open=True, hi_open=True, allowed="a tolerance in (0, 1)")


def _optional_tolerance(name, v):
    return None if v is None else _tolerance(name, v)


def _seed(name, v):
    return checks.seed(v, name=name)


def _integrator(name, v):
    return checks.choice(name, v, INTEGRATORS)


def _optional_path(name, v):
    return None if v is None else checks.checkpoint_file(v, name=name)


def _optional_callable(name, v):
    if v is not None and not callable(v):
        raise InputError(name, v, "None or a function progress(done, total)")
    return v


def _as_given(name, v):
    return v  # checked by the solver (e.g. devices: jax devices)


_GRID = {"n_azimuth": _integer(4, 100_000), "steps_per_azimuth": _optional_integer(1, 100_000)}
#: The classical methods' options of the rotationally sampled field (periodic.classical_rotational).
_FIELD = {"pair_tol": lambda name, v: None if v is None else checks.number(
    name, v, lo=0.0, hi=0.5, allowed="a fraction in [0, 0.5] of the field's variance"),
    "chunk": _optional_integer(1, 100_000)}
_TIME_DOMAIN = {"realizations": _integer(1, 10_000_000), "seed": _seed, "dt": _positive, "duration": _positive,
                "settle_time": _optional_time, "azimuth_bins": _optional_integer(1)}


# ------------------------------------------------------------ the methods


def _default(fn, name):
    return inspect.signature(fn).parameters[name].default


def _periodic(case, method):
    """InputError if u_eta is on (concretely): the traced methods are the periodic ones.
    A traced u_eta_rms_ratio is taken to be 0 (its derivative is not computed)."""
    u = checks.concrete(case.gust.u_eta_rms_ratio)
    if u is not None and np.any(u != 0):
        raise InputError("u_eta_rms_ratio", checks.shown(u), f"0 for a traced {method} (differentiable only "
                         "without the random parametric excitation)")


def _traced_result(name, case, v, psi, mean, info):
    """The VarianceResult of JAX arrays of a traced call (no host-side step)."""
    return variance_result(name, v, psi, mean_w=mean[0], mean_phi=mean[1],
                           info=dict(info, n_bins=case.gust.n_bins, bin_width_hz=case.gust.bin_width_hz, traced=True,
                                     note="traced call: no stability check (check it with a concrete call)"))


def _curves(case, *parts, curves, **opts):
    """The dict of ``curves(case, *parts, **opts)`` without its host-side parts (multipliers,
    settled); parts: the case's assembly (``systems.build.classical_parts`` or
    ``onera_parts``) where ``curves`` takes it."""
    v = curves(case, *parts, **opts)
    return {k: x for k, x in v.items() if k not in ("multipliers", "settled")}


def _no_field(method, opts):
    """opts without the field's options: InputError for one given (pair_tol, chunk) to a
    method's route without a rotationally sampled field (its gust bins)."""
    field = {k: opts[k] for k in _FIELD if opts.get(k) is not None}
    if field:
        k = next(iter(field))
        raise InputError(k, field[k], f"no value for {method} without a rotationally sampled field "
                         "(Rotor.turbulence = 'rotational')")
    return {k: v for k, v in opts.items() if k not in _FIELD}


def _given(opts):
    """opts without those given as None (the field's defaults)."""
    return {k: v for k, v in opts.items() if not (k in _FIELD and v is None)}


def _classical_exact(case, *, integrator="rk4", **opts):
    return exact.classical_exact_variance(case, method=integrator, **_no_field("classical-exact", opts))


def _classical_exact_field(case, *, integrator="rk4", **opts):
    return classical_rotational.classical_rotational_variance(case, "classical-exact", integrator=integrator,
                                                              **_given(opts))


def _classical_tf(case, **opts):
    return timefreq.classical_tf_variance(case, **_no_field("classical-tf", opts))


def _classical_tf_field(case, **opts):
    for k in ("n_realizations", "seed"):
        if opts.get(k) is not None:
            raise InputError(k, opts[k], "no value for the rotationally sampled field (the u_eta "
                             "realizations are not taken there)")
    return classical_rotational.classical_rotational_variance(case, "classical-tf", **_given(opts))


def _classical_exact_traced(case, *, integrator="rk4", **opts):
    opts = _no_field("classical-exact", opts)  # (a traced case has no field: refused)
    _periodic(case, "classical-exact")
    n = opts.get("n_azimuth", _default(exact.classical_variance_curves, "n_azimuth"))
    # the concrete path's per-bin choice (period map or harmonic balance), made from the trace's values
    plan = exact.classical_bin_plan(case, method=integrator, **opts)
    planned = plan.pop("planned")
    parts = build.classical_parts(case)  # one assembly for the curves and the mean
    v = jitted(_curves, curves=exact.classical_variance_curves, method=integrator, **plan, **opts)(case, parts)
    mean = jitted(exact.classical_mean_response, n_azimuth=n)(case, parts)
    info = dict(integrator=integrator, harmonic_balance_bins=len(plan["hill_bins"]) if planned else None)
    return _traced_result("classical-exact", case, v, sample_grid_over_pi(n), mean, info)


def _discrete_unused(opts, integrator):
    """InputError for an option onera-exact does not use with discrete_dt (the discrete
    maps are the Monte Carlo's own steps: no integrator, no steps an azimuth)."""
    if opts.get("discrete_dt") is None:
        return
    for k, v in (("integrator", integrator), ("steps_per_azimuth", opts.get("steps_per_azimuth"))):
        if v is not None:
            raise InputError(k, v, "no value with discrete_dt (the discrete method steps by the Monte Carlo's own "
                             "maps, dt apart)")


def _onera_exact(case, *, integrator=None, **opts):
    _discrete_unused(opts, integrator)
    return exact.onera_exact_variance(case, method=integrator or "rk4", **opts)


def _onera_exact_field(case, *, integrator=None, **opts):
    _discrete_unused(opts, integrator)
    return rotational.onera_rotational_variance(case, method=integrator or "rk4", **opts)


def _onera_exact_traced(case, *, integrator=None, discrete_dt=None, **opts):
    _periodic(case, "onera-exact")
    _discrete_unused(dict(opts, discrete_dt=discrete_dt), integrator)
    integrator = integrator or "rk4"
    system = build.onera_parts(case)  # one assembly for the curves and the mean
    if discrete_dt is not None:
        if checks.traced(case.flow.omega):
            raise InputError("discrete_dt", discrete_dt, "None when flow.omega is traced (the steps per cycle "
                             "P = T/dt must be known before tracing)")
        P = steps_per_cycle(case.flow, discrete_dt)
        stride = exact.discrete_stride(P, opts.get("n_azimuth"))
        sub = exact.traced_discrete_substeps(case, discrete_dt, P)  # the concrete path's count
        v = jitted(_curves, curves=exact.onera_discrete_variance_curves, dt=discrete_dt, P=P, substeps=sub)(case)
        v = {k: x[::stride] for k, x in v.items()}
        n, name, info = P // stride, "onera-exact-discrete", dict(integrator=f"discrete maps, dt = {discrete_dt:g} s, "
                                                                            f"{sub} Magnus substeps")
    else:
        n = opts.get("n_azimuth", _default(exact.onera_variance_curves, "n_azimuth"))
        v = jitted(_curves, curves=exact.onera_variance_curves, method=integrator, **opts)(case, system)
        name, info = "onera-exact", dict(integrator=integrator)
    mean = jitted(exact.onera_mean_response, n_azimuth=n)(case, system)
    return _traced_result(name, case, v, sample_grid_over_pi(n), mean, info)


def _classical_tf_traced(case, *, n_realizations=None, seed=None, **opts):
    opts = _no_field("classical-tf", opts)  # (a traced case has no field: refused)
    if n_realizations is not None or seed is not None:
        raise InputError("n_realizations" if n_realizations is not None else "seed",
                         n_realizations if n_realizations is not None else seed,
                         "no value when the case is traced (the traced classical-tf is the u_eta = 0 method)")
    _periodic(case, "classical-tf")
    n = opts.get("n_azimuth", _default(timefreq.classical_tf_curves, "n_azimuth"))
    parts = build.classical_parts(case)  # one assembly for the curves and the mean
    v = jitted(_curves, curves=timefreq.classical_tf_curves, **opts)(case, parts)
    mean = jitted(exact.classical_mean_response, n_azimuth=n)(case, parts)
    return _traced_result("classical-tf", case, v, sample_grid_over_pi(n), mean, dict(integrator="rk4 from rest"))


#: the defaults of the time-domain solvers' sizes (their signatures), for the estimate
_TIME_DOMAIN_DEFAULTS = {m: {k: inspect.signature(fn).parameters[k].default for k in ("realizations", "dt", "duration")}
                         for m, fn in (("onera-mc", onera_mc_variance), ("onera-superposed", superposed_variance))}


def _time_domain_resources(case, method, opts):
    """The resource estimate of a time-domain run (:func:`jaxblade.limits.monte_carlo_estimate`,
    the one the CLI's preflight makes) before anything is allocated: InputError naming
    the option or size furthest above its default (realizations, duration, dt,
    n_elements, n_flap, n_torsion) beyond the machine's memory or the work budget."""
    R, dt, d = (opts.get(k, _TIME_DOMAIN_DEFAULTS[method][k]) for k in ("realizations", "dt", "duration"))
    runs = 1 if opts.get("single_record", False) else R  # the single record: realization 0 only
    s = case.sizes
    sizes = {"realizations": (R, runs / 256), "duration": (d, d / 15.0), "dt": (dt, (1 / 800) / dt),
             "n_elements": (s.n_elements, s.n_elements / 4), "n_flap": (s.n_flap, s.n_flap / 3),
             "n_torsion": (s.n_torsion, s.n_torsion / 2)}
    limits.check_resources(*limits.blame(sizes), **limits.monte_carlo_estimate(runs, d / dt, s.n_state, LANES))


def _onera_mc(case, **opts):
    if opts.get("checkpoint") is not None:
        checks.checkpoint_file(opts["checkpoint"], resume=opts.get("resume", False))
    _time_domain_resources(case, "onera-mc", opts)
    return onera_mc_variance(case, **opts)


def _onera_superposed(case, **opts):
    _time_domain_resources(case, "onera-superposed", opts)
    return superposed_variance(case, **opts)


class Method(NamedTuple):
    """One variance method: ``run(case, **opts)`` (host side, checked), its options
    (name -> check), ``traced(case, **opts)`` for traced cases (None: not
    differentiable), and ``field(case, **opts)``, its run in a rotor's rotationally
    sampled field (None: ``run`` takes it too)."""

    run: Callable
    options: dict
    traced: Callable | None = None
    field: Callable | None = None


#: The variance methods, by name (:func:`variance`).
METHODS: dict[str, Method] = {
    "classical-tf": Method(_classical_tf,
                           dict(_GRID, **_FIELD, tol=_tolerance, max_cycles=_integer(1, 1_000_000),
                                n_realizations=_integer(2, timefreq.MAX_REALIZATIONS), seed=_seed),
                           _classical_tf_traced, _classical_tf_field),
    "classical-exact": Method(_classical_exact, dict(_GRID, **_FIELD, integrator=_integrator), _classical_exact_traced,
                              _classical_exact_field),
    "onera-exact": Method(_onera_exact, dict(_GRID, integrator=_integrator, discrete_dt=_optional_positive),
                          _onera_exact_traced, _onera_exact_field),
    "onera-mc": Method(_onera_mc, dict(_TIME_DOMAIN, chunk=_optional_integer(1), single_record=checks.flag,
                                       checkpoint=_optional_path, resume=checks.flag,
                                       progress=_optional_callable, stop_after_chunks=_optional_integer(1),
                                       devices=_as_given, target_stderr=_optional_tolerance, stall=_as_given)),
    "onera-superposed": Method(_onera_superposed, dict(_TIME_DOMAIN, groups=_optional_integer(1))),
}


def _check_options(method: str, opts: dict) -> dict:
    allowed = METHODS[method].options
    for k, v in opts.items():
        if k == "stall" and k not in allowed:  # a linear method: refused by name, even the linear None
            raise InputError("stall", type(v).__name__, f"no stall model for {method}, a linear method (the "
                             "blade through stall runs with onera-mc)")
        if k not in allowed:
            others = [m for m, spec in METHODS.items() if k in spec.options]
            where = f" ({k} is an option of {', '.join(others)})" if others else ""
            raise InputError(k, v, f"an option of {method}: {', '.join(allowed)}{where}")
        allowed[k](k, v)
    return opts  # as given: the solvers see exactly what the caller wrote


def variance(case: Case, method: str = "onera-exact", **opts) -> VarianceResult:
    """Cyclostationary variance of the tip flap and twist against azimuth.

    case: a :class:`jaxblade.params.Case` (:func:`default_case`); method: a name in
    :data:`METHODS`; opts: that method's options, each checked (an option another
    method takes, or none takes, is an InputError naming it):

    - ``classical-tf`` (the paper's time-frequency method, Eqs. 18-29, classical
      model): n_azimuth (100), steps_per_azimuth, tol (1e-8), max_cycles (2000); with
      u_eta != 0 also n_realizations (16) and seed (0);
    - ``classical-exact``, ``onera-exact`` (the periodic steady state of Eq. 16 /
      Eq. 17 from the monodromy matrix): n_azimuth, steps_per_azimuth, integrator
      ("rk4" or "magnus4"); onera-exact also discrete_dt (s: the exact variance of the
      Monte Carlo's discrete-time system at that step); a rotor case with
      Rotor.turbulence = "rotational" takes onera-exact by RK4 without discrete_dt
      (:func:`jaxblade.periodic.rotational.onera_rotational_variance`), onera-mc and
      onera-superposed, and the classical methods with pair_tol (1e-4: the field's pairs of
      component and harmonic dropped, their input variance at most that fraction of the
      field's at every station) and chunk (64 pairs a compiled batch)
      (:func:`jaxblade.periodic.classical_rotational.classical_rotational_variance`);
    - ``onera-mc`` (direct time-domain Monte Carlo of Eq. 17): realizations (256), seed,
      dt (1/800 s), duration (15 s), azimuth_bins, chunk, single_record, settle_time,
      checkpoint, resume, progress, stop_after_chunks, devices, target_stderr (stop
      when the peak flap variance's relative standard error reaches it), stall (None,
      or a :class:`jaxblade.params.OneraStall`: the blade through stall by RK4, the
      paper's blade or a rotor in forward flight with a body-fixed gust; the other
      methods are linear and refuse it by name); across
      processes with ``jax.distributed`` (:mod:`jaxblade.mc.processes`)
      (:func:`jaxblade.mc.driver.onera_mc_variance`);
    - ``onera-superposed`` (the same Monte Carlo by superposition of deterministic
      runs, with a batch-means standard error): realizations, seed, dt, duration,
      settle_time, groups, azimuth_bins; in the rotationally sampled field by
      superposition of the field's components (:mod:`jaxblade.mc.rotational_superposed`).

    Returns a :class:`jaxblade.results.VarianceResult` (m^2, rad^2, ...), or None where
    onera-mc's stop_after_chunks stopped the run at a checkpoint before its end; its
    info["gust_spectrum"] says whether the gust bins resolve the case's alpha_G
    spectrum (``resolved``: the captured variance within 1 % of the spectrum's
    integral over the band, see ``turbulence.spectra.alpha_resolution``), and its
    info["mode_truncation"] whether the modes asked for hold the response band's
    frequencies to 1 % (``converged``; ``analysis.truncation.band_truncation``). Raises
    InputError for bad input and UnstableSystemError when the system has no
    stationary variance. With traced leaves (under jax transformations) the exact and
    time-frequency methods return JAX arrays and check nothing on the host (see the
    module docstring; classical-tf: forward mode only).
    """
    checks.choice("method", method, tuple(METHODS))
    spec = METHODS[method]
    opts = _check_options(method, opts)
    case = _case(case)
    return _VARIANCE_OF_FLIGHT[build.flight(case)](case, method, spec, opts)


def _nonrotating_variance(case: Case, method: str, spec, opts) -> VarianceResult:
    """:func:`variance` of a case without a rotor (the paper's blade)."""
    if checks.traced(case):
        if spec.traced is None:
            raise InputError("case", "traced leaves", f"concrete values for {method} (a host-side Monte Carlo); "
                             "differentiate classical-exact, onera-exact or classical-tf")
        return _echo(spec.traced(case, **opts), case, method)
    result = spec.run(case, **opts)
    if result is None:  # onera-mc's stop_after_chunks: stopped at a checkpoint, before its end
        return None
    return _with_mode_truncation(_with_gust_resolution(_echo(result, case, method), case), case)


#: The variance methods that take a rotor case (docs/model.md "Forward flight").
ROTOR_METHODS = ("onera-exact", "onera-mc", "onera-superposed", "classical-exact", "classical-tf")
#: The rotor methods that take Rotor.turbulence = "rotational" (the rotationally sampled field).
ROTATIONAL_METHODS = ("onera-exact", "onera-mc", "onera-superposed", "classical-exact", "classical-tf")


def _rotor_variance(case: Case, method: str, spec, opts) -> VarianceResult:
    """:func:`variance` of a rotor case: its limits checked (``systems.build.check_rotor``),
    then the method on ``systems.build.rotor_case(case)`` (the rotor's period and
    reference stream), with the rotor's readings in info["rotor"]."""
    if method not in ROTOR_METHODS:
        raise InputError("method", method, f"one of {', '.join(ROTOR_METHODS)} for a rotor case (Case.rotor set)")
    build.check_rotor(case, rotational=method in ROTATIONAL_METHODS)
    rc = build.rotor_case(case)
    traced = checks.traced(case)
    route = build.excitation(case).choose(bins=_GUST_BINS_ROUTE, field=_FIELD_ROUTE)
    if traced:
        route.check_traced()
        result = spec.traced(rc, **opts)
    else:
        result = route.runner(spec)(rc, **opts)
    if result is None:  # onera-mc's stop_after_chunks: stopped at a checkpoint, before its end
        return None
    rot = case.rotor
    info = dict(inflow="given (Rotor.inflow_ratio)" if rot.thrust_coefficient is None else
                "momentum theory from Rotor.thrust_coefficient (disk at zero incidence)",
                turbulence=rot.turbulence)
    result, info["gust"] = route.gust(result)
    if not traced:  # (info is static metadata: no tracers in it)
        info.update(inflow_ratio=float(rotor.inflow_ratio(rot)),
                    reference_radius_m=float(rotor.R_REF_FRACTION * rotor.tip_radius(case)),
                    reference_speed_m_s=float(rc.flow.u0))
    if method in ("onera-mc", "onera-superposed"):
        info["mean"] = ("the gust response's sample mean only: the deterministic (pitch, inflow) response is "
                        "onera-exact's mean")
    if (not traced and "steps_per_cycle" in result.info and "floquet_growth_rate_per_s" in result.info
            and str(result.info.get("integrator", "")).startswith("rk4")):
        # a stable verdict's sigma_F against RK4's damping of the top mode at its step count
        info.update(stepcount.floquet_step_check(rc, result.info["steps_per_cycle"],
                                                 float(result.info["floquet_growth_rate_per_s"])))
    result = dataclasses.replace(result, info=dict(result.info, rotor=info))
    result = _echo(result, case, method)
    if traced:
        return result
    return _with_mode_truncation(route.resolution(result, case), case)


class _GustBinsRoute:
    """A rotor case's variance in the gust bins of its Gust spectrum (body-fixed)."""

    def check_traced(self) -> None:
        return None

    def runner(self, spec):
        return spec.run

    def gust(self, result):
        """(result, info["rotor"]["gust"])."""
        return result, "body-fixed w_G = U_ref alpha_G, alpha_G the case's Gust spectrum"

    def resolution(self, result, case):
        return _with_gust_resolution(result, case)


class _FieldRoute:
    """A rotor case's variance in its rotationally sampled field."""

    def check_traced(self) -> None:
        raise InputError("case", "traced leaves", "concrete values for the rotationally sampled field (its grid "
                         "and Bessel table are built on the host): differentiate "
                         "jaxblade.periodic.rotational.rotational_variance_curves with a rotational_plan (ONERA) or "
                         "jaxblade.periodic.classical_rotational.classical_rotational_curves with a "
                         "classical_rotational_plan (classical)")

    def runner(self, spec):
        return spec.field or spec.run

    def gust(self, result):
        """(result without its info["field"], that entry: the field's description)."""
        rinfo = dict(result.info)
        gust = rinfo.pop("field", "rotationally sampled field of Rotor.sigma_w, length_scale, "
                         "field_spectrum (info.rotational)")
        return dataclasses.replace(result, info=rinfo), gust

    def resolution(self, result, case):
        return result  # the field is not the case's Gust spectrum: no alpha_G resolution to report


#: _rotor_variance's route for each excitation (``jaxblade.excitation``).
_GUST_BINS_ROUTE, _FIELD_ROUTE = _GustBinsRoute(), _FieldRoute()


#: variance's path for each flight of ``systems.build.flight``.
_VARIANCE_OF_FLIGHT = {build.NONROTATING: _nonrotating_variance, build.FORWARD_FLIGHT: _rotor_variance}


def _echo(result: VarianceResult, case: Case, method: str) -> VarianceResult:
    """The result with the readings of its inputs in its info: the gust PSD's convention
    and, for a classical method, the gust force's scaling (docs/model.md, "The paper's numbers")."""
    info = dict(result.info, psd_convention=case.gust.psd_convention)
    if method.startswith("classical"):
        info["gust_force"] = case.classical.gust_force
    return dataclasses.replace(result, info=info)


def _with_gust_resolution(result: VarianceResult, case: Case) -> VarianceResult:
    """``result`` with info["gust_spectrum"]: how well the gust bins resolve the alpha_G
    spectrum (``turbulence.spectra.alpha_resolution``; resolved False: the bins lose
    or add more than 1 % of the spectrum's variance over the band)."""
    res = alpha_resolution(case.gust)
    if res is None:
        return result
    return dataclasses.replace(result, info=dict(result.info, gust_spectrum=res))


# ------------------------------------------------------------ modes, flutter, lift, fit, sensitivity


def _with_mode_truncation(result: VarianceResult, case: Case) -> VarianceResult:
    """``result`` with info["mode_truncation"]: the modes of its response band against a
    basis with FAN_CHECK_MODES more (``analysis.truncation.band_truncation``; converged
    False, with a note: a mode there off by more than 1 %, or the band reaching beyond the
    basis)."""
    return dataclasses.replace(result, info=dict(result.info,
                                                 mode_truncation=truncation.band_truncation(case, result.info)))


def _case(case) -> Case:
    if not isinstance(case, Case):
        raise InputError("case", type(case).__name__, "a jaxblade.Case (see jaxblade.default_case)")
    return case


def _concrete_only(case, entry: str) -> None:
    """InputError naming ``case`` where its leaves are tracers (jax.jit, grad or vmap
    over a host-side entry point), before a tracer reaches NumPy."""
    if checks.traced(case):
        raise InputError("case", "traced leaves", f"concrete values: {entry}() computes on the host (NumPy "
                         "results) and cannot run under jax.jit, grad or vmap; call it outside the transformation")


def modes(case: Case) -> Modes:
    """The coupled natural modes of ``case.blade`` with ``case.sizes`` (in vacuo,
    gravity included, rotating with ``case.rotor`` where there is one): frequencies
    (Hz, ascending), labels, M-orthonormal vectors. InputError if the blade buckles
    under its own weight (an imaginary frequency). Host-side (NumPy results): not
    under jax.jit/grad/vmap (InputError naming ``case``)."""
    _case(case)
    _concrete_only(case, "modes")
    f, v = standing_frequencies(case, v=True)
    frac = np.asarray(jitted(flap_energy_fraction)(case.blade, case.sizes, v))
    return Modes(frequencies_hz=f, labels=labels_from_flap_fraction(frac), vectors=np.asarray(v),
                 EI=float(np.ravel(case.blade.EI)[0]), K_phi=float(case.blade.K_phi))


#: the most rotation speeds of one fan diagram
MAX_FAN_SPEEDS = 10_000
#: the fastest tip speed of a fan diagram (m/s): ten times a fast rotor's (~250 m/s)
#: and well past any blade material's strength (the hoop stress rho v^2 of steel at
#: 1e4 m/s is ~8e11 Pa)
MAX_TIP_SPEED_M_S = 1.0e4


#: The fan's truncation check (the variance's too: analysis.truncation): (flap, torsion) modes
#: added to the basis, and the relative frequency change above which the Fan carries a note.
FAN_CHECK_MODES = truncation.CHECK_MODES
FAN_TRUNCATION_TOL = truncation.TRUNCATION_TOL


def fan(case: Case, speeds_rad_s, *, progress=None) -> Fan:
    """The fan (Southwell) diagram: the coupled natural frequencies of ``case.blade``
    (``case.sizes``; in vacuo, its gravity included) at each rotation speed Omega_R of
    ``speeds_rad_s`` (rad/s, finite, >= 0; at most MAX_FAN_SPEEDS), at the hub radius
    of ``case.rotor`` (0 where the case has none). docs/model.md section 3.2. Host-side:
    not under jax transformations. progress: None or progress(done, total), called
    after each speed. Each speed is solved a second time with FAN_CHECK_MODES more
    modes: Fan.truncation_rel, and Fan.note where the asked-for modes are off by more
    than FAN_TRUNCATION_TOL."""
    _case(case)
    _concrete_only(case, "fan")
    _optional_callable("progress", progress)
    speeds = np.atleast_1d(checks.numbers("speeds_rad_s", speeds_rad_s, lo=0.0,
                                          allowed="rotation speeds >= 0 (rad/s)"))
    if speeds.ndim != 1 or not 1 <= speeds.size <= MAX_FAN_SPEEDS:
        raise InputError("speeds_rad_s", f"shape {speeds.shape}", f"a list of 1 to {MAX_FAN_SPEEDS} speeds (rad/s)")
    rotor = build.spin(case)  # (a Rotor at zero speed, hub at the axis, for the nonrotating blade)
    reach = float(case.blade.R) + float(rotor.hub_radius)  # m, the tip's radius
    if float(np.max(speeds)) * reach > MAX_TIP_SPEED_M_S:
        raise InputError("speeds_rad_s", float(np.max(speeds)), f"rotation speeds <= {MAX_TIP_SPEED_M_S / reach:.6g} "
                         f"rad/s (a tip speed (R + hub radius) Omega_R <= {MAX_TIP_SPEED_M_S:g} m/s: beyond, no blade "
                         "material holds the centrifugal load, and the stiffening swamps the bending in float64)")
    finer, (nf, nt) = truncation.finer_case(case)  # None: Sizes' MAX_MODES of each already, no check
    sz = case.sizes
    limits.check_resources(*limits.blame({"speeds_rad_s": (speeds.size, speeds.size / 16.0),
                                          "n_flap": (sz.n_flap, sz.n_flap / 3.0),
                                          "n_torsion": (sz.n_torsion, sz.n_torsion / 2.0)}),
                           **limits.fan_estimate(speeds.size, sz.n_dof, sz.n_dof if finer is None else
                                                 finer.sizes.n_dof, sz.n_quad))
    M = np.asarray(jitted(structural_matrices)(case.blade, case.sizes).M)  # rotation leaves M as it is
    M_fine = None if finer is None else np.asarray(jitted(structural_matrices)(finer.blade, finer.sizes).M)
    freqs, labels, prev, trunc = [], [], None, (None if finer is None else 0.0)
    for w in speeds:
        c = dataclasses.replace(case, rotor=dataclasses.replace(rotor, speed=float(w)))
        f, v = standing_frequencies(c, v=True)
        v = np.asarray(v)
        if finer is not None:  # each mode against the finer basis's mode of the same shape
            f_fine, v_fine = standing_frequencies(dataclasses.replace(finer, rotor=c.rotor), v=True)
            rel = truncation.matched_truncation_rel(f, v, case.sizes, f_fine, v_fine, finer.sizes, M_fine)
            trunc = max(trunc, float(np.max(rel)))
        # each column continues the previous speed's mode of the same shape (MAC), so that
        # uncoupled modes cross instead of swapping names where their frequencies pass
        k = np.arange(f.size) if prev is None else assign(prev, v, weight=M)
        f, v = np.asarray(f)[k], v[:, k]
        frac = np.asarray(jitted(flap_energy_fraction)(case.blade, case.sizes, v))
        freqs.append(f)
        labels.append(labels_from_flap_fraction(frac) if prev is None else [labels[0][j] for j in range(f.size)])
        prev = v
        if progress is not None:
            progress(len(freqs), speeds.size)
    note = None
    if trunc is not None and trunc > FAN_TRUNCATION_TOL:
        note = (f"unconverged: with {case.sizes.n_flap} flap and {case.sizes.n_torsion} torsion modes the "
                f"frequencies lie up to {100 * trunc:.3g} % from those of the same modes (by shape) with {nf} flap "
                f"and {nt} torsion modes more (over {100 * FAN_TRUNCATION_TOL:g} %); ask for more modes "
                "(n_flap, n_torsion)")
    return Fan(speeds_rad_s=speeds, frequencies_hz=np.array(freqs), labels=labels,
               hub_radius_m=float(rotor.hub_radius), truncation_rel=trunc, note=note)


def flutter(case: Case, model: str = "onera", *, u_min: float = 0.5, u_max: float = 100.0, n_grid: int = 200,
            xtol: float = 1e-7, progress=None) -> FlutterResult:
    """The blade's flutter (or divergence) speed at mu = 0 (m/s): the lowest u0 in
    [u_min, u_max] where a damped branch becomes undamped, bracketed on a grid of
    ``n_grid`` speeds and refined to ``xtol`` (m/s). model: "onera" (eigenvalues of
    Eq. 17 at mu = 0) or "classical" (Theodorsen, p-k). The case's u0 and mu are
    ignored. See :mod:`jaxblade.analysis.flutter`. A rotor case: :func:`rotor_stability`.
    progress: None or progress(done, total), called after each stage of the search
    (each eigenvalue grid, the refinement)."""
    build.not_for_rotor(_case(case), "flutter", "the u0 sweep of the nonrotating blade; a rotor's stability against "
                        "its rotation speed is jaxblade.rotor_stability")
    return flutter_speed(_case(case), model, u_min=u_min, u_max=u_max, n_grid=n_grid, xtol=xtol,
                         progress=_optional_callable("progress", progress))


def rotor_stability(case: Case, speed_min: float, speed_max: float, *, n_grid: int = 40, xtol: float = 1e-6,
                    progress=None):
    """The stability of a rotor case against its rotation speed: the Floquet growth rate
    of the ONERA forward-flight system at ``n_grid`` speeds Omega_R in [speed_min,
    speed_max] (rad/s; the case's advance ratio, inflow, pitch and hub held), every
    sign change refined to ``xtol`` (relative) and checked at half the step. See
    :mod:`jaxblade.analysis.rotor_stability`. progress: None or progress(done, total),
    called after each speed of the grid and each boundary refined."""
    return rotor_stability_sweep(_case(case), speed_min, speed_max, n_grid=n_grid, xtol=xtol,
                                 progress=_optional_callable("progress", progress))


def lift(*, model: str = "onera", onera: Onera | None = None, u0: float = 20.0, mu: float = 0.1,
         omega: float | None = None, k_omega: float | None = None, theta0: float = math.radians(3.0),
         n_steps: int = 256, b: float = B_TABLE1, rho: float = RHO_AIR, settle_tol: float = 1e-10,
         max_cycles: int = 20_000) -> LiftCycle:
    """L/L0 over one settled cycle of the pulsating stream U = u0 (1 + mu sin Omega t),
    w = phi = 0 (the paper's Figs. 2-3; docs/model.md section 7), L0 = rho b a0 theta0 u0^2.

    model: "classical" (Greenberg/Theodorsen, closed form) or "onera" (the circulation
    equation integrated by RK4 from the steady state at u0 until the transient has
    settled, and checked against the exact periodic start: both within ``settle_tol``,
    else InputError); onera: the coefficients (default NACA 0012, lambda_l = 0.15);
    u0 (m/s), mu (-), omega (rad/s; default 2 pi 5 Hz) or k_omega = Omega b / u0 (-),
    theta0 (rad, nonzero), b (m), rho (kg/m^3); n_steps: samples a cycle (raised for
    ONERA where the lag is fast against the cycle, see analysis.lift.required_steps);
    max_cycles: the longest settling allowed.
    """
    model = checks.choice("model", model, ("classical", "onera"))
    onera = Onera() if onera is None else onera
    if not isinstance(onera, Onera):
        raise InputError("onera", type(onera).__name__, "a jaxblade.Onera")
    u0 = checks.number("u0", u0, lo=0.0, lo_open=True, allowed="a finite speed > 0 (m/s)")
    b = checks.number("b", b, lo=0.0, lo_open=True, allowed="a finite semichord > 0 (m)")
    if omega is not None and k_omega is not None:
        raise InputError("k_omega", k_omega, "either omega or k_omega, not both")
    if k_omega is not None:
        checks.number("k_omega", k_omega, lo=0.0, lo_open=True, allowed="a finite reduced frequency > 0")
        omega = float(omega_from_k(k_omega, b, u0))
    omega = 2 * math.pi * 5.0 if omega is None else omega
    for name, v in (("mu", mu), ("omega", omega), ("theta0", theta0), ("rho", rho)):
        checks.number(name, v)  # a real number (the ranges next)
    checks.lift_cycle_inputs(u0=u0, mu=mu, omega=omega, theta0=theta0, b=b, rho=rho)
    checks.integer("n_steps", n_steps, lo=8, hi=100_000)
    _tolerance("settle_tol", settle_tol)
    checks.integer("max_cycles", max_cycles, lo=1)
    k = omega * b / u0
    settle = None
    if model == "classical":
        t, ratio = classical_lift_cycle(onera, b, rho, u0, mu, omega, theta0, n_steps)
    else:
        n_steps = required_steps(onera.lam, k, minimum=n_steps)
        n_cycles = cycles_to_settle(onera.lam, k, tol=1e-12)
        if n_cycles > max_cycles:
            raise InputError("onera.lam", float(onera.lam),
                             f"a lag that settles within {max_cycles} cycles at k_Omega = {k:.4g} "
                             f"(needs {n_cycles}; lambda >= {2.2 * 27.7 * k / (2 * math.pi * max_cycles):.3g})")
        out = onera_lift_cycle(onera, b, rho, u0, mu, omega, theta0, n_steps, n_cycles=n_cycles)
        t, ratio = out["t"], out["ratio"]
        periodic = onera_lift_cycle(onera, b, rho, u0, mu, omega, theta0, n_steps)["ratio"]
        change = float(out["cycle_change"])
        diff = float(np.max(np.abs(np.asarray(ratio) - np.asarray(periodic))))
        if not (change < settle_tol and diff < settle_tol):
            raise InputError("onera.lam", float(onera.lam), f"a case whose transient settles (cycle change "
                             f"{change:.3g}, distance from the periodic solution {diff:.3g})")
        settle = {"method": "lax.scan RK4 from the steady state at u0, judged by the cycle-to-cycle "
                  "change of L/L0 and checked against the exact periodic start",
                  "cycles": n_cycles, "cycle_change": change, "periodic_difference": diff}
    return LiftCycle(model=model, t=np.asarray(t), ratio=np.asarray(ratio), k_omega=float(k), omega=float(omega),
                     stats={name: float(x) for name, x in cycle_stats(ratio).items()}, settle=settle)


_PROBLEM_OPTIONS = tuple(p for p in inspect.signature(identify.make_problem).parameters if p not in ("target", "fit"))


def fit_onera(target: str = "lift", *, fit=("lam",), start: Onera | None = None, max_iter: int = 200,
              gtol: float = 1e-10, ftol: float = 1e-12, progress=None, **problem) -> identify.FitResult:
    """Fit the ONERA coefficients ``fit`` (Onera field names among lam, a0, s, delta) to
    ``target`` ("lift": the classical L/L0 cycles; "wagner", "kussner": the indicial
    functions; "theodorsen": C(k)) by L-BFGS through the model, from ``start``
    (default NACA 0012). problem: the target's options (u0, mu, k_omega, normalize,
    n_steps, tau_max, n_tau, k_band, n_k; see
    :func:`jaxblade.analysis.identify.make_problem`). progress: None or
    progress(done, total), called after each iteration (total: max_iter). Returns a FitResult."""
    fit = (fit,) if isinstance(fit, str) else fit
    if not isinstance(fit, (tuple, list)) or not all(isinstance(n, str) for n in fit):
        raise InputError("fit", fit, "Onera field names among lam, a0, s, delta")
    if start is not None and not isinstance(start, Onera):
        raise InputError("start", start, "None or a jaxblade.Onera")
    for k, v in problem.items():
        if k not in _PROBLEM_OPTIONS:
            raise InputError(k, v, f"an option of the fit's target: {', '.join(_PROBLEM_OPTIONS)}")
    checks.integer("max_iter", max_iter, lo=1)
    p = identify.make_problem(target, fit=tuple(fit), **problem)
    return identify.fit_onera(p, tuple(fit), start, max_iter=max_iter, gtol=gtol, ftol=ftol,
                              progress=_optional_callable("progress", progress))


def sensitivity(case: Case, method: str = "onera-exact", *, n_azimuth: int = 100, progress=None) -> dict:
    """Values, gradients and elasticities of the exact tip variances (peak and cycle
    mean of sigma_w^2 and sigma_phi^2) with respect to every physical leaf of ``case``
    (reverse mode, one pass). method: "onera-exact" or "classical-exact". A rotor
    case adds the rotor's leaves (its flow's u0, mu, omega, theta0 then have zero
    derivatives: the stream is the rotor's). Checks stability first. See :mod:`jaxblade.analysis.sensitivity`.
    progress: None or progress(done, total), called after each stage (the stability
    check, the values with their gradients)."""
    checks.choice("method", method, ("onera-exact", "classical-exact"))
    checks.integer("n_azimuth", n_azimuth, lo=4, hi=100_000)
    return sensitivities(_case(case), method, n_azimuth=n_azimuth, progress=_optional_callable("progress", progress))
