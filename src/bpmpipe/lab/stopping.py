"""When a strain-controlled loading test has gone far enough past its peak.

Two stop rules with the same interface (``from_params(params, broken_before)``,
``update(load, strain, broken)`` -> stop, ``peak``, ``strain_at_peak``,
``broken_before``): :class:`PeakWatch`, for the Brazilian and triaxial tests, and
:class:`PeakFraction`, the UCS test's (the load has fallen to a fraction of its peak,
or the strain limit is reached).  The UCS test keeps its own because a brittle UCS curve
always falls to the stop fraction, and the calibrated figures were measured with that
rule.

Both rules act past the peak only once a bond has broken *during the loading*
(``broken > broken_before``, the breaks counted when the loading started): before that
the load cannot fall for good, and a drop is the platens' seating or the stress wave of
the first transits (the platens start at full speed, so the load rises in steps, one per
P-wave transit, and may dip after the first).  Breaks before the loading do not count: a
flat-jointed specimen of weak elements loses thousands of them while it is consolidated
to the confining stress (10,313 on the Lac du Bonnet flat joint at resolution 13.5 and
10 MPa, docs/flat-joint.md), which is no failure; counting them let the dip after the
wave's first step stop that triaxial test at 5e-5 strain, 25 % past a 5 MPa "peak" at
3.3e-5.
"""

from dataclasses import dataclass


@dataclass
class PeakWatch:
    """Follows the loading curve and says when to stop.

    The test stops at the first of: the load falls below ``stop_fraction`` of the peak;
    the strain reaches ``max_strain``; the strain passes the strain at peak by
    ``post_peak_strain`` times that strain without a new peak (a ductile post-peak, as at
    high confinement, may never fall to the stop fraction).  The two post-peak rules act
    only once a bond has broken during the loading (module docstring).
    """

    stop_fraction: float
    max_strain: float
    post_peak_strain: float
    peak: float = 0.0
    strain_at_peak: float = 0.0
    #: bond breaks before the loading started (relaxation, consolidation)
    broken_before: int = 0

    @classmethod
    def from_params(cls, params, broken_before=0):
        return cls(params["test.stop_fraction"], params["test.max_strain"],
                   params["test.post_peak_strain"], broken_before=broken_before)

    def update(self, load, strain, broken):
        """Record one sample; True when the test should stop.

        Parameters
        ----------
        load : float
            Load or stress of the sample (any unit, positive in compression).
        strain : float
            Strain that the loading controls.
        broken : int
            Bonds broken so far, including those before the loading.
        """
        if load > self.peak:
            self.peak = load
            self.strain_at_peak = strain
        if strain >= self.max_strain:
            return True
        if broken <= self.broken_before or self.peak <= 0.0:
            return False
        return (load < self.stop_fraction * self.peak
                or strain - self.strain_at_peak > self.post_peak_strain * self.strain_at_peak)


@dataclass
class PeakFraction:
    """Stops when the load falls below ``stop_fraction`` of the peak so far, once a bond
    has broken during the loading, or when the strain reaches ``max_strain`` (the UCS
    test's rule).

    Without a broken bond the load cannot fall for good: a drop then is the platens'
    seating (balls bouncing off a platen), which a specimen that starts soft (open
    microcracks, :mod:`bpmpipe.effects.flaws`) shows above the fraction of its first
    samples."""

    stop_fraction: float
    max_strain: float
    peak: float = 0.0
    strain_at_peak: float = 0.0
    #: bond breaks before the loading started (relaxation)
    broken_before: int = 0

    @classmethod
    def from_params(cls, params, broken_before=0):
        return cls(params["test.stop_fraction"], params["test.max_strain"],
                   broken_before=broken_before)

    def update(self, load, strain, broken):
        """Record one sample; True when the test should stop."""
        if load > self.peak:
            self.peak = load
            self.strain_at_peak = strain
        return (broken > self.broken_before and self.peak > 0.0
                and load < self.stop_fraction * self.peak
                or strain >= self.max_strain)


#: the stop rules by name, as restart files record them
STOP_RULES = {rule.__name__: rule for rule in (PeakWatch, PeakFraction)}
