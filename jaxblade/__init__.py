"""jaxblade: random gust response of a flexible nonrotating rotor blade in JAX.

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

Float64 is switched on at import: the physics needs it. The CPU backend's async
dispatch is switched off: with it, a host read of a result (np.asarray) can wait forever
on a buffer that never becomes ready (jax-ml/jax#25861, seen here in eager lax.scan
calls), and on 2 cores it buys nothing.
"""

import jax as _jax

_jax.config.update("jax_enable_x64", True)
_jax.config.update("jax_cpu_enable_async_dispatch", False)

from . import units  # noqa: E402
from .api import METHODS, default_case, fan, fit_onera, flutter, lift, modes, rotor_stability, sensitivity, variance  # noqa: E402
from .casefile import read_case as load_case  # noqa: E402
from .errors import InputError, UnstableSystemError  # noqa: E402
from .params import Blade, Case, Classical, Flow, Gust, Onera, Rotor, Sizes, raw_blade  # noqa: E402
from .results import Fan, LiftCycle, Modes, VarianceResult  # noqa: E402
from .structure.calibrate import calibrated_blade, default_blade  # noqa: E402
from .structure.galerkin import natural_frequencies  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "default_case", "load_case", "variance", "METHODS", "modes", "fan", "flutter", "rotor_stability", "lift", "fit_onera", "sensitivity", "Fan",
    "Blade", "Case", "Classical", "Flow", "Gust", "Onera", "Rotor", "Sizes", "VarianceResult", "Modes", "LiftCycle",
    "InputError", "UnstableSystemError", "raw_blade", "calibrated_blade", "default_blade",
    "natural_frequencies", "units",
]
