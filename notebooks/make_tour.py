"""Writes notebooks/tour.ipynb and executes it at the quick sizes, its outputs (figures
inline) stored. Run: PYTHONPATH=. python notebooks/make_tour.py [--no-execute]"""

import os
import sys
from pathlib import Path

import nbformat as nbf

cells = [
    ("md", """# A tour of jaxblade

Tang & Dowell (1995), Part I: a flexible nonrotating rotor blade in a pulsating stream
U = u0 (1 + mu sin Omega t), excited by a lateral gust alpha_G. This notebook goes
parameters -> modes -> lift comparison -> variance by the three methods (and its gradient)
-> identification, through the public API (`jaxblade.default_case`, `jaxblade.variance`, ...).

`QUICK = True` keeps every step small (the tests run it that way, and the outputs stored
with the notebook are those); set it to `False` for the paper's sizes."""),
    ("code", """import os
QUICK = os.environ.get("JAXBLADE_TOUR_QUICK", "1") == "1"

import numpy as np
import jaxblade
from jaxblade import Onera, units"""),
    ("md", """## 1. Parameters and modes

Table 1 is converted to SI once (`jaxblade.units`). `jaxblade.default_case()` is the paper's
case (u0 = 23 m/s, mu = 0.1, Omega = 8 Hz, 0.0027 deg^2/Hz on 0-40 Hz) on the default blade,
whose EI and K_phi are calibrated so that the coupled first flap and torsion frequencies are
10.0 and 17.8 Hz; `raw=True` takes Table 1 as printed. Any field is overridden by name (SI)."""),
    ("code", """for raw in (True, False):
    m = jaxblade.modes(jaxblade.default_case(raw=raw))
    print("raw" if raw else "calibrated", {lab: round(float(f), 3) for lab, f in zip(m.labels, m.frequencies_hz)})"""),
    ("md", """## 2. Lift comparison (Figs. 4-5)

The cycle mean and the rms (about the mean) of L/L0 against k_Omega, for the classical model and
ONERA with lambda_l = 0.15 and 0.3, vmapped over k in one call."""),
    ("code", """from jaxblade.analysis.lift import lift_sweep
k = np.linspace(0.02, 1.0, 8 if QUICK else 60)
classical = lift_sweep(k, model="classical")
onera15 = lift_sweep(k, onera=Onera(lam=0.15))
onera30 = lift_sweep(k, onera=Onera(lam=0.3))
for name, d in (("classical", classical), ("ONERA 0.15", onera15), ("ONERA 0.3", onera30)):
    print(f"{name:>10s} mean {np.asarray(d['mean'])[[0, -1]].round(4)}  rms {np.asarray(d['rms'])[[0, -1]].round(4)}")"""),
    ("md", """## 3. Variance of the tip response against azimuth

The paper's case: u0 = 23 m/s, Omega = 8 Hz, mu = 0.1, theta0 = 0, alpha_G flat 0.0027 deg^2/Hz on 0-40 Hz.
Three methods: the exact periodic steady state (classical and ONERA), the paper's time-frequency
method (classical), and the direct time-domain Monte Carlo (ONERA). The exact ONERA variance is
what the Monte Carlo converges to: their difference is sampling error, and the classical-ONERA
difference is model error."""),
    ("code", """case = jaxblade.default_case(n_bins=10) if QUICK else jaxblade.default_case()
mc = dict(realizations=32, duration=4.0) if QUICK else dict(realizations=1024, duration=15.0)
results = {method: jaxblade.variance(case, method, **(mc if method == "onera-mc" else {}))
           for method in ("classical-exact", "classical-tf", "onera-exact", "onera-mc")}
for name, r in results.items():
    j = r.to_json()
    print(f"{name:>16s}: peak sigma_w = {j['peak_sigma_w_tip_in']:.4f} in at psi = {j['peak_w_psi_over_pi']:.2f} pi, "
          f"peak sigma_phi = {j['peak_sigma_phi_tip_deg']:.4f} deg")"""),
    ("code", """%matplotlib inline
from jaxblade.plots.variance import plot_variance_panels
curves = [dict(label=n, method=n, psi_over_pi=r.psi_over_pi, var_w_in2=np.asarray(r.var_w) / units.INCH**2,
               var_phi_deg2=np.asarray(r.var_phi) / units.DEG**2) for n, r in results.items()]
fig = plot_variance_panels(curves, "Tip variance against azimuth")
fig  # a matplotlib Figure (the plots choose no backend): shown as the cell's value"""),
    ("md", """The exact variances are differentiable: `jax.grad` passes through `jaxblade.variance`
(here the derivative of the peak flap variance with respect to the mean speed, m^2 per m/s)."""),
    ("code", """import jax
peak = lambda u0: jaxblade.variance(jaxblade.default_case(u0=u0, n_bins=case.gust.n_bins), "onera-exact").var_w.max()
print("d(peak var_w)/d(u0) =", float(jax.grad(peak)(23.0)), "m^2 per m/s")"""),
    ("md", """## 4. Identification of lambda_l

Fit the ONERA lag coefficient to the classical lift curves by L-BFGS (optax), differentiating
through the `lax.scan` of the circulation equation."""),
    ("code", """fit = jaxblade.fit_onera("lift", fit=("lam",), k_omega=np.linspace(0.02, 0.3, 4 if QUICK else 12))
print(f"lambda_l = {fit.values['lam']:.4f} (loss {fit.loss:.3g} after {fit.iterations} iterations)")"""),
]

nb = nbf.v4.new_notebook()
nb["cells"] = [nbf.v4.new_markdown_cell(s) if kind == "md" else nbf.v4.new_code_cell(s) for kind, s in cells]
nb["metadata"]["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
if "--no-execute" not in sys.argv[1:]:
    from nbclient import NotebookClient

    os.environ["JAXBLADE_TOUR_QUICK"] = "1"
    NotebookClient(nb, timeout=1800, kernel_name="python3",
                   resources={"metadata": {"path": str(Path(__file__).parent)}}).execute()
nbf.write(nb, Path(__file__).with_name("tour.ipynb"))
