"""The builder: a :class:`jaxblade.params.Case` read once, into the values the methods
take. It is the one place in the core where a rotor case is told from the paper's
nonrotating blade: :func:`flight` reads ``Case.rotor`` once and returns the case's
flight, :data:`NONROTATING` (no rotor: the paper's blade in its pulsating stream) or
:data:`FORWARD_FLIGHT` (a Rotor in forward flight, docs/model.md "Forward flight"); the
functions below are its methods, so that a method of the package is a function of what
they return, with no rotor test of its own:

- :func:`rotor_case`: the case on its own stream (a rotor's Flow is
  ``aero.rotor.rotor_flow``'s: the rotor's period and reference stream);
- :func:`spin`: the Rotor the structure spins with (a Rotor at zero speed, hub at the
  axis, for the nonrotating blade);
- :func:`classical_stream`, :func:`classical_system`, :func:`bin_aero`: the classical
  section's stream (``PulsatingStream`` / ``RotorStream``), its system and the gust
  bins' C and S at the speed each station meets;
- :func:`classical_parts`, :func:`onera_parts`: a case's assembly (the classical system
  and its bins' C and S, the ONERA system), each one compiled program, that the concrete
  methods pass to theirs as an argument: a method's program then compiles without the
  mode shapes, the strip and the Bessel functions, and one assembly serves every program
  of a case (multipliers, curves, mean response);
- :func:`onera_system`: the ONERA system (``assemble_onera`` at u0, or
  ``forward_flight_system``); :func:`onera_mean_input`: t -> (A(t), b(t)) of its
  deterministic inputs (theta0, or the pitch and the inflow); :func:`lifted_theta0`: the
  deterministic input of the lifted Monte Carlo plan (theta0, or 0);
- :func:`excitation`: the case's excitation (``jaxblade.excitation``): the gust bins
  of its Gust spectrum, or a rotor's rotationally sampled field (Rotor.turbulence);
- the limits, host side, before any compile, InputError naming the parameter:
  :func:`check_rotor`, :func:`check_classical_rotor` (nothing without a rotor),
  :func:`not_for_rotor` (a method without forward flight), :func:`require_rotor` (a
  rotor-only analysis).

Pipeline: params -> structure -> aero -> systems (strip, classical, onera) -> this
builder -> periodic, mc, analysis -> api.
"""

from __future__ import annotations

import jax.numpy as jnp

from ..compiled import jitted, program
from ..aero.functions import sears, theodorsen
from ..aero.rotor import inflow_ratio, on_rotor_flow, pitch, refuse_reversed_flow, rotor_limits, tip_radius
from ..aero.stream import pulsating_stream
from ..errors import InputError
from ..excitation import GUST_BINS, OF_TURBULENCE, GustBins, SampledField
from ..params import Case, Rotor
from .classical import (BinAero, ClassicalSystem, PulsatingStream, RotorStream, assemble_classical,
                        classical_rotor_limits, quadrature_semichord)
from .onera import OneraSystem, assemble_onera, forward_flight_system
from .strip import blade_strip, section_stations

__all__ = ["NONROTATING", "FORWARD_FLIGHT", "flight", "rotor_case", "spin", "classical_stream", "classical_system",
           "bin_aero", "onera_system", "classical_parts", "onera_parts", "onera_mean_input", "lifted_theta0",
           "excitation", "check_rotor", "check_attached", "check_classical_rotor",
           "not_for_rotor", "require_rotor", "frozen_stream_verdict", "onera_lag_rate", "stream_max_speed"]


