"""The allowed values of the string options (and the few defaults and names the
options' help shows), in a module that imports no JAX: the
command line's parser reads them to answer ``--help`` and argument errors at once; the
core (params, spectra, api, the distributed runs) takes them from here."""

#: Where the ONERA apparent-mass lift acts (``Onera.apparent_mass_at``; docs/model.md 6.1).
APPARENT_MASS_AT = ("quarter-chord", "midchord")

#: How a spectrum input's numbers are read (converted to one-sided per Hz in one place,
#: ``turbulence.spectra.to_one_sided_per_hz``; docs/model.md "The paper's numbers").
PSD_CONVENTIONS = ("one-sided-per-hz", "two-sided-per-rad-s", "paper")

#: The classical gust force's stream scaling: 2 pi rho b U u0 S alpha_G (the paper's
#: Eq. 8) or 2 pi rho b U^2 S alpha_G (as the paper's ONERA model, U_z = U alpha).
GUST_FORCES = ("u-u0", "u2")

#: How the rotor's turbulence is sampled (``Rotor.turbulence``): one vertical gust
#: w_G(t) over the whole disk ("body-fixed"), or a frozen field over the disk plane
#: sampled at each element's moving position ("rotational").
ROTOR_TURBULENCE = ("body-fixed", "rotational")
#: The frozen field's spectrum (``Rotor.field_spectrum``).
FIELD_SPECTRA = ("von-karman", "dryden")

#: The spectra of alpha_G that every variance method takes (turbulence.spectra.alpha_spectrum_fields).
ALPHA_SPECTRA = ("flat", "dryden", "von-karman", "table")

#: The variance methods' names, in the order of ``jaxblade.api.METHODS`` (api checks they agree).
METHOD_NAMES = ("classical-tf", "classical-exact", "onera-exact", "onera-mc", "onera-superposed")

#: Seconds allowed for all processes of a distributed run to join (mc.processes).
DEFAULT_TIMEOUT_S = 60.0
#: Environment variables a distributed run reads when its options are not given (mc.processes).
ENV = dict(coordinator="JAXBLADE_COORDINATOR", num_processes="JAXBLADE_NUM_PROCESSES",
           process_id="JAXBLADE_PROCESS_ID", timeout_s="JAXBLADE_CONNECT_TIMEOUT",
           lost_after_s="JAXBLADE_LOST_AFTER")
