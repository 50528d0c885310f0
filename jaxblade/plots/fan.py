"""The fan (Southwell) diagram: the blade's natural frequencies against the rotation
speed, with the lines of the rotation's harmonics (1/rev, 2/rev, ...)."""

from __future__ import annotations

import math

import numpy as np

from .canvas import subplots


def plot_fan(fan, title: str = "", mark_rad_s: float | None = None):
    """One panel: each mode's frequency (Hz) against Omega_R (rpm on the lower axis, rad/s
    on the upper), flap solid and torsion dashed, each curve one tracked mode named at
    the first speed; the k/rev lines f = k Omega_R / (2 pi) up to the highest frequency
    shown; a vertical line at ``mark_rad_s`` (the case's speed). fan: :class:`jaxblade.results.Fan`."""
    w = np.asarray(fan.speeds_rad_s)
    f = np.asarray(fan.frequencies_hz)
    rpm = w * 60.0 / (2 * math.pi)
    fig, ax = subplots(figsize=(7.0, 5.0))
    for j, lab in enumerate(fan.labels[0]):
        ax.plot(rpm, f[:, j], "-" if lab.startswith("flap") else "--", marker="o", ms=3, label=lab)
    fmax = 1.05 * float(np.max(f))
    if w.max() > 0:
        kmax = int(min(12, math.ceil(fmax / (w.max() / (2 * math.pi)))))
        for k in range(1, kmax + 1):
            fk = k * w / (2 * math.pi)
            ax.plot(rpm, fk, color="0.6", lw=0.7)
            i = int(np.searchsorted(fk, fmax)) - 1
            if 0 < i < len(rpm):
                ax.annotate(f"{k}/rev", (rpm[i], fk[i]), fontsize=7, color="0.4")
            elif fk[-1] < fmax:
                ax.annotate(f"{k}/rev", (rpm[-1], fk[-1]), fontsize=7, color="0.4")
    if mark_rad_s is not None:
        ax.axvline(mark_rad_s * 60.0 / (2 * math.pi), color="k", lw=0.8, ls=":")
    ax.set_ylim(0.0, fmax)
    ax.set_xlim(rpm.min(), rpm.max() if rpm.max() > rpm.min() else rpm.min() + 1.0)
    ax.set_xlabel("rotation speed Omega_R (rpm)")
    ax.set_ylabel("natural frequency (Hz)")
    top = ax.secondary_xaxis("top", functions=(lambda r: r * 2 * math.pi / 60.0, lambda x: x * 60.0 / (2 * math.pi)))
    top.set_xlabel("Omega_R (rad/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or f"fan diagram (hub radius {fan.hub_radius_m:g} m)", fontsize=9)
    fig.tight_layout()
    return fig