class NonrotatingFlight:
    """The paper's blade, not spinning, in the pulsating stream of case.flow."""

    #: where a user finds the blade's own stability, beside a classical bin's verdict
    own_stability = "`jaxblade flutter --model classical`"

    def case(self, case: Case) -> Case:
        return case

    def spin(self, case: Case) -> Rotor:
        return Rotor()

    def classical_stream(self, case: Case, b, a, radial: bool) -> PulsatingStream:
        return PulsatingStream.of(b, case.flow, case.classical.gust_force)

    def onera_system(self, case: Case) -> OneraSystem:
        return assemble_onera(blade_strip(case), case.onera, case.flow.u0)

    def onera_mean_input(self, case: Case, system: OneraSystem):
        def Ab(t):
            U, Ud = pulsating_stream(case.flow, t)
            A, B = system.AB(U, Ud)
            return A, (case.flow.theta0 * B).astype(complex)

        return Ab

    def lifted_theta0(self, case: Case):
        return case.flow.theta0

    def excitation(self, case: Case) -> GustBins:
        return GUST_BINS

    def check_rotor(self, case: Case, rotational: bool) -> None:
        return None

    def check_attached(self, case: Case, what: str) -> None:
        return None

    def check_classical_rotor(self, case: Case, rotational: bool) -> None:
        return None

    def not_for_rotor(self, case: Case, what: str, why: str) -> None:
        return None

    def require_rotor(self, case: Case, what: str, instead: str) -> None:
        raise InputError("Case.rotor", None, f"a Rotor ({what}; a nonrotating blade: {instead})")

    def frozen_stream_verdict(self, case: Case, verdict):
        return verdict(case)

    def stream_max_speed(self, case: Case) -> float:
        flow = case.flow  # the pulsating stream's top and four rms of u_eta
        return float(flow.u0) * (1.0 + abs(float(flow.mu)) + 4.0 * float(case.gust.u_eta_rms_ratio))

    def onera_lag_rate(self, case: Case) -> tuple[float, str]:
        fl = float(case.onera.lam) * float(case.flow.u0) * (1.0 + float(case.flow.mu)) / case.blade.b_min
        return fl, "the ONERA lag rate lambda u0 (1 + mu) / b"


class RotorFlight:
    """A rotor blade in forward flight (``case.rotor``; docs/model.md "Forward flight")."""

    #: (the p-k flutter search takes no rotor)
    own_stability = ("the rotating blade's own stability: `jaxblade flutter --case FILE`, the ONERA model's sweep "
                     "over the rotation speed")

    def case(self, case: Case) -> Case:
        return on_rotor_flow(case)

    def spin(self, case: Case) -> Rotor:
        return case.rotor

    def classical_stream(self, case: Case, b, a, radial: bool) -> RotorStream:
        return RotorStream.of(case, b, a, radial=radial)

    def onera_system(self, case: Case) -> OneraSystem:
        return forward_flight_system(case)

    def onera_mean_input(self, case: Case, system: OneraSystem):
        """The pitch theta(psi) and its rate, and the uniform inflow -lambda Omega_R R_tip
        on every element, by one linear solve (``OneraSystem.AB_inputs``)."""
        v_i = inflow_ratio(case.rotor) * case.rotor.speed * tip_radius(case)
        ones = jnp.ones(case.sizes.n_elements)

        def Ab(t):
            U, Ud = pulsating_stream(case.flow, t)
            th, thd = pitch(case.rotor, t)
            d = jnp.concatenate([jnp.stack([th, thd]), -v_i * ones])
            A, _, E = system.AB_inputs(U, Ud)
            return A, (E @ d).astype(complex)

        return Ab

    def lifted_theta0(self, case: Case):
        return 0.0  # the gust part alone: a rotor's pitch and inflow are not one input times B

    def excitation(self, case: Case) -> GustBins | SampledField:
        return OF_TURBULENCE[case.rotor.turbulence]

    def check_rotor(self, case: Case, rotational: bool) -> None:
        rotor_limits(case, rotational=rotational)

    def check_attached(self, case: Case, what: str) -> None:
        refuse_reversed_flow(case, what)

    def check_classical_rotor(self, case: Case, rotational: bool) -> None:
        classical_rotor_limits(case, rotational=rotational)
        rotor_limits(case, rotational=rotational)

    def not_for_rotor(self, case: Case, what: str, why: str) -> None:
        raise InputError("Case.rotor", "a Rotor", f"None for {what} ({why})")

    def require_rotor(self, case: Case, what: str, instead: str) -> None:
        return None

    def frozen_stream_verdict(self, case: Case, verdict):
        return None  # no constant-speed (p-k) model of the rotating blade

    def stream_max_speed(self, case: Case) -> float:
        rot = case.rotor  # the tip's stream bounds every element's (no u_eta for a rotor)
        return float(rot.speed) * (float(rot.hub_radius) + float(case.blade.R)) * (1.0 + float(rot.advance_ratio))

    def onera_lag_rate(self, case: Case) -> tuple[float, str]:
        rot = case.rotor  # the tip's stream bounds every element's (docs/model.md "Forward flight")
        u_max = float(rot.speed) * (float(rot.hub_radius) + float(case.blade.R)) * (1.0 + float(rot.advance_ratio))
        return float(case.onera.lam) * u_max / case.blade.b_min, "the ONERA lag rate lambda Omega_R R_tip (1 + mu_R) / b"


