"""The paper's variance cases (Figs. 8-10) under both readings of where the ONERA
apparent-mass lift acts (``Onera.apparent_mass_at``, docs/model.md section 6.1), beside
the classical model: peak tip flap and twist standard deviations and their azimuths, by
the exact periodic methods (classical-exact, onera-exact)."""

from __future__ import annotations

import numpy as np

from .. import api
from ..params import APPARENT_MASS_AT

__all__ = ["CASES", "peaks", "apparent_mass_rows", "render_apparent_mass", "model_sizes", "sizes_lines"]

#: (figure, mu, theta0 in deg) of the paper's variance cases (u0 = 23 m/s, Omega = 8 Hz).
#: Fig. 10's theta0 = 3 and 5 deg give the mu = 0.2 row: the model is linear and u_eta = 0,
#: so theta0 moves only the mean (docs/model.md section 10).
CASES = (("8, 9", 0.1, 0.0), ("9, 10", 0.2, 0.0), ("9", 0.3, 0.0))


def model_sizes(n_flap, n_torsion, n_elements) -> str:
    """The model's sizes behind a report's numbers: its modes and ONERA spanwise elements."""
    return f"{n_flap} flap + {n_torsion} torsion modes, {n_elements} ONERA elements"


def peaks(res) -> dict:
    """Peak tip sigma_w (in) and sigma_phi (deg) of a VarianceResult, with their azimuths (psi/pi)."""
    sw, sp = res.sigma_w_in, res.sigma_phi_deg
    iw, ip = int(np.argmax(sw)), int(np.argmax(sp))
    return dict(sigma_w_in=float(sw[iw]), psi_w_over_pi=float(res.psi_over_pi[iw]),
                sigma_phi_deg=float(sp[ip]), psi_phi_over_pi=float(res.psi_over_pi[ip]))


def apparent_mass_rows(n_azimuth: int = 100, cases=CASES) -> list[dict]:
    """One row per case and model/reading: classical-exact, onera-exact in each reading."""
    rows = []
    for fig, mu, th in cases:
        theta0 = np.radians(th)
        runs = [("classical", "classical-exact", api.default_case(mu=mu, theta0=theta0))]
        runs += [(f"onera, {r}", "onera-exact", api.default_case(mu=mu, theta0=theta0, apparent_mass_at=r))
                 for r in APPARENT_MASS_AT]
        for label, method, case in runs:
            p = peaks(api.variance(case, method, n_azimuth=n_azimuth))
            rows.append(dict(figure=fig, mu=mu, theta0_deg=th, model=label, n_bins=int(case.gust.n_bins),
                             n_azimuth=n_azimuth, n_flap=case.sizes.n_flap, n_torsion=case.sizes.n_torsion,
                             n_elements=case.sizes.n_elements, **p))
    return rows


def sizes_lines(rows: list[dict]) -> list[str]:
    """The line naming the sizes behind a table of exact-method rows (n_bins, n_azimuth,
    n_flap, n_torsion, n_elements; rows from before the sizes were kept: none)."""
    if not rows or "n_bins" not in rows[0]:
        return []
    bins = ", ".join(sorted({str(r["n_bins"]) for r in rows}))
    az = ", ".join(sorted({str(r["n_azimuth"]) for r in rows}))
    model = "; ".join(sorted({model_sizes(r["n_flap"], r["n_torsion"], r["n_elements"]) for r in rows if "n_flap" in r}))
    return [f"Sizes: {bins} gust bins on 0-40 Hz, {az} azimuth points (exact methods: no realizations)"
            + (f"; {model}." if model else "."), ""]


def render_apparent_mass(rows: list[dict]) -> list[str]:
    """Markdown lines: the table of :func:`apparent_mass_rows`."""
    lines = ["## The ONERA apparent-mass lift: the paper's reading and the midchord reading", "",
             "Peak tip standard deviations and their azimuths by the exact periodic methods "
             "(docs/model.md section 6.1): the paper's quarter-chord reading of Eq. 14 (the default) "
             "and the midchord reading consistent with Theodorsen. Fig. 10's theta0 = 3 and 5 deg give "
             "the mu = 0.2 rows (a linear model without u_eta: theta0 moves only the mean).", "",
             *sizes_lines(rows),
             "| Fig. | mu | theta0 (deg) | model | peak sigma_w (in) | at psi/pi | peak sigma_phi (deg) | at psi/pi |",
             "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r['figure']} | {r['mu']:g} | {r['theta0_deg']:g} | {r['model']} | {r['sigma_w_in']:.4f} | "
              f"{r['psi_w_over_pi']:.2f} | {r['sigma_phi_deg']:.4f} | {r['psi_phi_over_pi']:.2f} |" for r in rows]
    return lines + [""]
