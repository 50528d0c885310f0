"""The Monte Carlo across processes (jax.distributed, jaxblade.mc.processes; issue 19).

3 real processes on 127.0.0.1 (CPU, one device each) give the bits of one process
with one device (the test's own); a worker killed mid-run stops the others with a one-line
error (bounded by the lost-peer timeout), and the checkpoint that process 0 wrote
resumes in one process to the uninterrupted result. The CLI's joining errors (an
unreachable coordinator, a count that does not match) exit 2 with one line.

Small sizes: an 8-state blade, 1 s records, 300 realizations = 3 lane batches.
"""

import contextlib
import io
import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from jaxblade.errors import InputError
from jaxblade.mc import processes
from jaxblade.params import Sizes
from jaxblade.structure.calibrate import default_blade

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIELDS = ("var_w", "var_phi", "stderr_var_w", "stderr_var_phi", "var_wdot", "var_phidot", "mean_w", "mean_phi")

#: the run (``grp``: this process's Group, None for one process); prints process 0's result
BODY = textwrap.dedent("""
    import json, sys
    import jax
    from dataclasses import replace
    from jaxblade.params import Case, Sizes, raw_blade
    from jaxblade.mc.driver import onera_mc_variance

    sizes = Sizes(n_flap=2, n_torsion=1, n_elements=2)
    kw, (EI, K_phi) = json.loads(sys.argv[1]), json.loads(sys.argv[2])
    case = Case(blade=replace(raw_blade(), EI=EI, K_phi=K_phi), sizes=sizes)
    r = onera_mc_variance(case, seed=3, duration=1.0, settle_time=0.25, azimuth_bins=20, **kw)
    if grp is None or grp.index == 0:
        out = {f: getattr(r, f).tolist() for f in %r}
        out.update(processes=jax.process_count(), local_devices=len(jax.local_devices()), info=r.info)
        json.dump(out, sys.stdout)
""" % (FIELDS,))
SCRIPT = textwrap.dedent("""
    import json, sys
    from jaxblade.mc import processes
    grp = processes.connect()  # from JAXBLADE_COORDINATOR / _NUM_PROCESSES / _PROCESS_ID
""") + BODY


def _calibration():
    """The default blade's (EI, K_phi) at the scripts' sizes, as JSON: computed once here
    (JSON floats round-trip bit for bit), so that each process does not calibrate again
    (a compile of several seconds per process; the processes are the fact here)."""
    b = default_blade(sizes=Sizes(n_flap=2, n_torsion=1, n_elements=2))
    return json.dumps([b.EI, b.K_phi])


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env(n=None, i=None, port=None, **extra):
    env = dict(os.environ, PYTHONPATH=ROOT, JAX_PLATFORMS="cpu", JAX_NUM_CPU_DEVICES="1", OPENBLAS_NUM_THREADS="1",
               JAXBLADE_NO_CACHE="1", **extra)
    flags = " ".join(f for f in env.get("XLA_FLAGS", "").split() if "force_host_platform_device_count" not in f)
    env["XLA_FLAGS"] = flags
    for k in processes.ENV.values():
        env.pop(k, None)
    if n is not None:
        env.update(JAXBLADE_COORDINATOR=f"127.0.0.1:{port}", JAXBLADE_NUM_PROCESSES=str(n),
                   JAXBLADE_PROCESS_ID=str(i), JAXBLADE_CONNECT_TIMEOUT="120")
    return env


