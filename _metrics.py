import sys; sys.path.insert(0, "tests")
import numpy as np
import test_rotational_mc as T
from jaxblade.mc.driver import onera_mc_variance
res = onera_mc_variance(T.small_case(mu=0.0), realizations=256, seed=2, dt=T.DT, duration=3.0, settle_time=2.5, azimuth_bins=10)
for name, v, se in (("w", res.var_w, res.stderr_var_w), ("phi", res.var_phi, res.stderr_var_phi)):
    m = v.mean(); print("hover", name, "mean var", m, "max|v-m|/se", np.max(np.abs(v - m) / se), "max se/m", np.max(se / m), "peak-to-peak/m", np.ptp(v) / m)
# large field: reuse the test body with prints
import jax, math
from jaxblade.aero.rotor import rotor_case
from jaxblade.systems.onera import forward_flight_system
from jaxblade.integrate.discretize import discretize_periodic
from jaxblade.turbulence.rotational import body_fixed_gust
from jaxblade.mc import rotational as MR
case = T.small_case(L=1e5); R, seed = 128, 4
res = onera_mc_variance(case, realizations=R, seed=seed, dt=T.DT, duration=7.0, settle_time=6.0)
rc = rotor_case(case); s = forward_flight_system(rc); P = 50
pm = discretize_periodic(s, rc.flow, T.DT, P); n = s.layout.n; u = 1.0 / float(rc.flow.u0)
Phi, G0, G1 = (np.asarray(a) for a in (pm.Phi, pm.G0, pm.G1))
x = np.zeros(n)
for k in range(P): x = Phi[k] @ x + (G0[k] + G1[k]) * u
M = np.eye(n)
for k in range(P): M = Phi[k] @ M
x = np.linalg.solve(np.eye(n) - M, x); h = []
for k in range(P):
    h.append(np.asarray(s.outputs) @ x); x = Phi[k] @ x + (G0[k] + G1[k]) * u
h = np.array(h)
field = MR.field_grid_of(rc, T.DT)
W = np.asarray(body_fixed_gust(jax.random.PRNGKey(seed), np.arange(R), field, np.array([0.0]), 0.0))[:, 0]
for o, name in ((0, "w"), (1, "phi")):
    v = res.var_w if o == 0 else res.var_phi; se = res.stderr_var_w if o == 0 else res.stderr_var_phi
    ratio = v / (h[:, o] ** 2 * W.var())
    print("large", name, "max|ratio-1|", np.max(np.abs(ratio - 1)), "max|z| vs sigma_grid^2 h^2", np.max(np.abs((v - float(field.variance()) * h[:, o] ** 2) / se)), "peak var", v.max(), "sigma_grid^2", float(field.variance()), "sample var W", W.var())