#: not_for_rotor's default reason.
NO_FORWARD_FLIGHT = "its forward flight is not built; see api.ROTOR_METHODS for the rotor methods"

#: The two flights a case can have (``flight``).
NONROTATING = NonrotatingFlight()
FORWARD_FLIGHT = RotorFlight()


def flight(case: Case) -> NonrotatingFlight | RotorFlight:
    """The flight of ``case``: FORWARD_FLIGHT where it has a Rotor, else NONROTATING
    (static: read from the pytree's structure, never from a traced leaf)."""
    return NONROTATING if case.rotor is None else FORWARD_FLIGHT


def rotor_case(case: Case) -> Case:
    """``case`` on its own stream: a rotor case with its Flow replaced by
    ``aero.rotor.rotor_flow`` (the rotor's period and reference stream; idempotent),
    ``case`` itself without a rotor. Differentiable."""
    return flight(case).case(case)


def spin(case: Case) -> Rotor:
    """The Rotor the structure of ``case`` spins with: case.rotor, or a Rotor at zero
    speed with its hub at the axis for the nonrotating blade."""
    return flight(case).spin(case)


def classical_stream(case: Case, *, radial: bool = True) -> PulsatingStream | RotorStream:
    """The stream of ``case`` met by its classical section: the pulsating stream of
    case.flow (with case.classical's gust force), or with a rotor the rotor's (on
    :func:`rotor_case`). radial=False drops a rotor's radial flow (the limit checks
    only). Differentiable in every leaf."""
    case = rotor_case(case)
    b, a = section_stations(case.blade, case.sizes)[:2]
    return flight(case).classical_stream(case, b, a, radial)


def classical_system(case: Case, *, radial: bool = True) -> ClassicalSystem:
    """The classical system of ``case`` (differentiable in every physical leaf of blade,
    flow and rotor): the blade's strip in :func:`classical_stream`. radial as there."""
    # one compiled assembly, not one XLA compile per array operation when called eagerly
    return jitted(_assembled_classical, radial=radial)(case)


def _assembled_classical(case: Case, *, radial: bool) -> ClassicalSystem:
    return assemble_classical(blade_strip(rotor_case(case)), classical_stream(case, radial=radial))


def bin_aero(case: Case, f_hz=None) -> BinAero:
    """C(k_i) and S(k_i) at the gust bins f_i (Hz; default case.gust's bin centres),
    k_i = 2 pi f_i b / U with U the mean speed the section meets (u0, or a rotor
    station's own Omega_R r_s). Fields have shape (n_bins,); C and S (n_bins, nq) where
    the section or the speed varies along the span (b at the quadrature stations,
    ``systems.strip.section_stations``)."""
    f_hz = case.gust.bin_centres_hz() if f_hz is None else f_hz
    omega = 2.0 * jnp.pi * jnp.asarray(f_hz)
    b = quadrature_semichord(case)
    speed = classical_stream(case).speed
    k = (omega if jnp.ndim(b) == 0 and jnp.ndim(speed) == 0 else omega[:, None]) * b / speed
    return BinAero(omega=omega, C=theodorsen(k), S=sears(k))


@program  # one compiled assembly, not one XLA compile per array operation when called eagerly
def onera_system(case: Case) -> OneraSystem:
    """The ONERA blade system of ``case`` (blade, flow, onera, sizes; pure and
    differentiable in every physical parameter): ``assemble_onera`` at the flow's u0
    (t_T = b/u0; mu, omega, theta0 define U(t) and the input, later), or with a rotor
    ``forward_flight_system`` (on :func:`rotor_case`)."""
    return flight(case).onera_system(case)


@program
def classical_parts(case: Case) -> tuple[ClassicalSystem, BinAero]:
    """(:func:`classical_system`, :func:`bin_aero`) of ``case`` on its own stream
    (:func:`rotor_case`), as one compiled program: a method's program that takes them
    as arguments compiles without the assembly, and one assembly serves every method
    of a case (the multipliers, the curves, the mean response). Differentiable."""
    case = rotor_case(case)
    return classical_system(case), bin_aero(case)


