"""Monte Carlo checkpoints: the sums after a chunk, written atomically, read back only
by the run that wrote them.

A checkpoint is a NumPy .npz archive of ``Accumulator.state()`` and a fingerprint,
the SHA-256 of the case and the run's options (JSON). It is written to a temporary
file in the same directory, flushed, fsync'ed and renamed over the target
(``os.replace``), so a kill at any moment leaves either the previous checkpoint or
the new one under the name, never half a file. A resume from a checkpoint whose
fingerprint differs is refused (InputError): its sums belong to another run.
"""

from __future__ import annotations

import hashlib
import json
import os

import numpy as np

from ..errors import InputError
from ..params import as_dict
from .sums import Accumulator

__all__ = ["fingerprint", "save", "load", "VERSION"]

#: Layout of the sums (2: grouped by lane batch; checkpoints of 1 are refused).
VERSION = 2


def fingerprint(case, **opts) -> str:
    """SHA-256 (hex) of the case, the run's options and VERSION."""
    d = dict(case=as_dict(case), opts=opts, version=VERSION)
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()


def save(path, state: Accumulator, fp: str) -> None:
    """Write ``state`` with the fingerprint ``fp`` to ``path``, atomically."""
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "wb") as f:
        np.savez(f, fingerprint=np.array(fp), **state.state())
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load(path, fp: str) -> Accumulator:
    """The Accumulator saved at ``path``, or InputError (name "resume") if it was
    written by another run (another fingerprint)."""
    with np.load(path, allow_pickle=False) as st:
        if str(st["fingerprint"]) != fp:
            raise InputError("resume", path, "a checkpoint written by the same case and options "
                             "(this one is from a different run)")
        return Accumulator.from_state({k: st[k] for k in st.files})
