"""Re-tuning a model with an effect switched on, so that its calibration targets still hold.

A bonded-particle model at fixed ratios of its micro-parameters has a strength
proportional to its bond strengths and a modulus proportional to its bond and contact
moduli (Potyondy & Cundall 2004, section 3: the macro-properties follow from the
micro-properties by dimensional analysis, UCS ~ sigma_c and E ~ E_c at fixed ratios
sigma_c / c, E_c / E*, kappa).  So a model whose mean UCS and E over paired seeds are
UCS_eta and E_eta with an effect at level eta is brought back to the base model's UCS_0
and E_0 by scaling

* the strengths (``bond.tensile_strength`` and ``bond.cohesion`` together, and the flat
  joints' ``bond.fj_tensile_strength`` and ``bond.fj_cohesion`` when the model has flat
  joints: a flat-jointed contact's strength is theirs) by UCS_0 / UCS_eta, and
* the moduli (``bond.effective_modulus``, and ``contact.effective_modulus`` if set: when
  null it follows the bond's) by E_0 / E_eta.

The loading rate (``test.strain_per_transit``, per P-wave transit of the bond material)
and the time step follow the moduli, so the scaled run takes the same number of steps.
What dimensional analysis does not cover (the locked-in stress of genesis, which is
fixed, and the rate dependence of a dynamic model) is why the re-tuned run is measured,
its remaining error recorded and the scaling repeated when that error exceeds the
campaign's tolerance (tests/effects/test_signature_retune.py measures the scaling).
"""

from bpmpipe.params import resolve

#: the strength parameters scaled together (their ratio is kept)
STRENGTHS = ("bond.tensile_strength", "bond.cohesion")
#: the flat joints' strengths, scaled with them when flat joints are installed (a model
#: of parallel bonds only keeps them at their values, so its runs stay the same runs)
FLAT_JOINT_STRENGTHS = ("bond.fj_tensile_strength", "bond.fj_cohesion")
#: the modulus parameters scaled together (a null contact modulus follows the bond's)
MODULI = ("bond.effective_modulus", "contact.effective_modulus")
#: the calibration targets re-tuning restores, with the response variable of each
TARGETS = {"ucs": "ucs_pa", "young": "young_pa"}
#: re-tuning rounds after the first scaling, at most, when a target is still off by more
#: than the campaign's tolerance
EXTRA_ROUNDS = 1
#: strength factors tried in turn when a setting as is gives no UCS and E to re-tune on
#: (so weak that it fails before a modulus can be read, e.g. most bonds flawed and the
#: rest weak flat joints): the first that gives them starts the re-tuning
STRENGTH_PROBES = (2.0, 4.0, 8.0, 16.0)
#: paired seeds a signature's first ("as is") round runs on: its factors are the ratio of
#: the base model's mean to the effect's mean on the same seeds, and packing scatter
#: cancels in that ratio (``platen_friction`` 0.25 raised the UCS by 1.155-1.207 on five
#: seeds), so two estimate it well; every later round, which is the one kept, runs on all
#: the paired seeds and is checked against all of them
PROBE_SEEDS = 2


def scaled(params, strength_factor, modulus_factor):
    """``params`` with the strengths times ``strength_factor`` and the moduli times
    ``modulus_factor`` (resolved and validated; a null modulus stays null).

    Factors of exactly 1 return the parameters unchanged, bit for bit.
    """
    strengths = STRENGTHS + (FLAT_JOINT_STRENGTHS if has_flat_joints(params) else ())
    overrides = [(key, params[key] * strength_factor) for key in strengths]
    overrides += [(key, params[key] * modulus_factor) for key in MODULI
                  if params[key] is not None]
    return resolve(overrides, base=params)


def has_flat_joints(params):
    """True when some bonded pairs get a flat joint (``bond.model`` flat_joint and
    ``bond.fj_fraction`` > 0)."""
    return params["bond.model"] == "flat_joint" and params["bond.fj_fraction"] > 0.0


# UCS ~ sigma_c and E ~ E_c at fixed ratios (Potyondy & Cundall 2004, section 3)
def next_factors(strength_factor, modulus_factor, reached, wanted):
    """The scaling factors of the next re-tuning round.

    Parameters
    ----------
    strength_factor, modulus_factor : float
        The factors of the run that reached ``reached``.
    reached, wanted : Mapping[str, float]
        Mean ``ucs`` and ``young`` of that run and of the base model (same seeds).

    Returns
    -------
    tuple of float
        ``strength_factor * UCS_0 / UCS`` and ``modulus_factor * E_0 / E``.
    """
    return (strength_factor * wanted["ucs"] / reached["ucs"],
            modulus_factor * wanted["young"] / reached["young"])


def target_errors(reached, wanted):
    """Relative error of each target, ``reached / wanted - 1``."""
    return {name: reached[name] / wanted[name] - 1.0 for name in TARGETS}


def within(errors, tolerances):
    """True when every target's |relative error| is within its tolerance."""
    return all(abs(errors[name]) <= tolerances[name] for name in TARGETS)
