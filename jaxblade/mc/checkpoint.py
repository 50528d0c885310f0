"""Monte Carlo checkpoints: the sums after a chunk, written atomically, read back only
by the run that wrote them.

A checkpoint is a NumPy .npz archive of ``Accumulator.state()`` and a fingerprint,
the SHA-256 of the case and the run's options (JSON). It is written to a temporary
file in the same directory, flushed, fsync'ed and renamed over the target
(``os.replace``), so a kill at any moment leaves either the previous checkpoint or
the new one under the name, never half a file. A resume from a checkpoint whose
fingerprint differs is refused (InputError): its sums belong to another run.

The fingerprint leaves out the realization count (and any target standard error), so
that a run can be resumed with a larger count and grow. A count that is not a
multiple of the lane batch (its last batch partial) is saved with the sums of its
whole lane batches beside it (``whole_*``), from which a larger run continues: the
partial batch is computed again, whole, so that the bits are those of a fresh run.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
import zlib

import numpy as np

from ..errors import InputError
from ..files import read_input
from ..params import as_dict
from .sums import FIELDS, Accumulator

__all__ = ["fingerprint", "save", "load", "read_state", "VERSION"]

#: Layout of the sums (2: grouped by lane batch; 3: the realization count out of the
#: fingerprint, whole_* sums; checkpoints of 1 and 2 are refused).
VERSION = 3


def fingerprint(case, **opts) -> str:
    """SHA-256 (hex) of the case, the run's options and VERSION."""
    d = dict(case=as_dict(case), opts=opts, version=VERSION)
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()


def save(path, state: Accumulator, fp: str, whole: Accumulator | None = None) -> None:
    """Write ``state`` with the fingerprint ``fp`` to ``path``, atomically; ``whole``:
    the sums of the whole lane batches before a partial last one (or None)."""
    extra = {} if whole is None else {f"whole_{k}": v for k, v in whole.state().items()}
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "wb") as f:
        np.savez(f, fingerprint=np.array(fp), **state.state(), **extra)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _bad(path, why):
    return InputError("checkpoint", str(path), f"a whole checkpoint written by the onera-mc method ({why})")


def read_state(path, fp: str | None = None) -> dict:
    """Every array of the checkpoint at ``path`` (name -> NumPy array), validated: a NumPy
    .npz archive (no pickled objects) holding the fingerprint, the count and one float
    array of one shape per sum, all finite, the count a whole number >= 0. InputError
    (name "checkpoint", the file) naming what is wrong otherwise; never the archive's
    internals. With ``fp``: a whole archive of another run (another fingerprint) is an
    InputError named "resume"."""
    raw = read_input(path, name="checkpoint", what="checkpoint file")  # regular files only, size limited
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as st:
            if not hasattr(st, "files"):
                raise _bad(path, "this file is a single array, not an archive")
            arrays = {k: st[k] for k in st.files}
    except InputError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise _bad(path, "this file cannot be read as one: " + " ".join(str(exc).split()[:12])) from None
    if fp is not None and "fingerprint" in arrays and arrays["fingerprint"].shape == () \
            and arrays["fingerprint"].dtype.kind == "U" and str(arrays["fingerprint"]) != fp:
        raise InputError("resume", str(path), "a checkpoint written by the same case and options "
                         "(this one is from a different run)")
    need = ["fingerprint", "count"] + [f"sum_{f}" for f in FIELDS]
    missing = [k for k in need if k not in arrays]
    if missing:
        raise _bad(path, f"{len(missing)} of its {len(need)} arrays are missing")
    fpa, cnt = arrays["fingerprint"], arrays["count"]
    if fpa.shape != () or fpa.dtype.kind != "U":
        raise _bad(path, "its fingerprint is not a string")
    if cnt.shape != () or cnt.dtype.kind not in "iu" or int(cnt) < 0:
        raise _bad(path, "its realization count is not a whole number >= 0")
    shape = arrays["sum_m"].shape
    for f in FIELDS:
        a = arrays[f"sum_{f}"]
        if a.dtype.kind != "f" or a.shape != shape:
            raise _bad(path, "its sums are not float arrays of one shape")
        if not np.all(np.isfinite(a)):
            raise _bad(path, "its sums are not finite")
    return arrays


def load(path, fp: str, realizations: int | None = None, lanes: int | None = None, shape=None) -> Accumulator:
    """The Accumulator saved at ``path`` (validated by :func:`read_state`), or InputError
    (name "resume") if it was written by another run (another fingerprint). With
    ``realizations``: more than that is refused (a run can grow, not shrink). With
    ``lanes``: a count that is not a whole number of lane batches (except a finished
    run's, ``realizations``) continues from the sums of its whole lane batches saved
    beside it (``whole_*``: the partial batch is computed again, whole), and is refused
    without them: its sums end inside a batch, and resuming would sum the rest of that
    batch's realizations twice or never. With ``shape``: the sums must have it (the
    run's azimuth bins)."""
    st = read_state(path, fp)
    count = int(st["count"])
    if realizations is not None and count > realizations:
        raise InputError("realizations", realizations, f"at least the {count} realizations that the checkpoint "
                         f"{path} holds (a run can grow on resume, not shrink)")
    if lanes and count % lanes and count != realizations:
        w = {k[6:]: v for k, v in st.items() if k.startswith("whole_")}
        if set(w) != {"count"} | {f"sum_{f}" for f in FIELDS} or w["count"].shape != () \
                or w["count"].dtype.kind not in "iu" or int(w["count"]) % lanes \
                or any(w[f"sum_{f}"].shape != st["sum_m"].shape or not np.all(np.isfinite(w[f"sum_{f}"]))
                       for f in FIELDS):
            raise _bad(path, f"its count {count} is not a whole number of lane batches of {lanes}")
        st = w
    if shape is not None and tuple(st["sum_m"].shape) != tuple(shape):
        raise _bad(path, f"its sums have the shape {st['sum_m'].shape}, this run's {tuple(shape)}")
    return Accumulator.from_state(st)
