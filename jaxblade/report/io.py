"""Files written whole or not at all: write to a temporary file beside the target, then
``os.replace`` (atomic on POSIX)."""

from __future__ import annotations

import csv
import io
import math
import os
import tempfile
from pathlib import Path

from ..errors import InputError
from ..files import output_target


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` whole or not at all, mode 0666 under the umask (0644 by
    default, as any other output); only over a regular file or a new path (renaming
    over a device, a FIFO or a link to one would replace it: InputError)."""
    path = Path(path)
    output_target(path, name=str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp's 0600 is for the temporary only
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_csv(path, columns: list[str], rows) -> Path:
    """Write a CSV with a header; refuses NaN or infinity in any numeric cell."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for i, row in enumerate(rows):
        if len(row) != len(columns):
            raise InputError(f"{Path(path).name}: row {i}", len(row), f"{len(columns)} cells, one per column")
        for c, v in zip(columns, row):
            if isinstance(v, float) and not math.isfinite(v):
                raise InputError(f"{Path(path).name}:{c}", v, "a finite value (refusing to write NaN/inf)")
        w.writerow([repr(float(v)) if isinstance(v, float) else v for v in row])
    return atomic_write_text(path, buf.getvalue())


def atomic_savefig(fig, path, **kw) -> Path:
    """Save a matplotlib figure atomically (format from the suffix)."""
    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip("."), **kw)
    return atomic_write_bytes(path, buf.getvalue())
