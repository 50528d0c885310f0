"""The rotationally sampled gust spectrum at a blade station beside the hub's body-fixed
spectrum (docs/figures/rotational_spectrum.png; docs/model.md section 4.1).

``python -m jaxblade.plots.rotational [path]`` computes the example (a helicopter-sized
rotor, :data:`EXAMPLE`) and writes the figure."""

from __future__ import annotations

import sys

import numpy as np

from .canvas import subplots

#: the figure's rotor and field: Omega_R (rad/s), tip radius (m), station (m), advance ratio,
#: sigma_w (m/s), L (m), von Karman; the Welch estimate's records
EXAMPLE = dict(omega=27.0, tip_radius=8.0, radius=6.0, advance_ratio=0.05, sigma_w=1.0, length_scale=30.0,
               spectrum="von-karman", f_max_hz=20.0, n_real=24, duration_s=80.0, dt_s=1.0 / 100.0, seed=0)


def plot_rotational_spectrum(f_hz, g_rotational, g_body, omega, *, title="", f_welch=None, g_welch=None,
                             hover_f_hz=None, hover_power=None):
    """(a) the azimuth-averaged one-sided spectrum ((m/s)^2/Hz) at the station against f (Hz),
    with the hub's body-fixed spectrum and, optional, a synthesized (Welch) estimate;
    dotted lines at n Omega_R / 2 pi. (b), with hover_*: the hover line powers ((m/s)^2).
    Returns the figure."""
    n_ax = 1 if hover_f_hz is None else 2
    fig, axes = subplots(1, n_ax, figsize=(5.6 * n_ax, 3.9), squeeze=False)
    ax = axes[0, 0]
    f0 = omega / (2 * np.pi)
    for n in range(1, int(np.max(f_hz) / f0) + 1):
        ax.axvline(n * f0, color="0.8", lw=0.8, ls=":")
    if g_welch is not None:
        ax.semilogy(f_welch, g_welch, color="C2", lw=0.8, alpha=0.8, label="blade station, synthesis (Welch)")
    ax.semilogy(f_hz, g_rotational, color="C0", lw=1.2, label="blade station, exact (azimuth-averaged)")
    ax.semilogy(f_hz, g_body, color="C3", lw=1.2, ls="--", label="hub, body-fixed (Taylor)")
    ax.set_xlabel("f (Hz)")
    ax.set_ylabel(r"$G_{ww}$ ((m/s)$^2$/Hz)")
    ax.set_xlim(0, np.max(f_hz))
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    ax.set_title("(a) forward flight " + title, fontsize=8)
    if hover_f_hz is not None:
        ax = axes[0, 1]
        ax.stem(hover_f_hz, hover_power, basefmt=" ")
        ax.set_yscale("log")
        ax.set_xlabel("f (Hz)")
        ax.set_ylabel(r"line power ((m/s)$^2$)")
        ax.set_xlim(-0.5, np.max(f_hz))
        ax.grid(alpha=0.3, which="both")
        ax.set_title(r"(b) hover: lines at $n\Omega_R/2\pi$ (the frozen field, sampled every revolution)",
                     fontsize=8)
    fig.tight_layout()
    return fig


def example_data(ex=None) -> dict:
    """The figure's numbers for the rotor ``ex`` (default :data:`EXAMPLE`): exact spectra,
    a Welch estimate from the 2-D synthesis (same field, one station), hover lines."""
    import jax
    import scipy.signal

    from ..turbulence import rotational as rot
    from ..turbulence.spectra import dryden, von_karman

    ex = dict(EXAMPLE, **(ex or {}))
    om, r, sw, L, sp = ex["omega"], ex["radius"], ex["sigma_w"], ex["length_scale"], ex["spectrum"]
    V = ex["advance_ratio"] * om * ex["tip_radius"]
    f = np.linspace(0.01, ex["f_max_hz"], 2000)
    a = rot.averaged_spectrum(r, f, om, V, sw, L, sp)
    body = (von_karman if sp == "von-karman" else dryden)(f, sw, L, V, "lateral")
    dt = ex["dt_s"]
    t = np.arange(int(round(ex["duration_s"] / dt))) * dt
    kmax = np.pi / (dt * (om * r + V))
    grid = rot.field_grid(sw, L, sp, max_separation=2 * ex["tip_radius"] + L, kappa_max=kmax,
                          resolve_tol=0.1, n_theta_tail=64)
    w = np.asarray(rot.sample_gusts(jax.random.PRNGKey(ex["seed"]), np.arange(ex["n_real"]), grid,
                                    np.array([r]), t, om, V))[..., 0]
    fw, pw = scipy.signal.welch(w, fs=1 / dt, nperseg=2048, axis=-1)
    h = rot.hover_lines(np.array([r]), om, sw, L, sp, n_max=int(ex["f_max_hz"] * 2 * np.pi / om))
    return dict(ex=ex, speed=V, f_hz=f, g=np.asarray(a["g"]), error=float(np.max(np.asarray(a["error"]))), body=np.asarray(body),
                f_welch=fw, g_welch=pw.mean(0), grid_n=grid.n, grid_variance=float(grid.variance()),
                hover_f_hz=h["f_hz"], hover_power=np.asarray(h["power"])[:, 0, 0])


def main(path="docs/figures/rotational_spectrum.png"):
    d = example_data()
    ex = d["ex"]
    title = (f"r = {ex['radius']:g} m of R = {ex['tip_radius']:g} m, $\\Omega_R$ = {ex['omega']:g} rad/s, "
             f"$\\mu_R$ = {ex['advance_ratio']:g} (V = {d['speed']:.1f} m/s); {ex['spectrum']}, "
             f"$\\sigma_w$ = {ex['sigma_w']:g} m/s, L = {ex['length_scale']:g} m")
    fig = plot_rotational_spectrum(d["f_hz"], d["g"], d["body"], ex["omega"], title="\n" + title,
                                   f_welch=d["f_welch"], g_welch=d["g_welch"], hover_f_hz=d["hover_f_hz"],
                                   hover_power=d["hover_power"])
    fig.savefig(path, dpi=130)
    print(f"wrote {path}; exact error estimate {d['error']:.2e} (m/s)^2/Hz; synthesis {d['grid_n']} components, "
          f"variance {d['grid_variance']:.4f} of {ex['sigma_w'] ** 2:g} (m/s)^2")
    return d


if __name__ == "__main__":
    main(*sys.argv[1:2])
