"""Azimuth-bin statistics of Monte Carlo realizations (host side, NumPy): the one
place where the ensemble mean, variance and the variance's standard error are formed.

Each independent unit u (a realization; for the superposition method, an equal group
of realizations) contributes, per sample-in-cycle k and output o, its averages
m_u = mean y and z_u = mean y^2 over the cycles after the transient (and, for a
group, over its realizations). Units are independent; cycles within one realization
are not. So the ensemble estimates are

    mean_k = <m_u>,   var_k = <z_u> - mean_k^2,

and the standard error of var_k is taken across units by the delta method: var_k
is, to first order, the mean of d_u = z_u - 2 mean_k m_u (+ const), so
se(var_k) = std_u(d_u) / sqrt(U). Over realizations that is the per-realization
error of onera-mc; over groups it is the batch-means error of onera-superposed.

Determinism: ``Accumulator.add`` adds partial sums over fixed groups of realizations
(the Monte Carlo kernel's lane batches: realizations q L .. q L + L - 1, summed on
the device by one program whatever the chunk or device) strictly in group order, so
the totals do not depend on how the groups were spread over chunks or devices, nor
on a checkpoint/resume in between.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import integer
from ..errors import InputError

__all__ = ["Accumulator", "FIELDS", "unit_sums", "group_accumulator", "bin_samples", "azimuth_grid"]

#: The additive sums over units: of m, z, m^2, z^2, z m.
FIELDS = ("m", "z", "mm", "zz", "zm")


@dataclass(frozen=True)
class Accumulator:
    """Running sums over ``count`` units of m, z, m^2, z^2, z m (``sums``: one array
    of ``shape`` per key of FIELDS), added group by group in realization order."""

    count: int
    sums: dict

    @classmethod
    def empty(cls, shape) -> "Accumulator":
        return cls(0, {f: np.zeros(tuple(shape)) for f in FIELDS})

    @property
    def shape(self) -> tuple:
        return self.sums["m"].shape

    def add(self, sums: dict, count: int) -> "Accumulator":
        """The sums (keys FIELDS, each of ``shape``) over ``count`` units that come
        next in realization order, added: a new Accumulator."""
        return Accumulator(self.count + int(count),
                           {f: self.sums[f] + np.asarray(sums[f], dtype=np.float64) for f in FIELDS})

    def finite(self) -> bool:
        return all(bool(np.all(np.isfinite(v))) for v in self.sums.values())

    def state(self) -> dict:
        """Arrays for a checkpoint."""
        out = {f"sum_{f}": v for f, v in self.sums.items()}
        out["count"] = np.array(self.count)
        return out

    @classmethod
    def from_state(cls, st) -> "Accumulator":
        return cls(int(st["count"]), {f: np.array(st[f"sum_{f}"], dtype=np.float64) for f in FIELDS})

    def finalize(self):
        """(mean, var, stderr_var), each of ``shape``; stderr is None below 2 units.
        InputError if nothing was accumulated (count 0: no mean exists). The drivers
        never get here with count 0 (at least one realization); a direct user of
        Accumulator can."""
        R = self.count
        if R < 1:
            raise InputError("Accumulator.count", R, "at least one accumulated unit (add() sums before finalize)")
        s = self.sums
        mean = s["m"] / R
        var = s["z"] / R - mean**2
        if R < 2:
            return mean, var, None
        # d_u = z_u - 2 mean m_u
        sd = s["z"] - 2 * mean * s["m"]
        sdd = s["zz"] - 4 * mean * s["zm"] + 4 * mean**2 * s["mm"]
        var_d = np.maximum(sdd - sd**2 / R, 0.0) / (R - 1)
        return mean, var, np.sqrt(var_d / R)


def unit_sums(m, z) -> dict:
    """The Accumulator sums (keys FIELDS) of units along axis 0, from their means
    m (U, ...) of y and z (U, ...) of y^2."""
    m, z = np.asarray(m, dtype=np.float64), np.asarray(z, dtype=np.float64)
    return dict(m=m.sum(0), z=z.sum(0), mm=(m * m).sum(0), zz=(z * z).sum(0), zm=(z * m).sum(0))


def group_accumulator(s1, s2, shape, per: int, groups: int) -> Accumulator:
    """The Accumulator of ``groups`` units, groups of realizations (batch means): s1, s2
    (groups, prod(shape)) each group's sums of y and y^2, over ``per`` samples (its
    realizations times the counted cycles)."""
    return Accumulator.empty(shape).add({f: a.reshape(shape) for f, a in unit_sums(s1 / per, s2 / per).items()},
                                        groups)


def bin_samples(a, n_bins: int, axis: int = 0):
    """Average consecutive samples-in-cycle into ``n_bins`` equal azimuth bins
    (the sample count along ``axis`` must be a multiple of n_bins)."""
    a = np.asarray(a)
    P = a.shape[axis]
    a = np.moveaxis(a, axis, 0).reshape((n_bins, P // n_bins) + a.shape[:axis] + a.shape[axis + 1:])
    return np.moveaxis(a.mean(axis=1), 0, axis)


def azimuth_grid(P: int, azimuth_bins=None):
    """(n_bins, psi_over_pi): the azimuth bins of a run with P steps per cycle
    (azimuth_bins must divide P; default one bin per step) and each bin's centre
    psi/pi (the mean of its steps' psi_k = 2 pi k/P), shape (n_bins,)."""
    nbins = P if azimuth_bins is None else integer("azimuth_bins", azimuth_bins, lo=1)
    if P % nbins:
        raise InputError("azimuth_bins", nbins, f"a divisor of the {P} steps per cycle")
    m_per = P // nbins
    return nbins, (np.arange(nbins) * m_per + 0.5 * (m_per - 1)) * 2.0 / P
