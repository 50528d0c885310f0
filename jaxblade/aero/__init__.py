"""Aerodynamics: Theodorsen/Sears functions, classical (Greenberg) section loads, the
linear ONERA element (one spanwise station), the stream U(t). Public API re-exported
here; see the submodules for the equations. The lift comparison of the paper's Figs.
2-6, which runs these loads through time, is :mod:`jaxblade.analysis.lift`.
"""

from .classical import (
    apparent_mass_loads,
    circulatory_loads,
    circulatory_velocity,
    classical_loads,
    pulsation_through_c,
)
from .functions import (
    apply_transfer,
    bessel01,
    hankel2_01,
    kussner_exact,
    kussner_sears_sparks,
    lag_function,
    sears,
    theodorsen,
    wagner_exact,
    wagner_jones,
)
from .onera import onera_alpha, onera_circulation_rate, onera_lift_parts, onera_loads

__all__ = [
    "apparent_mass_loads", "circulatory_loads", "circulatory_velocity", "classical_loads", "pulsation_through_c",
    "apply_transfer", "bessel01", "hankel2_01", "kussner_exact", "kussner_sears_sparks", "lag_function", "sears",
    "theodorsen", "wagner_exact", "wagner_jones",
    "onera_alpha", "onera_circulation_rate", "onera_lift_parts", "onera_loads",
]
