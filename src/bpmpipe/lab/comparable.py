"""The one list of features that lab and model curves are compared on.

``lab show``, the virtual tests, the effects' signatures and the gap diagnosis all
read this list, so a feature means the same everywhere: its name (as computed by
:func:`bpmpipe.lab.features.curve_assessment`, or a result of a Brazilian test), its
unit, its definition, the tests and signals it needs, the curve stage it describes,
and the features it is a function of.  A feature with ``functions_of`` carries no
evidence of its own beyond those: count it once (compare it, or them, not both).

Definitions of the shape features (s = stress / peak; E_t(s) the tangent modulus over
a stress window, :func:`bpmpipe.lab.shape.tangent_profile`; E_50 the tangent over the
ISRM window 40-60 %, with its straight line eps = a + sigma / E_50):

* toe fraction: a / eps_peak, the strain the toe adds before the linear part, as a
  fraction of the strain at peak (the toe compensation of ASTM D638 and D695: the line
  of the linear part extended to zero stress);
* secant over tangent: E_sec50 / E_50 with E_sec50 = 0.5 sigma_peak / (a + 0.5
  sigma_peak / E_50), the secant to the 50 % point of that line;
* tangent profile at s: E_t(s) / E_50 at s = 0.1, 0.2, ... 0.9;
* initial over tangent: E_t(0.1) / E_50 (the first level of the profile);
* rounding: E_t(0.95) / max_s E_t(s), how far the stiffness has fallen just before
  the peak;
* stress at max tangent: the s at which E_t is largest.
"""

from dataclasses import dataclass

COMPRESSION = ("ucs", "triaxial")


@dataclass(frozen=True)
class Comparable:
    """One comparable feature (see the module docstring)."""

    name: str
    unit: str
    definition: str
    tests: tuple = COMPRESSION
    needs: tuple = ("axial",)
    stage: str = "pre-peak"
    functions_of: tuple = ()


def _profile(level):
    return Comparable(
        f"tangent_profile_{level:02d}", "1",
        f"tangent modulus over the stress window at {level} % of the peak / E_50",
        stage="toe" if level < 40 else ("linear" if level <= 60 else "crack growth"))


FEATURES = (
    Comparable("peak_pa", "Pa", "largest axial stress (the deviator of a triaxial test)",
               stage="peak"),
    Comparable("strain_at_peak", "1", "axial strain at the peak, from the seating point",
               stage="peak"),
    Comparable("young_pa", "Pa", "ISRM tangent modulus: line over 40-60 % of the peak",
               stage="linear"),
    Comparable("poisson", "1", "ISRM Poisson's ratio over 40-60 % of the peak",
               needs=("axial", "lateral"), stage="linear"),
    Comparable("toe_fraction", "1", "strain intercept of the 40-60 % line / strain at peak",
               stage="toe"),
    Comparable("secant_over_tangent", "1", "secant to the 50 % point of the 40-60 % line / "
               "its slope", stage="toe",
               functions_of=("toe_fraction", "strain_at_peak", "peak_pa", "young_pa")),
    *(_profile(level) for level in (10, 20, 30, 40, 60, 70, 80, 90)),
    Comparable("initial_over_tangent", "1", "tangent at 10 % of the peak / E_50",
               stage="toe", functions_of=("tangent_profile_10",)),
    Comparable("rounding", "1", "tangent at 95 % of the peak / the largest tangent",
               stage="crack growth"),
    Comparable("stress_at_max_tangent", "1", "stress / peak where the tangent is largest",
               stage="crack growth"),
    Comparable("sigma_cc_pa", "Pa", "crack closure: tangent first reaches 98 % of E",
               stage="toe"),
    Comparable("sigma_ci_pa", "Pa", "crack initiation by the lateral strain response",
               needs=("axial", "lateral"), stage="crack growth"),
    Comparable("sigma_cd_pa", "Pa", "crack damage: reversal of the volumetric strain",
               needs=("axial", "lateral"), stage="crack growth"),
    Comparable("post_peak_modulus_pa", "Pa", "slope over 25-75 % of the post-peak drop",
               stage="post-peak"),
    Comparable("bts_pa", "Pa", "Brazilian tensile strength 2 F_max / (pi D t)",
               tests=("bts",), needs=("load",), stage="peak"),
)
#: the features by name
BY_NAME = {f.name: f for f in FEATURES}
#: tangent_profile_50 is left out: E_t(0.5) over the shape window re-estimates E_50 and
#: is 1 up to the difference of the windows, so it carries no evidence of its own
LEFT_OUT = {"tangent_profile_50": "re-estimates E_50: 1 up to the windows' difference"}


def for_test(test, lateral=True):
    """The comparable features a test of type ``test`` gives (without lateral strain,
    those that need it are left out)."""
    return [f for f in FEATURES if test in f.tests and (lateral or "lateral" not in f.needs)]


def independent(names):
    """Those of ``names`` that are not functions of others in ``names`` (count each
    piece of evidence once)."""
    chosen = set(names)
    return [n for n in names if not set(BY_NAME[n].functions_of) & chosen]