@program
def onera_parts(case: Case) -> OneraSystem:
    """:func:`onera_system` of ``case`` on its own stream (:func:`rotor_case`), as its
    own compiled program (as :func:`classical_parts`). Differentiable."""
    return onera_system(rotor_case(case))


def onera_mean_input(case: Case, system: OneraSystem):
    """t -> (A(t), b(t)) (b complex, n): the ONERA ``system`` of ``case`` (on its own
    stream, :func:`rotor_case`) and the rate of its deterministic inputs: theta0 B(t), or
    a rotor's pitch theta(psi), its rate and the uniform inflow (docs/model.md "Forward
    flight")."""
    return flight(case).onera_mean_input(case, system)


def lifted_theta0(case: Case):
    """The deterministic input (rad) of the lifted Monte Carlo plan, whose response is
    theta0 times one column: the flow's theta0, or 0 for a rotor (its pitch and inflow
    are not one input times B; their mean response is onera-exact's)."""
    return flight(case).lifted_theta0(case)


def excitation(case: Case) -> GustBins | SampledField:
    """The excitation of ``case`` (``jaxblade.excitation``): SAMPLED_FIELD for a rotor
    with Rotor.turbulence = "rotational" (its rotationally sampled field), else GUST_BINS
    (the gust bins of case.gust, body-fixed). Static: read from the pytree's structure
    and static fields, never from a traced leaf."""
    return flight(case).excitation(case)


def check_rotor(case: Case, *, rotational: bool = False) -> None:
    """The limits of the forward-flight model (``aero.rotor.rotor_limits``), host side,
    before any compile; nothing for a case without a rotor. rotational: whether the caller
    takes the rotationally sampled field."""
    flight(case).check_rotor(case, rotational)


def check_attached(case: Case, what: str) -> None:
    """For ``what``, a model without a reversed-flow section: a rotor case whose
    innermost element meets reversed flow refused (``aero.rotor.refuse_reversed_flow``),
    host side; nothing for the nonrotating blade, whose stream never reverses."""
    flight(case).check_attached(case, what)


def check_classical_rotor(case: Case, *, rotational: bool = False) -> None:
    """The limits of the classical forward flight (``systems.classical.classical_rotor_limits``
    and ``aero.rotor.rotor_limits``), host side, before any compile; nothing for a case
    without a rotor. rotational: whether the caller takes Rotor.turbulence = "rotational"
    (``periodic.classical_rotational``)."""
    flight(case).check_classical_rotor(case, rotational)


def frozen_stream_verdict(case: Case, verdict):
    """``verdict(case)`` (a constant-speed stability model's verdict, e.g.
    ``analysis.flutter.pk_stability``) for the nonrotating blade in its stream; None for a
    rotor, whose blade has no such model (its methods keep their own Floquet checks)."""
    return flight(case).frozen_stream_verdict(case, verdict)


def onera_lag_rate(case: Case) -> tuple[float, str]:
    """(rate in rad/s, what it is): the fastest ONERA circulation lag lambda U_max / b of
    ``case`` (U_max the highest speed its stream reaches, b the smallest semichord). Host
    side, concrete."""
    return flight(case).onera_lag_rate(case)


def stream_max_speed(case: Case) -> float:
    """The highest stream speed (m/s) an element of ``case`` meets, host side: u0 (1 + |mu|
    + 4 u_eta_rms_ratio) in the pulsating stream (its top and four rms of u_eta), the tip's
    Omega_R R_tip (1 + mu_R) for a rotor."""
    return flight(case).stream_max_speed(case)


def not_for_rotor(case: Case, what: str, why: str = NO_FORWARD_FLIGHT) -> None:
    """InputError naming Case.rotor if ``case`` has a rotor: ``what`` (a method or
    analysis) has no forward flight (``why``: the reason, and what to use instead)."""
    flight(case).not_for_rotor(case, what, why)


def require_rotor(case: Case, what: str, instead: str) -> None:
    """InputError naming Case.rotor if ``case`` has none: ``what`` is a rotor's (for the
    nonrotating blade: ``instead``)."""
    flight(case).require_rotor(case, what, instead)
