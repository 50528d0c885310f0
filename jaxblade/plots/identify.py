"""The plot of an ONERA fit (:func:`jaxblade.analysis.identify.fit_onera`): the target, the
start and the fitted model, and the loss history."""

from __future__ import annotations

import numpy as np

from .canvas import subplots

__all__ = ["plot_fit"]

_NAMES = {"lam": r"\lambda_l", "a0": "a_{0l}", "s": "s_l", "delta": r"\delta_l"}


def plot_fit(result, max_curves=4):
    """The figure of ``result`` (a FitResult): left, target (solid), start (dotted) and
    fit (dashed); right, the loss against the iteration (log scale). Returns the Figure."""
    fig, (ax, axh) = subplots(1, 2, figsize=(10, 3.8), gridspec_kw=dict(width_ratios=[2.2, 1]))
    tgt, fit, st = (np.asarray(a) for a in (result.target_curve, result.fitted_curve, result.start_curve))
    if result.target == "lift":
        n = tgt.shape[0]
        idx = np.unique(np.linspace(0, n - 1, min(n, max_curves)).round().astype(int))
        psi = np.arange(tgt.shape[1]) / tgt.shape[1]
        for j, i in enumerate(idx):
            k, mu = result.x[i]
            line, = ax.plot(psi, tgt[i], "-", label=rf"classical $k_\Omega$={k:.3g}, $\mu$={mu:g}")
            ax.plot(psi, fit[i], "--", color=line.get_color(), label="fit" if j == 0 else None)
            ax.plot(psi, st[i], ":", color=line.get_color(), label="start" if j == 0 else None)
        ax.set_xlabel(r"$\Omega t / 2\pi$")
        ax.set_ylabel(r"$L/L_0$" + (" (own steady lift)" if result.info.get("normalize") == "own" else ""))
    elif result.target == "theodorsen":
        k = np.asarray(result.x)
        for part, fn in (("F", np.real), ("G", np.imag)):
            line, = ax.semilogx(k, fn(tgt), "-", label=f"Theodorsen {part}")
            ax.semilogx(k, fn(fit), "--", color=line.get_color(), label=f"ONERA $C_1$ {part} (fit)")
            ax.semilogx(k, fn(st), ":", color=line.get_color(), label=f"$C_1$ {part} (start)")
        ax.set_xlabel("k")
        ax.set_ylabel("C(k)")
    else:
        tau = np.asarray(result.x)
        ax.plot(tau, tgt, "k-", label=f"{result.target.capitalize()} (exact)")
        ax.plot(tau, fit, "k--", label="ONERA (fit)")
        ax.plot(tau, st, "k:", label="ONERA (start)")
        ax.set_xlabel(r"$\tau = u_0 t/b$")
        ax.set_ylabel(r"$\bar L(\tau)$")
    vals = ", ".join(rf"${_NAMES.get(n, n)}$ = {v:.4g}" for n, v in result.values.items())
    ax.set_title(f"fit to {result.target}: {vals}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    h = np.asarray(result.history)
    axh.semilogy(np.arange(1, len(h) + 1), np.maximum(h, 1e-300), "k.-")
    axh.set_xlabel("iteration")
    axh.set_ylabel("loss")
    axh.set_title(f"loss {result.loss:.3g} after {result.iterations} iterations", fontsize=9)
    axh.grid(alpha=0.3)
    fig.tight_layout()
    return fig
