"""jaxblade: random gust response of a flexible nonrotating rotor blade in JAX.

The pipeline (Tang & Dowell 1995; see docs in MODEL.md):
params/units -> structure -> aero -> turbulence -> statespace -> integrate -> stats
-> timefreq / exact -> identify; cli, plots and report sit on top.

Float64 is switched on at import: the physics needs it. The CPU backend's async
dispatch is switched off: with it, a host read of a result (np.asarray) can wait forever
on a buffer that never becomes ready (jax-ml/jax#25861, seen here in eager lax.scan
calls), and on 2 cores it buys nothing.
"""

import jax as _jax

_jax.config.update("jax_enable_x64", True)
_jax.config.update("jax_cpu_enable_async_dispatch", False)

from . import units  # noqa: E402
from .errors import InputError, UnstableSystemError  # noqa: E402
from .params import Blade, Case, Flow, Gust, Onera, Sizes, raw_blade  # noqa: E402
from .structure.calibrate import calibrated_blade, default_blade
from .structure.galerkin import natural_frequencies  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "Blade", "Case", "Flow", "Gust", "Onera", "Sizes", "InputError", "UnstableSystemError",
    "raw_blade", "calibrated_blade", "default_blade", "natural_frequencies", "units",
]
