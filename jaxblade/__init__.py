"""jaxblade: random gust response of flexible rotor blades and wings (nonrotating or in forward flight) in JAX.

The package reads as the pipeline it computes (Tang & Dowell 1995; docs/model.md):

    params, units, checks      the Case pytree (SI), Table 1, the one family of input checks
    structure/                 mode shapes, Galerkin matrices, frequencies, the calibrated blade
    aero/                      Theodorsen/Sears (functions), classical loads, the ONERA element,
                               U(t) (stream)
    turbulence/                spectra, Shinozuka synthesis, sweeps
    systems/                   classical (Eq. 16 per gust bin), onera (Eq. 17 state space):
                               each model assembled once
    integrate/                 RK4, Magnus-4, exact per-step maps, lifted blocks, time grids
    periodic/                  Floquet stability, periodic steady state, Eqs. 27-29,
                               the exact and time-frequency variances
    mc/                        the Monte Carlo driver, superposition, sums, lane batches
    analysis/                  flutter, sensitivities, identification of ONERA, the lift comparison
    api                        default_case, variance(case, method=...), modes, flutter, rotor_stability, lift,
                               fit_onera, sensitivity: the public API, re-exported here
    casefile                   case files <-> Case (load_case), one vocabulary with the JSON echo
    cli/, report/, plots/      the faces: they call the API; the core never imports them

Float64: the first use of any computing part of the package (``jaxblade.variance``,
``from jaxblade import Case``, ``import jaxblade.structure``) switches on
``jax_enable_x64`` for the whole process (:mod:`jaxblade.jax_config`), so that a
caller's own JAX code in the same process also runs in float64 from then on; it is not
scoped, because arrays made under one setting and used under the other would change
dtype mid-computation. The CPU backend's async dispatch is switched off with it
(jax-ml/jax#25861), XLA's concurrency-optimized CPU scheduler (a harmonic-balance
program hung with it) and its newer CPU fusion emitters (the classic one compiles our
programs faster; see :mod:`jaxblade.jax_config`).

The top level is lazy (PEP 562): ``import jaxblade`` alone imports no JAX, so that
``jaxblade --help`` answers at once; each name below is imported when first read.
"""

import importlib.util

from . import errors, units  # noqa: F401  (JAX-free)
from .errors import InputError, UnstableSystemError

__version__ = "0.1.0"

#: public name -> the module it comes from (imported on first use)
_EXPORTS = {
    **dict.fromkeys(["METHODS", "default_case", "fan", "fit_onera", "flutter", "lift", "modes", "rotor_stability",
                     "sensitivity", "variance"], "api"),
    **dict.fromkeys(["Blade", "Case", "Classical", "Flow", "Gust", "Onera", "Rotor", "Sizes", "raw_blade", "OneraStall",
                     "StallBreakPoint", "StallCoefficients", "StallLoad", "StallTable"], "params"),
    **dict.fromkeys(["Fan", "LiftCycle", "Modes", "StallLoop", "VarianceResult"], "results"),
    "stall_loop": "analysis.stall",
    **dict.fromkeys(["fit_stall", "StallFitResult"], "analysis.identify"),
    **dict.fromkeys(["tip_distribution", "TipDistribution"], "analysis.distribution"),
    **dict.fromkeys(["calibrated_blade", "default_blade"], "structure.calibrate"),
    "natural_frequencies": "structure.galerkin",
}
#: public name -> (module, its name there)
_ALIASES = {"load_case": ("casefile", "read_case")}

__all__ = [
    "default_case", "load_case", "variance", "METHODS", "modes", "fan", "flutter", "rotor_stability", "lift", "fit_onera", "sensitivity", "Fan",
    "Blade", "Case", "Classical", "Flow", "Gust", "Onera", "Rotor", "Sizes", "VarianceResult", "Modes", "LiftCycle",
    "InputError", "UnstableSystemError", "raw_blade", "calibrated_blade", "default_blade",
    "natural_frequencies", "units", "stall_loop", "StallLoop", "OneraStall", "StallBreakPoint", "StallCoefficients",
    "StallLoad", "StallTable", "tip_distribution", "TipDistribution", "fit_stall", "StallFitResult",
]


def __getattr__(name: str):
    """The public names (and the subpackages, ``jaxblade.structure`` ...) on first use."""
    if name in _EXPORTS or name in _ALIASES:
        module, attr = _ALIASES.get(name) or (_EXPORTS[name], name)
        value = getattr(importlib.import_module(f"{__name__}.{module}"), attr)
    elif not name.startswith("__") and importlib.util.find_spec(f"{__name__}.{name}") is not None:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
