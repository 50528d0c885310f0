"""Figures 7 and 11: the gust PSD and the spectrum of the longitudinal turbulence."""

from __future__ import annotations

import numpy as np

from ..plots.canvas import subplots
from .figures import FigureResult


def _records(key_seed, n_real, t, f_hz, amp, stream):
    import jax
    import jax.numpy as jnp

    from ..turbulence.synthesis import realization_phases, shinozuka_sum

    key = jax.random.PRNGKey(key_seed)
    f = jnp.asarray(f_hz)

    def one(r):
        return shinozuka_sum(t, f, amp, realization_phases(key, r, len(f_hz), stream))

    return np.asarray(jax.jit(jax.vmap(one))(jnp.arange(n_real)))


def run_gust_psd(case: dict, progress=None) -> FigureResult:
    import scipy.signal

    from ..turbulence.sweep import linear_sweep
    from ..turbulence.synthesis import bin_centres_hz, shinozuka_amplitudes

    g = case["gust"]
    run = case["run"]
    level = g["psd_deg2_hz"]
    f0, f1 = g["band_hz"]
    n_bins = g["bins"]
    df = (f1 - f0) / n_bins
    f_hz = bin_centres_hz(f0, f1, n_bins)
    dt, T = run["dt_s"], run["duration_s"]
    t = np.arange(int(round(T / dt))) * dt
    amp = np.asarray(shinozuka_amplitudes(np.full(n_bins, level), df))  # deg
    x = _records(run["seed"], run["realizations"], t, f_hz, amp, 0)
    # Shinozuka records are sums of lines: the boxcar periodogram's power summed over each
    # bin of width df, divided by df, is the PSD estimate on the bins (Welch would leak
    # the lines into each other)
    fp, pp = scipy.signal.periodogram(x, fs=1 / dt, window="boxcar", axis=-1)
    edges = f0 + df * np.arange(int(np.ceil(1.5 * f1 / df)) + 1)
    idx = np.digitize(fp, edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    power = np.zeros(len(edges) - 1)
    np.add.at(power, idx[ok], pp.mean(axis=0)[ok] * (fp[1] - fp[0]))
    fw, p_mc = 0.5 * (edges[1:] + edges[:-1]), power / df
    sw = np.asarray(linear_sweep(t, f0, f1, T, level * (f1 - f0)))
    # one sweep is one deterministic record: a single boxcar periodogram over all of it
    fs_, ps_ = scipy.signal.periodogram(sw, fs=1 / dt, window="boxcar")
    band = (fw > f0 + 1) & (fw < f1 - 1)
    var_target = level * (f1 - f0)
    var_mc = float(np.mean(np.var(x, axis=1)))
    fig, ax = subplots(figsize=(6, 3.8))
    ax.step(fw, p_mc, where="mid", lw=1, label=f"Shinozuka, {run['realizations']} records (periodogram on the bins)")
    ax.plot(fs_, ps_, lw=0.8, label="linear sweep (periodogram)")
    ax.hlines(level, f0, f1, colors="k", linestyles="--", label="target (flat)")
    ax.set_xlim(0, 1.5 * f1)
    ax.set_xlabel("f (Hz)")
    ax.set_ylabel(r"$G_{\alpha}$ (deg$^2$/Hz)")
    ax.set_title(f"Fig. 7: {case['figure'].get('title', '')}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    rows = [[float(f), float(a), float(b), float(level if f0 <= f <= f1 else 0.0)]
            for f, a, b in zip(fw, p_mc, np.interp(fw, fs_, ps_))]
    comps = [("alpha_G PSD level in band", f"{level} deg^2/Hz on {f0:g}-{f1:g} Hz",
              f"{np.mean(p_mc[band]):.5f} deg^2/Hz (mean over the band)",
              "agrees" if abs(np.mean(p_mc[band]) / level - 1) < 0.1 else "differs"),
             ("alpha_G variance", f"{var_target:.4f} deg^2", f"{var_mc:.4f} deg^2 (records)",
              "agrees" if abs(var_mc / var_target - 1) < 0.05 else "differs"),
             ("sweep PSD in band", f"{level} deg^2/Hz", f"{np.mean(ps_[(fs_ > f0 + 1) & (fs_ < f1 - 1)]):.5f} deg^2/Hz",
              "the sweep is a deterministic stand-in; its PSD ripples about the level")]
    return FigureResult(case["_name"], 7, f"Fig. 7: {case['figure'].get('title', '')}",
                        ["f_hz", "psd_shinozuka_deg2_per_hz", "psd_sweep_deg2_per_hz", "psd_target_deg2_per_hz"],
                        rows, fig, comps)


def run_u_eta_spectrum(case: dict, progress=None) -> FigureResult:
    from ..params import Gust
    from ..turbulence.synthesis import STREAM_U_ETA, shinozuka_amplitudes

    gd = Gust()
    u0 = case["flow"]["u0_m_s"]
    ratio = case["gust"]["u_eta_rms_ratio"]
    n, f_band, f_hi = gd.u_eta_bins, gd.u_eta_band_hz, gd.u_eta_f_hi_hz
    df = f_band / n
    f_hz = (np.arange(n) + 0.5) * df
    level = (ratio * u0) ** 2 / f_hi  # (m/s)^2/Hz, flat on 0-f_hi
    psd = np.where(f_hz <= f_hi, level, 0.0)
    amp = np.asarray(shinozuka_amplitudes(psd, df))
    dt, T = case["run"]["dt_s"], case["run"]["duration_s"]
    t = np.arange(int(round(T / dt))) * dt
    x = _records(case["run"]["seed"], 1, t, f_hz, amp, STREAM_U_ETA)[0]
    spec = np.abs(np.fft.rfft(x)) * 2 / len(x)
    fr = np.fft.rfftfreq(len(x), dt)
    fig, ax = subplots(figsize=(6, 3.8))
    ax.plot(fr, spec, lw=0.8)
    ax.set_xlim(0, 100)
    ax.set_xlabel("f (Hz)")
    ax.set_ylabel(r"$|FFT(u_\eta)|$ (m/s)")
    ax.set_title(f"Fig. 11: {case['figure'].get('title', '')}", fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    rms = float(np.std(x))
    comps = [("u_eta rms / u0", "about 0.2 mu = 0.02", f"{rms / u0:.4f} (one 15 s record)",
              "agrees" if abs(rms / u0 / ratio - 1) < 0.15 else "differs"),
             ("u_eta band", "0-40 Hz, 100 components on 0-80 Hz",
              f"energy above {f_hi:g} Hz: {np.sum(spec[fr > f_hi + 1] ** 2) / np.sum(spec ** 2):.1e} of the total",
              "agrees")]
    rows = [[float(a), float(b)] for a, b in zip(fr, spec)]
    return FigureResult(case["_name"], 11, f"Fig. 11: {case['figure'].get('title', '')}",
                        ["f_hz", "fft_amplitude_m_s"], rows, fig, comps)
