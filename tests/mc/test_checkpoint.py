"""Kill a Monte Carlo run mid-way and resume it (issue 10).

A real process (``python -m jaxblade variance --method onera-mc --checkpoint F``) is
killed with SIGKILL as soon as its first checkpoint is on disk, with most of its
chunks still to run; the checkpoint it leaves must load (written atomically: a kill
never leaves half a file under the name), hold a realization count between one chunk
and the total, and ``--resume`` from it must print exactly, bit for bit, the JSON of an
uninterrupted run. (tests/mc/test_kernel.py covers the in-process stop and resume
and a checkpoint of another run.)

Small sizes: 2 flap + 1 torsion modes, 2 elements, 8 gust bins, many small chunks so
that the kill lands mid-way.
"""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from jaxblade.cli.main import main

REALIZATIONS, CHUNK = 240, 2
ARGV = ["variance", "--method", "onera-mc", "--n-flap", "2", "--n-torsion", "1", "--n-elements", "2",
        "--bins", "8", "--realizations", str(REALIZATIONS), "--chunk", str(CHUNK), "--seed", "3",
        "--duration", "5", "--json", "--no-progress"]


#: The command started as a terminal's shell starts it, SIGINT at its default and not
#: blocked. An ignored disposition passes to a child across exec: a suite started as a
#: background job of a non-interactive shell (``nohup pytest ... &``) has SIGINT ignored,
#: and the Ctrl-C test's run then ignored the signal and exited 0 after the whole run.
AS_FROM_A_SHELL = ("import os, signal, sys; signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT]); "
                   "signal.signal(signal.SIGINT, signal.SIG_DFL); "
                   "os.execv(sys.executable, [sys.executable, '-m', 'jaxblade', *sys.argv[1:]])")


def signal_at_first_checkpoint(ck, sig, cwd=None, argv=ARGV):
    """Start ``python -m jaxblade argv --checkpoint ck`` (:data:`AS_FROM_A_SHELL`), send it
    ``sig`` as soon as its first checkpoint is on disk, and return (process, stdout,
    stderr) once it ends."""
    proc = subprocess.Popen([sys.executable, "-c", AS_FROM_A_SHELL, *argv, "--checkpoint", str(ck)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=dict(os.environ, PYTHONUNBUFFERED="1"))
    try:
        deadline = time.monotonic() + 240
        while not ck.exists():
            assert proc.poll() is None, proc.communicate()[1].decode()[-2000:]
            assert time.monotonic() < deadline, "no checkpoint within 240 s"
            time.sleep(0.002)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc, out, err


def _count(path):
    with np.load(path, allow_pickle=False) as st:
        return int(st["count"])


@pytest.mark.slow
def test_sigkill_then_resume_gives_the_uninterrupted_result(tmp_path, capsys):
    ck = tmp_path / "run.ckpt.npz"
    proc, out, _ = signal_at_first_checkpoint(ck, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    assert out == b""  # killed before any result

    done = _count(ck)  # loads: the file under its name is always a whole checkpoint
    assert CHUNK <= done < REALIZATIONS, done
    assert done % CHUNK == 0

    # the uninterrupted run, in this process
    rc = main(ARGV)
    ref = capsys.readouterr()
    assert rc == 0, ref.err
    # resume the killed run from its checkpoint
    rc = main(ARGV + ["--checkpoint", str(ck), "--resume"])
    got = capsys.readouterr()
    assert rc == 0, got.err
    a, b = json.loads(ref.out), json.loads(got.out)
    for k in ("sigma_w_tip_in", "sigma_phi_tip_deg", "stderr_sigma_w_tip_in", "stderr_sigma_phi_tip_deg", "mean_w_tip_in",
              "peak_sigma_w_tip_in"):
        assert a[k] == b[k], k  # JSON floats round-trip exactly: equal text, equal bits
    assert b["info"]["realizations"] == REALIZATIONS
    assert _count(ck) == REALIZATIONS
