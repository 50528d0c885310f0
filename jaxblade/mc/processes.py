"""The Monte Carlo across processes: JAX's multi-controller runtime (``jax.distributed``).

Every process runs the same program (SPMD). In each ``kernel.step`` the lane batches
are cut into one contiguous share per process (:func:`share`); a process computes its
share on its own local devices (``sharding``), then every process publishes its
per-lane-batch sums to the distributed key-value store of JAX's coordination service
and reads everybody's, in process order, so that every process holds all the sums in
realization order and adds them exactly as one process with one device would
(``sums.Accumulator``): the same bits whatever the process and device counts, and
every process takes the same decisions (a target standard error, a divergence).

Why the key-value store and not ``multihost_utils.process_allgather``: the allgather is
an XLA computation across processes (on CPUs it needs the gloo collectives), and a
lost peer leaves it waiting inside XLA; the store moves the same few kB of sums per
chunk with reads that return every POLL_S, between which a lost peer is noticed
(:class:`Group`). Only the sums cross the network, never states or records.

Failures, each a DistributedError (the CLI: one line on stderr, exit 2), not a hang:

- joining (:func:`connect`): a process that cannot reach the coordinator, a process
  count or id that does not match, or a process that does not start, within
  ``timeout_s`` (default DEFAULT_TIMEOUT_S). JAX's own ``initialize`` aborts the
  process on these (a fatal log, not an exception), so the processes first meet on
  the coordinator's port (:func:`_rendezvous`: each sends its count and id), then
  call ``jax.distributed.initialize`` with the same timeout;
- a lost peer during the run: every process writes a heartbeat key every HEARTBEAT_S;
  a process waiting for sums whose sender's heartbeat has not moved for
  ``lost_after_s`` (default LOST_AFTER_S) stops. If the coordinator (process 0)
  itself dies, JAX's runtime terminates the others (its fatal error, at once).

Recoverability (``jax_enable_recoverability``) is switched on so that a lost worker
is reported to us instead of aborting every process.
"""

from __future__ import annotations

import atexit
import io
import os
import socket
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from ..checks import integer, number
from ..choices import DEFAULT_TIMEOUT_S, ENV
from ..errors import DistributedError, InputError

__all__ = ["Group", "connect", "group", "share", "settings", "DEFAULT_TIMEOUT_S", "LOST_AFTER_S", "ENV"]

#: Seconds without a heartbeat after which a peer counts as lost.
LOST_AFTER_S = 20.0
#: Heartbeat interval and store-read poll interval (s).
HEARTBEAT_S = 1.0
POLL_S = 0.5

_PREFIX = "jaxblade"
_GROUP = None


def share(n: int, count: int, index: int) -> tuple[int, int]:
    """(lo, hi): process ``index`` of ``count`` takes items lo..hi-1 of n (contiguous,
    sizes differing by at most one)."""
    return n * index // count, n * (index + 1) // count


def _pack(tree: dict | None) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **({} if tree is None else {k: np.asarray(v) for k, v in tree.items()}))
    return buf.getvalue()


def _unpack(b: bytes) -> dict | None:
    with np.load(io.BytesIO(b), allow_pickle=False) as z:
        d = {k: z[k] for k in z.files}
    return d or None


