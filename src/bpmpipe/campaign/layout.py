"""Where every file of a campaign lives, relative to its results folder.

The Snakefile, the campaign commands, ``bpmpipe runs`` and the report all take paths
from :class:`CampaignLayout`, so a file is named in one place only::

    results/<campaign>/
        config/physics.yaml        physics sections of every virtual test (factors excluded)
        config/specimen.yaml       specimen and material sections (what genesis reads)
        config/campaign.yaml       the whole validated configuration (the record)
        design.csv                 the CCD: run id, point type, coded and natural values, seed
        warmup.json                numba cache warm-up (`bpmpipe warmup`, before the fan-out)
        specimens/seed_<s>.nc      one packing per seed (the cylinder: UCS and triaxial tests)
        specimens/disc_<s>.nc      one Brazilian disc per seed (campaigns with a BTS test)
        runs/<run id>.nc           one virtual UCS test per design point
        runs/<test>/<run id>.nc    the design point's other tests of design.tests (bts,
                                   triaxial; <run id>.failed.json as for the UCS runs)
        runs/<run id>.failed.json  why the last attempt of a run failed (retried on rerun)
        campaign.nc                all design runs in one dataset (dimension ``run``)
        fit/                       ANOVA, coefficient, statistics, diagnostics tables; plots
        models/<response>.json     fitted response surfaces
        sensitivity/               Pareto, effect and contour plots; factor importance
        optimum.json, family.csv   the calibrated parameters and the family of solutions
        validation/s<seed>.nc      validation runs at the optimum, on fresh seeds
        validation/<test>/s<seed>.nc  the other tests of the validation seeds
        validation/extreme_<end>_s<seed>.nc  runs at the family's two extremes (low, high)
        validation.json            observed vs predicted at the optimum
        report.html                the self-contained report
        logs/                      one log per job

Snakemake's own state (``.snakemake/``, beside the Snakefile) also holds the record of
the campaign launcher, ``.snakemake/bpmpipe-campaign.lock`` (see
:mod:`bpmpipe.campaign.launch`).
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: the virtual tests a campaign can run at each design point (``design.tests``), each
#: with the responses it gives (name -> run-file variable); the UCS test is always run
TEST_RESPONSES = {
    "ucs": {"ucs": "ucs_pa", "young": "young_pa", "poisson": "poisson"},
    "bts": {"bts": "bts_pa"},
    "triaxial": {"sigma1": "sigma1_peak_pa"},
}

#: the test every campaign runs: its run files, specimens and dataset variables keep the
#: names they had before a campaign could run other tests
BASE_TEST = "ucs"

#: the tests a campaign may run besides the UCS test
OTHER_TESTS = tuple(test for test in TEST_RESPONSES if test != BASE_TEST)

#: the specimen shape of each test (a triaxial test loads the seed's UCS cylinder)
TEST_SHAPES = {"ucs": "cylinder", "bts": "disc", "triaxial": "cylinder"}

#: responses derived from a test's run-file variables, fitted only when they are targets
#: (so a campaign without them keeps its fits): name -> (test, numerator, denominator);
#: ``ci_ratio`` is sigma_ci / UCS, sigma_ci by the lateral strain response
#: (:mod:`bpmpipe.lab.features`, the same reading as the lab curves')
DERIVED_RESPONSES = {"ci_ratio": ("ucs", "sigma_ci_pa", "ucs_pa")}

#: every response a campaign can fit, by name, with the run-file variable holding each
#: (a derived response's is its name: the fit and validate compute it from its parts)
RESPONSES = {**{name: variable for responses in TEST_RESPONSES.values()
                for name, variable in responses.items()},
             **{name: name for name in DERIVED_RESPONSES}}

#: the test that measures each response
TEST_OF = {**{name: test for test, responses in TEST_RESPONSES.items() for name in responses},
           **{name: derived[0] for name, derived in DERIVED_RESPONSES.items()}}


def campaign_responses(tests, targets=()):
    """The responses a campaign running ``tests`` at every design point fits, in the
    order of :data:`RESPONSES` (name -> run-file variable): every response of its tests,
    and a derived one (:data:`DERIVED_RESPONSES`) when it is one of ``targets``."""
    return {name: variable for name, variable in RESPONSES.items() if TEST_OF[name] in tests
            and (name not in DERIVED_RESPONSES or name in targets)}


def derived_value(response, values):
    """A derived response from a mapping of its test's variables (floats or arrays):
    NaN where a part is missing or not finite, or the denominator is 0."""
    _test, numerator, denominator = DERIVED_RESPONSES[response]
    top = np.asarray(values.get(numerator, np.nan), dtype=float)
    bottom = np.asarray(values.get(denominator, np.nan), dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = top / bottom
    return np.where(np.isfinite(ratio), ratio, np.nan)


def response_variable(response):
    """Name in the campaign dataset of a fitted response (``ucs_pa``, ``bts_pa``,
    ``triaxial_sigma1_peak_pa``); for a derived one, the ratio of its variables
    (``sigma_ci_pa / ucs_pa``), which the dataset holds and the fit divides."""
    if response in DERIVED_RESPONSES:
        test, numerator, denominator = DERIVED_RESPONSES[response]
        return f"{dataset_variable(test, numerator)} / {dataset_variable(test, denominator)}"
    return dataset_variable(TEST_OF[response], RESPONSES[response])


def dataset_variable(test, name):
    """Name in the campaign dataset of run-file variable ``name`` of a ``test`` run.

    The base test's variables keep their names; another test's are prefixed with the
    test's name unless they already carry it (``bts_pa``, but ``bts_steps``,
    ``bts_status``), so the two tests' ``steps`` or ``status`` never collide.
    """
    if test == BASE_TEST or name.startswith(f"{test}_"):
        return name
    return f"{test}_{name}"

#: the physics sections of a configuration (read by ``bpmpipe genesis`` and ``bpmpipe ucs``)
PHYSICS_SECTIONS = ("bond", "contact", "material", "specimen", "test", "effect")
#: the section of the effect library's settings (bpmpipe.effects, docs/effects.md)
EFFECT_SECTION = "effect"

#: the sections a specimen genesis depends on
SPECIMEN_SECTIONS = ("specimen", "material")

#: the figures of the fit stage, per response, by file-name suffix
FIT_FIGURES = ("predicted_vs_actual", "residuals")

#: the figures of the sensitivity stage, per response, by file-name suffix
SENSITIVITY_FIGURES = ("pareto", "main_effects", "interactions", "contour")

#: the CSV tables of the fit stage, per response, by file-name suffix
FIT_TABLES = ("anova", "coefficients", "statistics", "diagnostics")


def failure_record(run_path):
    """Record of a run whose last attempt did not finish: ``<run>.failed.json`` beside it."""
    return str(Path(run_path).with_suffix(".failed.json"))


@dataclass(frozen=True)
class CampaignLayout:
    """Paths of one campaign's files.

    Parameters
    ----------
    root : str or Path
        The campaign's results folder, ``results/<campaign>``.

    Notes
    -----
    Methods that take an identifier return a ``str`` so that Snakemake wildcards can be
    passed through them: ``layout.run("{run_id}")`` is the output pattern of the
    simulate rule.
    """

    root: Path

    def __post_init__(self):
        object.__setattr__(self, "root", Path(self.root))

    def _path(self, *parts):
        return str(self.root.joinpath(*parts))

    @classmethod
    def containing(cls, path, attribute):
        """The layout in which ``path`` is the file named by property ``attribute``.

        A stage command given one of its outputs, e.g. ``fit/summary.json``, finds the
        campaign folder of the outputs named beside it this way.

        Raises
        ------
        InputError
            If ``path`` does not end the way that file's name does.
        """
        from bpmpipe.errors import InputError

        relative = Path(getattr(cls("."), attribute)).parts
        path = Path(path)
        if len(path.parts) < len(relative) or path.parts[-len(relative):] != relative:
            raise InputError(attribute, str(path),
                             f"a path ending in {Path(*relative)} (the campaign layout)")
        return cls(path.parents[len(relative) - 1])

    @property
    def physics(self):
        """Physics sections of every virtual test."""
        return self._path("config", "physics.yaml")

    @property
    def specimen_config(self):
        """The sections specimen genesis reads."""
        return self._path("config", "specimen.yaml")

    @property
    def record(self):
        """The whole validated configuration."""
        return self._path("config", "campaign.yaml")

    @property
    def design(self):
        return self._path("design.csv")

    @property
    def warmup(self):
        return self._path("warmup.json")

    def specimen(self, seed, test=BASE_TEST):
        """The specimen of a seed for ``test`` (the cylinder for UCS and triaxial tests,
        a disc for BTS)."""
        if TEST_SHAPES[test] == "cylinder":
            return self._path("specimens", f"seed_{seed}.nc")
        return self._path("specimens", f"{TEST_SHAPES[test]}_{seed}.nc")

    @property
    def runs_dir(self):
        return self._path("runs")

    def run(self, run_id, test=BASE_TEST):
        """Run file of a design run's ``test``."""
        if test == BASE_TEST:
            return self._path("runs", f"{run_id}.nc")
        return self._path("runs", test, f"{run_id}.nc")

    def failure(self, run_id, test=BASE_TEST):
        """Failure record of the last attempt of a design run."""
        return failure_record(self.run(run_id, test))

    @property
    def dataset(self):
        return self._path("campaign.nc")

    @property
    def fit_dir(self):
        return self._path("fit")

    def fit_table(self, response, table):
        return self._path("fit", f"{response}_{table}.csv")

    def fit_figure(self, response, figure):
        return self._path("fit", f"{response}_{figure}.png")

    @property
    def fit_summary(self):
        return self._path("fit", "summary.json")

    @property
    def models_dir(self):
        return self._path("models")

    def model(self, response):
        return self._path("models", f"{response}.json")

    @property
    def sensitivity_dir(self):
        return self._path("sensitivity")

    def sensitivity_figure(self, response, figure):
        return self._path("sensitivity", f"{response}_{figure}.png")

    def effects_table(self, response):
        return self._path("sensitivity", f"{response}_effects.csv")

    @property
    def sensitivity_summary(self):
        return self._path("sensitivity", "summary.json")

    @property
    def optimum(self):
        return self._path("optimum.json")

    @property
    def family(self):
        return self._path("family.csv")

    @property
    def validation_dir(self):
        return self._path("validation")

    def validation_run(self, seed, test=BASE_TEST):
        """Run file of a validation seed's ``test`` at the pick."""
        if test == BASE_TEST:
            return self._path("validation", f"s{seed}.nc")
        return self._path("validation", test, f"s{seed}.nc")

    def extreme_run(self, end, seed):
        """Validation run of the family's extreme member ``end`` (low/high) on a seed."""
        return self._path("validation", f"extreme_{end}_s{seed}.nc")

    def validation_failure(self, seed, test=BASE_TEST):
        return failure_record(self.validation_run(seed, test))

    @property
    def validation(self):
        return self._path("validation.json")

    @property
    def report(self):
        return self._path("report.html")

    def log(self, *parts):
        """A job's log file: ``logs/<parts...>.log``."""
        *folders, name = parts
        return self._path("logs", *folders, f"{name}.log")
