"""The models assembled, each once (docs/model.md section 8): structure + aerodynamics ->
matrices / state space.

- :mod:`.strip`: the strip-theory wing both models are built from (the blade, or a
  2-DOF typical section), and the span Gram matrices;
- :mod:`.classical`: the classical model's Eq. 16 per input bin: one ``ClassicalSystem``
  (structure + section + stream: the paper's ``PulsatingStream`` or a rotor's
  ``RotorStream`` in forward flight), its section matrices from
  ``aero.classical.classical_loads``, the first-order form;
- :mod:`.onera`: the 4N + NN ONERA state space of Eq. 17 (``OneraSystem``);
- :mod:`.resolvent`: the closed-form inverse of the ONERA dof mass (the u_eta Monte
  Carlo's right-hand side without a solve);
- :mod:`.build`: the builder, a case read once (the one place where a rotor case is
  told from the nonrotating blade): its stream, its classical and ONERA systems, its
  deterministic inputs and limits.
"""

from .build import classical_system, onera_system
from .classical import ClassicalSystem, assemble_classical, first_order
from .onera import OneraSystem, StateLayout, assemble_onera
from .resolvent import MassResolvent, mass_resolvent, with_mass_resolvent
from .strip import Strip, blade_strip, span_gram, typical_section

__all__ = [
    "Strip", "blade_strip", "typical_section", "span_gram",
    "ClassicalSystem", "assemble_classical", "classical_system", "first_order",
    "OneraSystem", "StateLayout", "assemble_onera", "onera_system",
    "MassResolvent", "mass_resolvent", "with_mass_resolvent",
]
