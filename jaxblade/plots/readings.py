"""The paper's readings: sigma_w^2 against azimuth under two readings of the gust
spectrum, and the single-record statistics (docs/model.md, "The paper's numbers")."""

from __future__ import annotations

import numpy as np

from .canvas import subplots
from .variance import plot_grouped


def plot_readings(rows, label_a: str, label_b: str):
    """Two panels, readings (a) and (b): sigma_w^2 (in^2) of classical-exact and
    onera-exact at each mu. rows: :func:`jaxblade.report.readings.readings_table`."""
    def curves(label):
        return [dict(label=f"{r['model']}, mu = {r['mu']:g}", method=r["model"], psi_over_pi=r["psi_over_pi"],
                     var_w_in2=r["var_w_in2"], var_phi_deg2=r["var_phi_deg2"]) for r in rows if r["reading"] == label]

    return plot_grouped(curves(label_a), "Figs. 8-9 under two readings of the gust spectrum",
                        [(label_a, curves(label_a)), (label_b, curves(label_b))])


def plot_single_record(stats):
    """Three panels: the share of single records with n flap peaks and n torsion peaks per
    cycle, and the histogram of the flap peak's inflation (record / exact variance), one
    series per bin width. stats: :func:`jaxblade.report.readings.single_record_table`."""
    fig, axes = subplots(1, 3, figsize=(13, 3.6))
    width = 0.8 / max(len(stats), 1)
    for j, s in enumerate(stats):
        lab = f"{s['bin_width_hz']:g} Hz bins"
        for ax, key in ((axes[0], "flap_peaks"), (axes[1], "torsion_peaks")):
            c = np.asarray(s[key])
            ks = np.arange(0, int(c.max()) + 1)
            ax.bar(ks + (j - (len(stats) - 1) / 2) * width, [np.mean(c == k) for k in ks], width=width, label=lab)
        axes[2].hist(s["inflation_w"], bins=40, histtype="step", density=True, label=lab)
    axes[0].set_title("flap variance: peaks per cycle", fontsize=9)
    axes[1].set_title("torsion variance: peaks per cycle", fontsize=9)
    axes[2].set_title("flap: peak variance of one record / exact", fontsize=9)
    for ax in axes[:2]:
        ax.set_xlabel("peaks per cycle")
        ax.set_ylabel("share of records")
    axes[2].set_xlabel("inflation (variance ratio)")
    axes[2].set_ylabel("probability density (per unit ratio)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"single {stats[0]['n_cycles']}-cycle records, ONERA, mu = 0.1 ({stats[0]['records']} records per "
                 f"bin width; bins: {', '.join(str(s['n_bins']) for s in stats)} on 0-40 Hz)", fontsize=9)
    fig.tight_layout()
    return fig
