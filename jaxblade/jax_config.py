"""JAX's process-wide settings that the package needs, applied once when any module of
ours that uses JAX is imported (each of them imports this module first, directly or
through :mod:`jaxblade.checks` / :mod:`jaxblade.params`; tests/test_imports.py checks it).

Float64 (``jax_enable_x64``) is switched on for the whole process: the physics needs
it (the exact variances' Floquet sums lose their digits in float32). It is not scoped:
arrays made under one setting and used under another change dtype mid-computation.
A caller's own JAX code in the same process therefore also runs in float64 after
``import jaxblade`` has loaded any computing part of the package.

The CPU backend's async dispatch is switched off: with it, a host read of a result
(np.asarray) can wait forever on a buffer that never becomes ready (jax-ml/jax#25861,
seen here in eager lax.scan calls), and on 2 cores it buys nothing.
"""

import jax

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_cpu_enable_async_dispatch", False)
