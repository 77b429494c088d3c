"""The stop rules: a drop of the load before any bond broke *during the loading* is the
platens' seating or the loading's first stress wave, not failure (the seating made a
flawed specimen's UCS test stop at its first samples; the wave, with the breaks of the
consolidation counted, stopped a flat-joint triaxial test at 5e-5 strain)."""

from bpmpipe import params
from bpmpipe.lab.driver import run_loading
from bpmpipe.lab.stopping import PeakFraction, PeakWatch

#: the first samples of the flat-joint triaxial test that stopped too early (Lac du
#: Bonnet flat joint, installation gap 0.6, resolution 13.5, sigma_3 10 MPa): axial
#: strain, deviator [Pa], breaks.  The load rises one step per P-wave transit (four
#: samples) and dips after the first step; the 10,313 element breaks all happened during
#: the consolidation to sigma_3, before the loading; the first break of the loading is at
#: sample 13, on a rising curve
WAVE_TOE = [(1.6624e-05, 4.9326e6), (3.3247e-05, 5.2462e6), (4.9871e-05, 5.1970e6),
            (6.6494e-05, 5.2065e6), (8.3118e-05, 9.5107e6), (9.9741e-05, 10.386e6),
            (1.1636e-04, 10.820e6), (1.3299e-04, 11.198e6), (1.4961e-04, 15.248e6)]
BREAKS_BEFORE_LOADING = 10_313


def test_peak_fraction_ignores_a_drop_before_the_first_break():
    watch = PeakFraction(stop_fraction=0.7, max_strain=0.05)
    assert not watch.update(1.8, 1e-5, 0)
    assert not watch.update(0.9, 2e-5, 0)       # seating: below 0.7 of 1.8, no break
    assert not watch.update(20.0, 2e-3, 4)
    assert watch.update(13.9, 2.1e-3, 30)       # below 0.7 of the peak, bonds broken
    assert watch.peak == 20.0 and watch.strain_at_peak == 2e-3
    assert PeakFraction(0.7, 1e-3).update(1.0, 1e-3, 0)   # the strain limit always stops


def test_peak_fraction_ignores_the_breaks_before_the_loading():
    watch = PeakFraction(stop_fraction=0.7, max_strain=0.05, broken_before=500)
    assert not watch.update(1.8, 1e-5, 500)
    assert not watch.update(0.9, 2e-5, 500)     # seating, 500 bonds broken before loading
    assert not watch.update(20.0, 2e-3, 501)
    assert watch.update(13.9, 2.1e-3, 530)


def test_peak_watch_does_not_stop_at_the_wave_step_of_a_flat_jointed_specimen():
    watch = PeakWatch(0.7, 0.05, 0.25, broken_before=BREAKS_BEFORE_LOADING)
    assert not any(watch.update(load, strain, BREAKS_BEFORE_LOADING) for strain, load in WAVE_TOE)
    assert watch.peak == WAVE_TOE[-1][1]
    # once the loading breaks bonds the post-peak rule acts, 25 % past the peak strain
    watch = PeakWatch(0.7, 0.05, 0.25, broken_before=BREAKS_BEFORE_LOADING)
    watch.update(100e6, 2e-3, BREAKS_BEFORE_LOADING + 50)
    assert not watch.update(99e6, 2.5e-3, BREAKS_BEFORE_LOADING + 60)
    assert watch.update(99e6, 2.51e-3, BREAKS_BEFORE_LOADING + 60)


class ScriptedModel:
    """As much of a Model as :func:`run_loading` uses, with breaks before the loading."""

    def __init__(self, broken):
        self.broken, self.step_count = broken, 0

    def step(self, n):
        self.step_count += n

    def break_counts(self):
        return self.broken, 0


class ScriptedLoading:
    """A loading whose samples are :data:`WAVE_TOE`, then a peak and a drop."""

    test = "scripted"
    stop_rule = PeakWatch
    columns = ("strain", "load", "broken")

    def __init__(self, broken):
        drop = [(2e-3, 100e6, broken + 40), (2.1e-3, 60e6, broken + 90)]
        self.rows = iter([(strain, load, broken) for strain, load in WAVE_TOE] + drop)

    def sample(self, model):
        return next(self.rows)

    @staticmethod
    def watched(row):
        return row[1], row[0], row[2]

    @staticmethod
    def status(row, watch):
        return ""


def test_the_driver_counts_the_breaks_of_the_loading_only():
    p = params.resolve([("test.progress_every", 0)])
    before = BREAKS_BEFORE_LOADING
    rows = run_loading(ScriptedModel(before), ScriptedLoading(before), p)
    # the whole toe, the peak and the drop below 0.7 of it; the old rule (every break
    # counted) stopped at the third sample
    assert len(rows) == len(WAVE_TOE) + 2
