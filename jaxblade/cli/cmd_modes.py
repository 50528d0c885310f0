"""``jaxblade modes``: the coupled natural frequencies of the blade."""

from __future__ import annotations

from .common import add_blade_options, add_json_flag, blade_from_args, emit, enable_x64


def register(sub) -> None:
    p = sub.add_parser("modes", help="coupled natural frequencies of the blade (Hz)")
    add_blade_options(p)
    p.add_argument("--n-flap", type=int, default=3, help="flap modes (default 3)")
    p.add_argument("--n-torsion", type=int, default=2, help="torsion modes (default 2)")
    add_json_flag(p)
    p.set_defaults(func=run)


def run(args) -> int:
    enable_x64()
    import numpy as np

    from ..errors import InputError
    from ..params import Sizes
    from ..structure.galerkin import mode_labels, natural_frequencies
    from ..units import LBF_IN, LBF_IN2

    sizes = Sizes(n_flap=args.n_flap, n_torsion=args.n_torsion)
    blade = blade_from_args(args, sizes)
    f, _ = natural_frequencies(blade, sizes)
    f = np.asarray(f)
    if not np.all(np.isfinite(f)):
        raise InputError("blade", "gravity exceeds the bending stiffness",
                         "a blade that does not buckle under its own weight (m g R^3 / EI < 7.837)")
    labels = mode_labels(blade, sizes)
    payload = {
        "blade": "raw" if args.raw else "calibrated",
        "frequencies_hz": f.tolist(),
        "mode_labels": labels,
        "EI_N_m2": float(blade.EI),
        "K_phi_N_m_per_rad": float(blade.K_phi),
        "EI_lb_in2": float(blade.EI) / LBF_IN2,
        "K_phi_lb_in_per_rad": float(blade.K_phi) / LBF_IN,
    }
    lines = [f"blade: {payload['blade']} (EI = {blade.EI:.4f} N*m^2, K_phi = {blade.K_phi:.4f} N*m/rad)"]
    lines += [f"  {lab:<10s} {fr:10.4f} Hz" for lab, fr in zip(labels, f)]
    return emit(args, payload, "\n".join(lines))
