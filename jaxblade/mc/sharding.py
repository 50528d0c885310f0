"""Monte Carlo realizations spread over every JAX device, with results identical to
one device for the same seed.

The realizations 0..R-1 are cut into chunks of a fixed size C (the last one padded
with realizations of weight 0). A 1-D device mesh with the axis ``'realizations'``
(:func:`realization_mesh`) holds the chunk axis; :func:`jax.shard_map` runs, on each
device, a sequential ``lax.map`` of the same per-chunk function over its own chunks,
and returns one set of additive sums per chunk. Nothing is reduced across devices
inside the computation: the per-chunk sums are gathered (:func:`gather`) and added
in chunk order on the host (:class:`jaxblade.mc.sums.Accumulator`), so that the arithmetic,
and hence every bit of the result, is the same on 1, 2 or 64 devices. (A psum
across devices would add in a device-count-dependent order and change the last
bits.) The chunk count is padded up to a multiple of the device count with chunks
of weight 0, which are dropped.

Realization r draws its phases from (key, r) only
(:func:`jaxblade.turbulence.synthesis.realization_phases`), so which device computes
it does not matter.

Several hosts (``jax.distributed``): start every process with
``jax.distributed.initialize(coordinator_address="host0:1234", num_processes=H,
process_id=h)`` (or from the cluster's environment, SLURM / Cloud TPU, with no
arguments) before any other JAX call; ``jax.devices()`` then lists the devices of
all hosts, and :func:`realization_mesh` over them is a global mesh. Each process
runs the same program (SPMD): the index array is built identically on every host
and placed with :func:`jax.make_array_from_callback` so that each host supplies only
its addressable shards (done here). The per-chunk sums come back as a globally
sharded array; :func:`gather` uses ``jax.experimental.multihost_utils.
process_allgather`` when there are several processes, so every host sees all the
chunk sums and adds them in the same order. Only the chunk sums cross the network
(a few kB per chunk), never the states or the records.
"""

from __future__ import annotations

import functools

import jax
import numpy as np
from jax.experimental import multihost_utils
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from ..checks import integer
from ..errors import InputError

__all__ = ["AXIS", "resolve_devices", "realization_mesh", "chunk_layout", "sharded_chunk_sums", "gather"]

#: The mesh axis the realizations (chunks of them) are spread over.
AXIS = "realizations"


def resolve_devices(devices=None) -> list:
    """The devices a Monte Carlo run spreads its chunks over: None for every local
    device (``jax.local_devices()``; on a CPU, ``JAX_NUM_CPU_DEVICES=2`` makes one
    device per core), "first" for the first local one, "all" for ``jax.devices()``
    (every device of every process, with ``jax.distributed``), or a non-empty list of
    jax devices. InputError otherwise."""
    if devices is None:
        return jax.local_devices()
    if isinstance(devices, str) and devices == "first":
        return jax.local_devices()[:1]
    if isinstance(devices, str) and devices == "all":
        return jax.devices()
    if isinstance(devices, (list, tuple)) and devices and all(isinstance(d, jax.Device) for d in devices):
        return list(devices)
    raise InputError("devices", devices,
                     "None (every local device), 'first', 'all' or a non-empty list of jax devices")


def realization_mesh(devices=None) -> Mesh:
    """A 1-D mesh with the axis 'realizations' over ``resolve_devices(devices)``."""
    return Mesh(np.array(resolve_devices(devices)), (AXIS,))


def chunk_layout(realizations: int, chunk: int, n_devices: int, start: int = 0):
    """(indices (Q, C) uint32, weights (Q, C) float64, n_chunks): the realization
    indices r = start + q C + c of Q chunks, Q = n_chunks padded up to a multiple of
    n_devices; weight 1 for r < start + realizations, else 0. Host side (NumPy)."""
    integer("realizations", realizations, lo=1)
    integer("chunk", chunk, lo=1)
    integer("n_devices", n_devices, lo=1)
    integer("start", start, lo=0)
    n_chunks = -(-realizations // chunk)
    Q = -(-n_chunks // n_devices) * n_devices
    if start + Q * chunk > 2**32:
        raise InputError("realizations", realizations, f"realization indices below 2^32 (from {start})")
    idx = (start + np.arange(Q * chunk, dtype=np.uint64)).astype(np.uint32).reshape(Q, chunk)
    w = (idx.astype(np.uint64) < start + realizations).astype(np.float64)
    return idx, w, n_chunks


@functools.lru_cache(maxsize=64)
def _compiled(fn, mesh: Mesh):
    spec = PartitionSpec(AXIS)

    def local(args, idx, w):
        # the same per-chunk program on every device, one chunk after another
        return jax.lax.map(lambda iw: fn(args, iw[0], iw[1]), (idx, w))

    sm = jax.shard_map(local, mesh=mesh, in_specs=(PartitionSpec(), spec, spec), out_specs=spec, check_vma=False)
    return jax.jit(sm)


def _place(a: np.ndarray, sharding: NamedSharding):
    # works on one host and on several (each process supplies its addressable shards)
    return jax.make_array_from_callback(a.shape, sharding, lambda i: a[i])


def sharded_chunk_sums(fn, args, realizations: int, chunk: int, *, devices=None, start: int = 0):
    """Per-chunk results of ``fn`` over realizations start..start+realizations-1, spread over
    the devices of :func:`realization_mesh` (devices).

    fn(args, r, w) -> pytree of arrays: r (chunk,) uint32 realization indices,
    w (chunk,) float64 weights (0 for padding); must be a hashable, module-level
    function (it keys the compilation cache) whose result is additive over chunks.
    args: a pytree (replicated on every device; e.g. the run's constant data and the
    key). Returns the pytree with a leading axis of n_chunks = ceil(R / chunk)
    (padding chunks dropped), sharded over the mesh: combine it in chunk order after
    :func:`gather`.
    """
    mesh = realization_mesh(devices)
    idx, w, n_chunks = chunk_layout(realizations, chunk, mesh.size, start)
    sh = NamedSharding(mesh, PartitionSpec(AXIS))
    rep = NamedSharding(mesh, PartitionSpec())
    args = jax.device_put(args, rep)
    out = _compiled(fn, mesh)(args, _place(idx, sh), _place(w, sh))
    return jax.tree_util.tree_map(lambda a: a[:n_chunks], out)


def gather(tree, device=None):
    """Every chunk's sums on one device (``device``, default the first local one),
    in chunk order; across processes by ``process_allgather``."""
    if jax.process_count() > 1:
        tree = multihost_utils.process_allgather(tree, tiled=True)
    device = device or jax.local_devices()[0]
    return jax.device_put(tree, device)