@dataclass
class Group:
    """The processes of a ``jax.distributed`` run as seen from one of them: ``index``
    (jax.process_index()), ``count`` (jax.process_count()), the runtime's client.
    ``allgather`` and ``broadcast`` go through the key-value store, each call with its
    own keys (the calls come in the same order on every process)."""

    index: int
    count: int
    client: object
    lost_after_s: float = LOST_AFTER_S
    _seq: int = 0
    _seen: dict = field(default_factory=dict)

    def __post_init__(self):
        self._beat()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beats, daemon=True, name="jaxblade-heartbeat")
        self._thread.start()
        # stopped before the interpreter ends: a daemon thread caught inside the runtime's
        # C++ at exit aborts the process
        atexit.register(self.close)

    def close(self) -> None:
        """Stop the heartbeat (at exit; the peers then see this process as gone)."""
        self._stop.set()
        self._thread.join(timeout=10.0)

    def _beat(self):
        self.client.key_value_set(f"{_PREFIX}/hb/{self.index}", repr(time.monotonic()), allow_overwrite=True)

    def _beats(self):
        while not self._stop.wait(HEARTBEAT_S):
            try:
                self._beat()
            except Exception:  # noqa: BLE001 - the service is gone: the waiters will say so
                return

    def _alive(self, q: int) -> None:
        try:
            hb = self.client.key_value_try_get(f"{_PREFIX}/hb/{q}")
        except Exception:  # noqa: BLE001 - no beat yet
            hb = None
        now = time.monotonic()
        last = self._seen.get(q)
        if last is None or last[0] != hb:
            self._seen[q] = (hb, now)
        elif now - last[1] > self.lost_after_s:
            raise DistributedError(f"process {q} of {self.count} stopped responding (no heartbeat for "
                                   f"{self.lost_after_s:g} s); this run stops here, its checkpoint (if any) "
                                   "holds the last finished chunk")

    def _get(self, key: str, q: int) -> bytes:
        while True:
            try:
                return self.client.blocking_key_value_get_bytes(key, int(POLL_S * 1000))
            except Exception as exc:  # noqa: BLE001 - JaxRuntimeError
                if "DEADLINE_EXCEEDED" not in str(exc):
                    raise DistributedError(f"process {self.index}: the coordinator is unreachable "
                                           f"({' '.join(str(exc).split())[:200]})") from None
            self._alive(q)

    def allgather(self, tree: dict | None) -> list:
        """Every process's ``tree`` (a dict of arrays, or None), in process order."""
        self._seq += 1
        base = f"{_PREFIX}/g{self._seq}"
        self.client.key_value_set_bytes(f"{base}/{self.index}", _pack(tree))
        out = [tree if q == self.index else _unpack(self._get(f"{base}/{q}", q)) for q in range(self.count)]
        # every process has read this process's keys of two calls ago (it has sent its
        # keys of the last call, which it does only after reading those): free them
        old = [f"{_PREFIX}/g{self._seq - 2}/{self.index}"]
        if self.index == 0:
            old.append(f"{_PREFIX}/b{self._seq - 2}")
        for k in old:
            try:
                self.client.key_value_delete(k)
            except Exception:  # noqa: BLE001 - not there
                pass
        return out

    def broadcast(self, tree: dict | None) -> dict | None:
        """Process 0's ``tree`` on every process."""
        self._seq += 1
        key = f"{_PREFIX}/b{self._seq}"
        if self.index == 0:
            self.client.key_value_set_bytes(key, _pack(tree))
            return tree
        return _unpack(self._get(key, 0))


def group() -> Group | None:
    """The Group of this process when a ``jax.distributed`` run of two or more
    processes is initialized (by :func:`connect` or by the caller's own
    ``jax.distributed.initialize``), else None. A peer counts as lost after
    LOST_AFTER_S without a heartbeat, or the seconds in $JAXBLADE_LOST_AFTER."""
    global _GROUP
    from jax._src.distributed import global_state

    if global_state.client is None or (global_state.num_processes or 1) < 2:
        return None
    if _GROUP is None or _GROUP.client is not global_state.client:
        _GROUP = Group(index=int(global_state.process_id), count=int(global_state.num_processes),
                       client=global_state.client, lost_after_s=_lost_after())
    return _GROUP


