"""Figures 8-10, 12, 13: tip variance against azimuth (the paper's layout: psi/pi on x,
sigma^2 in in^2 and deg^2 on y)."""

from __future__ import annotations

import numpy as np

from .canvas import subplots

_W_LABEL = r"$\sigma_w^2$ (in$^2$)"
_STYLES = {"classical-tf": "-", "classical-exact": ":", "onera-exact": "--", "onera-mc": "-.",
           "onera-mc-single": (0, (1, 2)), "onera-superposed": (0, (3, 1, 1, 1))}


def _axis(ax, curves, what, title=None):
    """Draw sigma^2 of one output ("w" or "phi") against psi/pi; +-2 standard errors shaded."""
    key = "var_w_in2" if what == "w" else "var_phi_deg2"
    for c in curves:
        x, y = np.asarray(c["psi_over_pi"]), np.asarray(c[key])
        line, = ax.plot(x, y, linestyle=_STYLES.get(c["method"], "-"), label=c["label"])
        se = c.get("stderr_" + key)
        if se is not None:
            se = np.asarray(se)
            ax.fill_between(x, y - 2 * se, y + 2 * se, color=line.get_color(), alpha=0.15, lw=0)
    if title:
        ax.set_title(title, fontsize=9)
    ax.set_xlabel(r"$\psi/\pi$")
    ax.set_ylabel(_W_LABEL if what == "w" else r"$\sigma_\phi^2$ (deg$^2$)")
    ax.set_xlim(0, 2)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def mark_paper_values(fig, points) -> None:
    """Mark the paper's own numbers on every flap-variance axis of ``fig``: points is a
    list of (psi/pi, sigma_w^2 in in^2, label), drawn as black crosses in the legend. A
    value far above our curves (more than twice the axis' top) is not allowed to squash
    them: it is drawn as an arrowhead at the top edge, its value in the label."""
    for ax in fig.axes:
        if ax.get_ylabel() != _W_LABEL:
            continue
        lo, hi = ax.get_ylim()
        for x, y, label in points:
            if y <= 2 * hi:
                ax.plot([x], [y], marker="x", color="k", linestyle="none", markersize=8, label=label)
                hi = max(hi, 1.05 * y)
                ax.set_ylim(lo, hi)
            else:
                ax.plot([x], [0.97 * hi], marker="^", color="k", linestyle="none", markersize=8,
                        label=f"{label} (off scale: {y:.3g} in^2)")
        ax.legend(fontsize=7)


def plot_variance_panels(curves, title: str, panels=("w", "phi")):
    """curves: list of dicts with keys label, method, psi_over_pi, var_w_in2, var_phi_deg2,
    and optional stderr_var_w_in2 / stderr_var_phi_deg2 (shaded as +-2 se).
    One axis per output in ``panels``. Returns the figure."""
    fig, axes = subplots(1, len(panels), figsize=(5.2 * len(panels), 3.8), squeeze=False)
    for ax, what in zip(axes[0], panels):
        _axis(ax, curves, what)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def plot_grouped(curves, title: str, groups: list[tuple[str, list]], what="w"):
    """One axis per group (e.g. (a) time-frequency, (b) direct time domain)."""
    fig, axes = subplots(1, len(groups), figsize=(5.2 * len(groups), 3.8), squeeze=False)
    for ax, (name, cs) in zip(axes[0], groups):
        _axis(ax, cs, what, name)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig
