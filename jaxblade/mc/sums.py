"""Azimuth-bin statistics of Monte Carlo realizations (host side, NumPy).

Each realization r contributes, per sample-in-cycle k and output o, its cycle
averages m_r = mean_c y and z_r = mean_c y^2 over the cycles after the transient.
Realizations are independent; cycles within one realization are not. So the
ensemble estimates are

    mean_k = <m_r>,   var_k = <z_r> - mean_k^2,

and the standard error of var_k is taken across realizations by the delta method:
var_k is, to first order, the mean of d_r = z_r - 2 mean_k m_r (+ const), so
se(var_k) = std_r(d_r) / sqrt(R).

Determinism: ``Accumulator.add_sums`` adds partial sums over fixed groups of
realizations (the Monte Carlo kernel's lane batches: realizations q L .. q L + L - 1,
summed on the device by one program whatever the chunk or device) strictly in group
order, so the totals do not depend on how the groups were spread over chunks or
devices, nor on a checkpoint/resume in between.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Accumulator", "bin_samples"]

_FIELDS = ("m", "z", "mm", "zz", "zm")


class Accumulator:
    """Running sums over realizations of m, z, m^2, z^2, z m (each shape ``shape``),
    added group by group in realization order (``add_sums``)."""

    def __init__(self, shape, count: int = 0, sums=None):
        self.shape = tuple(shape)
        self.count = int(count)
        self.sums = {f: np.zeros(self.shape) for f in _FIELDS} if sums is None else {
            f: np.array(sums[f], dtype=np.float64) for f in _FIELDS}

    def add_sums(self, sums: dict, count: int):
        """Add the sums (keys ``m, z, mm, zz, zm``, each of ``shape``) over ``count``
        realizations that come next in realization order."""
        for f in _FIELDS:
            self.sums[f] = self.sums[f] + np.asarray(sums[f], dtype=np.float64)
        self.count += int(count)

    def state(self) -> dict:
        """Arrays for a checkpoint."""
        out = {f"sum_{f}": v for f, v in self.sums.items()}
        out["count"] = np.array(self.count)
        return out

    @classmethod
    def from_state(cls, st) -> "Accumulator":
        sums = {f: st[f"sum_{f}"] for f in _FIELDS}
        return cls(sums["m"].shape, int(st["count"]), sums)

    def finalize(self):
        """(mean, var, stderr_var), each of ``shape``; stderr is None below 2
        realizations."""
        R = self.count
        if R < 1:
            raise ValueError("no realizations accumulated")
        s = self.sums
        mean = s["m"] / R
        var = s["z"] / R - mean**2
        if R < 2:
            return mean, var, None
        # d_r = z_r - 2 mean m_r
        sd = s["z"] - 2 * mean * s["m"]
        sdd = s["zz"] - 4 * mean * s["zm"] + 4 * mean**2 * s["mm"]
        var_d = np.maximum(sdd - sd**2 / R, 0.0) / (R - 1)
        return mean, var, np.sqrt(var_d / R)


def bin_samples(a, n_bins: int, axis: int = 0):
    """Average consecutive samples-in-cycle into ``n_bins`` equal azimuth bins
    (the sample count along ``axis`` must be a multiple of n_bins)."""
    a = np.asarray(a)
    P = a.shape[axis]
    a = np.moveaxis(a, axis, 0).reshape((n_bins, P // n_bins) + a.shape[:axis] + a.shape[axis + 1:])
    return np.moveaxis(a.mean(axis=1), 0, axis)