def settings(coordinator=None, num_processes=None, process_id=None, timeout_s=None, *, environ=None):
    """(coordinator "HOST:PORT", num_processes, process_id, timeout_s) from the options,
    else the environment (ENV), else JAX's cluster detection (SLURM, Open MPI, ...:
    ``jax._src.clusters``) when it finds a job of two or more processes; None for the
    first three when the run is one process. InputError for a malformed value."""
    env = os.environ if environ is None else environ
    coordinator = coordinator or env.get(ENV["coordinator"]) or None
    if num_processes is None and env.get(ENV["num_processes"]):
        num_processes = _env_int(ENV["num_processes"], env)
    if process_id is None and env.get(ENV["process_id"]):
        process_id = _env_int(ENV["process_id"], env)
    name = "--connect-timeout"
    if timeout_s is None and env.get(ENV["timeout_s"]):
        timeout_s, name = _env_float(ENV["timeout_s"], env), ENV["timeout_s"]
    if timeout_s is None:
        timeout_s = DEFAULT_TIMEOUT_S
    timeout_s = number(name, timeout_s, lo=0.0, lo_open=True, hi=86400.0,
                       allowed="a time > 0 (s), at most a day")
    if coordinator is None and num_processes is None and process_id is None:
        coordinator, num_processes, process_id = _detected(timeout_s)
        if num_processes is None or num_processes < 2:
            return None, None, None, timeout_s
    if coordinator is None or num_processes is None or process_id is None:
        raise InputError("--coordinator", coordinator, "all three of --coordinator HOST:PORT, --num-processes N "
                         f"and --process-id I (or {', '.join(list(ENV.values())[:3])}); got num-processes "
                         f"{num_processes}, process-id {process_id}")
    host, _, port = str(coordinator).rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise InputError("--coordinator", coordinator, "HOST:PORT, a host name or address and a port 1..65535")
    n = integer("--num-processes", num_processes, lo=1, hi=100_000)
    i = integer("--process-id", process_id, lo=0, hi=n - 1, allowed=f"an integer in [0, {n - 1}] (one less than "
                "--num-processes)")
    return str(coordinator), n, i, timeout_s


def _lost_after() -> float:
    v = os.environ.get(ENV["lost_after_s"])
    if not v:
        return LOST_AFTER_S
    return number(ENV["lost_after_s"], _env_float(ENV["lost_after_s"], os.environ), lo=1.0, hi=86400.0,
                  allowed="seconds in [1, 86400]")


def _env_int(name, env):
    try:
        return int(env[name])
    except ValueError:
        raise InputError(name, env[name], "an integer") from None


def _env_float(name, env):
    try:
        return float(env[name])
    except ValueError:
        raise InputError(name, env[name], "a number (seconds)") from None


def _detected(timeout_s):
    from jax._src import clusters

    envs = [e for e in clusters.ClusterEnv._cluster_types if not e.opt_in_only_method and e.is_env_present()]
    if not envs:
        return None, None, None
    e = envs[0]
    n = e.get_process_count()
    if n is None or n < 2:
        return None, n, None
    addr = e.get_coordinator_address(timeout_secs=int(timeout_s),
                                     override_coordinator_port=os.environ.get("JAX_COORDINATOR_PORT"))
    return addr, n, e.get_process_id()


def connect(coordinator=None, num_processes=None, process_id=None, timeout_s=None) -> Group | None:
    """Join a ``jax.distributed`` run (before anything else starts JAX's backends):
    the options, else the environment or the cluster (:func:`settings`). Returns the
    Group, or None for a run of one process. DistributedError if the processes do not
    all meet within timeout_s."""
    coordinator, n, i, timeout_s = settings(coordinator, num_processes, process_id, timeout_s)
    if coordinator is None or n == 1:
        return None
    import jax

    _rendezvous(coordinator, n, i, timeout_s)
    jax.config.update("jax_enable_recoverability", True)
    jax.distributed.initialize(coordinator_address=coordinator, num_processes=n, process_id=i,
                               initialization_timeout=int(max(1, round(timeout_s))),
                               heartbeat_timeout_seconds=int(max(2, round(_lost_after()))),
                               shutdown_timeout_seconds=int(max(2, round(timeout_s))))
    atexit.register(_leave, i, n, timeout_s)  # runs before JAX's own shutdown (atexit is last in, first out)
    return group()


