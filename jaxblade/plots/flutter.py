"""The V-g and V-f diagrams of a flutter search: each tracked branch's damping g and
frequency against the speed."""

from __future__ import annotations

import numpy as np

from .canvas import subplots


def plot_vg(result, title: str = ""):
    """Two panels sharing the speed axis (m/s): the V-g damping g = 2 Re p / |Im p| (-)
    and the frequency (Hz) of every branch of ``result``
    (:class:`jaxblade.analysis.flutter.FlutterResult`); the flutter speed, if any, marked."""
    u = np.asarray(result.grid_u_m_s)
    fig, (ag, af) = subplots(2, 1, sharex=True, figsize=(7.0, 6.5))
    for lab, br in result.branches.items():
        ls = "-" if lab.startswith("flap") else "--"
        ag.plot(u, np.asarray(br["damping_g"]), ls, lw=1.2, label=lab)
        af.plot(u, np.asarray(br["frequency_hz"]), ls, lw=1.2, label=lab)
    ag.axhline(0.0, color="k", lw=0.8)
    g = np.concatenate([np.asarray(b["damping_g"]) for b in result.branches.values()])
    lo, hi = np.percentile(g, [1, 99])
    # a root gone real (divergence) has |g| -> inf: the axis shows the oscillatory range
    ag.set_ylim(max(min(lo, -0.05), -2.0) * 1.1, min(max(hi, 0.05), 2.0) * 1.1)
    if result.flutter_speed_m_s is not None:
        for ax in (ag, af):
            ax.axvline(result.flutter_speed_m_s, color="r", lw=0.8, ls=":")
    ag.set_ylabel("damping g = 2 Re p / |Im p| (-)")
    af.set_ylabel("frequency (Hz)")
    af.set_xlabel("airspeed u0 (m/s)")
    for ax in (ag, af):
        ax.grid(alpha=0.3)
    ag.legend(fontsize=7, ncol=2)
    ag.set_title(title or f"V-g / V-f ({result.model}): {result.status}", fontsize=9)
    fig.tight_layout()
    return fig