def _start(n, kw, **extra):
    port = _free_port()
    argv = [sys.executable, "-c", SCRIPT, json.dumps(kw), _calibration()]
    return [subprocess.Popen(argv, cwd=ROOT, env=_env(n, i, port, **extra),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in range(n)]


def _finish(procs, timeout=900):
    outs = [p.communicate(timeout=timeout) for p in procs]
    for p, (_, err) in zip(procs, outs):
        assert p.returncode == 0, err[-3000:]
    assert all(o == "" for o, _ in outs[1:])  # only process 0 prints
    return json.loads(outs[0][0])


def _one(kw):
    """The run in this process (one process, one device): its programs compile once here
    for every call, where a new process would start JAX and trace them again."""
    buf, argv = io.StringIO(), sys.argv
    sys.argv = ["-c", json.dumps(kw), _calibration()]
    try:
        with contextlib.redirect_stdout(buf):
            exec(compile(BODY, "<BODY>", "exec"), {"grp": None})
    finally:
        sys.argv = argv
    return json.loads(buf.getvalue())


def _same(a, b):
    for f in FIELDS:
        assert np.array_equal(np.array(a[f]), np.array(b[f])), f  # JSON floats round-trip: equal bits


@pytest.mark.slow
def test_three_processes_give_the_bits_of_one():
    # three processes (not a power of two); two run in the killed-worker test below
    kw = dict(realizations=300)
    one = _one(kw)
    assert (one["processes"], one["local_devices"]) == (1, 1)
    for n in (3,):
        got = _finish(_start(n, kw))
        assert got["processes"] == n and got["local_devices"] == 1
        _same(one, got)
        assert got["info"]["realizations"] == 300


@pytest.mark.slow
def test_a_killed_worker_stops_the_run_and_its_checkpoint_resumes(tmp_path):
    """Over 60 s on 2 cores: two processes (and then a resuming one) each start JAX and
    compile; 6 chunks of 128 so that the kill lands mid-run after a checkpoint."""
    ck = str(tmp_path / "run.npz")
    total = 6 * 128
    kw = dict(realizations=total, chunk=128, checkpoint=ck)
    procs = _start(2, kw, JAXBLADE_LOST_AFTER="5")
    try:
        deadline = time.monotonic() + 240
        while not os.path.exists(ck):
            assert all(p.poll() is None for p in procs), procs[0].communicate()[1][-2000:]
            assert time.monotonic() < deadline, "no checkpoint within 240 s"
            time.sleep(0.01)
        procs[1].send_signal(signal.SIGKILL)
        t_kill = time.monotonic()
        out, err = procs[0].communicate(timeout=120)  # not a hang: the lost-peer timeout (5 s) and a poll
        waited = time.monotonic() - t_kill
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    assert procs[0].returncode != 0 and out == ""
    assert "DistributedError" in err and "process 1 of 2 stopped responding" in err, err[-2000:]
    assert waited < 100, waited
    with np.load(ck, allow_pickle=False) as st:
        done = int(st["count"])
    assert 128 <= done < total and done % 128 == 0
    # another process count: one process (this one) resumes it, and gets the uninterrupted bits
    resumed = _one(dict(kw, resume=True))
    fresh = _one(dict(realizations=total, chunk=512))
    _same(fresh, resumed)
    assert resumed["info"]["realizations"] == total


def _cli(args, env, timeout=120):
    return subprocess.run([sys.executable, "-m", "jaxblade", "variance", "--method", "onera-mc", *args], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
def test_unreachable_coordinator_exits_2_with_one_line():
    t = time.monotonic()
    p = _cli(["--coordinator", f"127.0.0.1:{_free_port()}", "--num-processes", "2", "--process-id", "1",
              "--connect-timeout", "2"], _env())
    assert p.returncode == 2, p.stderr[-2000:]
    assert p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert lines[-1].startswith("jaxblade: distributed: process 1 of 2: cannot reach the coordinator 127.0.0.1:")
    assert "within 2 s" in lines[-1]
    assert time.monotonic() - t < 100


@pytest.mark.slow  # three CLI processes
def test_a_count_that_does_not_match_exits_2():
    port = _free_port()
    env = _env()
    # process 0 expects 2 processes; the other one says 3
    a = subprocess.Popen([sys.executable, "-m", "jaxblade", "variance", "--method", "onera-mc", "--coordinator",
                          f"127.0.0.1:{port}", "--num-processes", "2", "--process-id", "0", "--connect-timeout",
                          "60"], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    b = _cli(["--coordinator", f"127.0.0.1:{port}", "--num-processes", "3", "--process-id", "2",
              "--connect-timeout", "60"], env)
    out, err = a.communicate(timeout=120)
    for rc, o, e in ((a.returncode, out, err), (b.returncode, b.stdout, b.stderr)):
        assert rc == 2 and o == "", e[-2000:]
        assert "was started with --num-processes 3, process 0 with 2" in e.strip().splitlines()[-1]
    # process 0 alone: the others never come
    p = _cli(["--coordinator", f"127.0.0.1:{_free_port()}", "--num-processes", "3", "--process-id", "0",
              "--connect-timeout", "2"], env)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines()[-1] == ("jaxblade: distributed: process 0 of 3: only 1 of 3 processes "
                                                 "joined within 2 s (process ids present: [0])")


def test_settings_from_slurm(monkeypatch):
    monkeypatch.setenv("SLURM_JOB_ID", "4097")
    monkeypatch.setenv("SLURM_STEP_NODELIST", "node[007-010]")
    monkeypatch.setenv("SLURM_NTASKS", "4")
    monkeypatch.setenv("SLURM_PROCID", "2")
    monkeypatch.setenv("SLURM_LOCALID", "0")
    # JAX's SLURM detection: the first node, a port from the job id
    assert processes.settings(environ={}) == ("node007:61441", 4, 2, processes.DEFAULT_TIMEOUT_S)
    monkeypatch.setenv("SLURM_NTASKS", "1")
    assert processes.settings(environ={})[:3] == (None, None, None)


def test_settings_from_options_and_environment():
    assert processes.settings(environ={}) == (None, None, None, processes.DEFAULT_TIMEOUT_S)
    env = dict(JAXBLADE_COORDINATOR="h:1234", JAXBLADE_NUM_PROCESSES="4", JAXBLADE_PROCESS_ID="3")
    assert processes.settings(environ=env) == ("h:1234", 4, 3, processes.DEFAULT_TIMEOUT_S)
    assert processes.settings("g:99", 2, 0, 5, environ=env) == ("g:99", 2, 0, 5.0)
    with pytest.raises(InputError, match="--process-id"):
        processes.settings("h:1", 2, 2, environ={})
    with pytest.raises(InputError, match="--coordinator"):
        processes.settings("h", 2, 0, environ={})
    with pytest.raises(InputError, match="--coordinator"):
        processes.settings(None, 2, 0, environ={})
    with pytest.raises(InputError, match="JAXBLADE_NUM_PROCESSES"):
        processes.settings(environ=dict(JAXBLADE_NUM_PROCESSES="two"))
    for v, why in (("abc", "a number"), ("-1", "a time > 0"), ("nan", "a time > 0")):  # named, never a ValueError
        with pytest.raises(InputError, match=why) as e:
            processes.settings(environ={processes.ENV["timeout_s"]: v})
        assert e.value.name == processes.ENV["timeout_s"]
    assert [processes.share(5, 3, i) for i in range(3)] == [(0, 1), (1, 3), (3, 5)]
    assert processes.share(1, 3, 0) == (0, 0) and processes.share(1, 3, 2) == (0, 1)