def _leave(i: int, n: int, timeout_s: float) -> None:
    """Leave in order: the workers disconnect first, process 0 (whose process holds
    JAX's coordination service) waits for them (at most timeout_s), so that no worker
    finds the service gone, which JAX's runtime treats as fatal."""
    import jax
    from jax._src.distributed import global_state

    client = global_state.client
    if client is None:
        return
    if i != 0:
        jax.distributed.shutdown()
        return

    def wait():
        while len(client.get_live_nodes(list(range(n)))) > 1:
            time.sleep(0.1)

    t = threading.Thread(target=wait, daemon=True)
    t.start()
    t.join(timeout_s)
    jax.distributed.shutdown()


def _rendezvous(coordinator: str, n: int, i: int, timeout_s: float) -> None:
    """Meet on the coordinator's port before JAX's service binds it: process 0 accepts
    a line "jaxblade N I" from each other process and answers "ok" once all N - 1
    have come with its N and distinct ids, else "error ..."; DistributedError on
    every process if that does not happen within timeout_s."""
    host, _, port = coordinator.rpartition(":")
    host, port = host.strip("[]"), int(port)
    deadline = time.monotonic() + timeout_s
    what = f"process {i} of {n}"
    if i == 0:
        _serve(port, n, deadline, timeout_s)
        return
    while True:
        try:
            s = socket.create_connection((host, port), timeout=max(0.1, deadline - time.monotonic()))
            break
        except OSError:
            if time.monotonic() > deadline:
                raise DistributedError(f"{what}: cannot reach the coordinator {coordinator} within "
                                       f"{timeout_s:g} s") from None
            time.sleep(0.2)
    with s:
        s.settimeout(max(0.1, deadline - time.monotonic()))
        try:
            s.sendall(f"jaxblade {n} {i}\n".encode())
            reply = s.makefile("r").readline().strip()
        except OSError:
            reply = ""
    if reply.startswith("error "):
        raise DistributedError(f"{what}: {reply[6:]}")
    if reply != "ok":
        raise DistributedError(f"{what}: the coordinator {coordinator} gave no answer within {timeout_s:g} s "
                               "(another process missing, or not a jaxblade run)")


def _serve(port: int, n: int, deadline: float, timeout_s: float) -> None:
    srv = socket.create_server(("", port), family=socket.AF_INET6 if socket.has_dualstack_ipv6() else socket.AF_INET,
                               dualstack_ipv6=socket.has_dualstack_ipv6(), reuse_port=False)
    conns, ids, error = [], set(), None
    try:
        while len(ids) < n - 1 and error is None:
            left = deadline - time.monotonic()
            if left <= 0:
                error = (f"only {len(ids) + 1} of {n} processes joined within {timeout_s:g} s "
                         f"(process ids present: {sorted(ids | {0})})")
                break
            srv.settimeout(left)
            try:
                c, _ = srv.accept()
            except (socket.timeout, OSError):
                continue
            c.settimeout(max(0.1, deadline - time.monotonic()))
            try:
                parts = c.makefile("r").readline().split()
            except OSError:
                c.close()
                continue
            conns.append(c)
            if len(parts) != 3 or parts[0] != "jaxblade":
                continue
            pn, pi = int(parts[1]), int(parts[2])
            if pn != n:
                error = f"process {pi} was started with --num-processes {pn}, process 0 with {n}"
            elif pi in ids or pi == 0:
                error = f"two processes were started with --process-id {pi}"
            ids.add(pi)
        for c in conns:
            try:
                c.sendall(b"ok\n" if error is None else f"error {error}\n".encode())
            except OSError:
                pass
        for c in conns:  # the workers close first: the port is left free for JAX's service
            try:
                c.settimeout(2.0)
                c.recv(1)
            except OSError:
                pass
            c.close()
    finally:
        srv.close()
    if error is not None:
        raise DistributedError(f"process 0 of {n}: {error}")
