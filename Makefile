# bpmpipe — the two commands a user needs are `make run` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# numba compiles once into this cache; every later process (and every MPI rank) reuses it.
export NUMBA_CACHE_DIR ?= $(CURDIR)/.numba_cache
# one BLAS thread per process: runs and ranks are the parallelism (threads only contend)
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: setup browser run run-ci run-ucs signatures gap gap-benchmark figures test test-slow test-slurm lint bench bench-lammps clean

setup: $(STAMP) browser

# Chromium for the browser test of the report (tests/campaign/test_report_browser.py):
# installed with apt when missing and root; otherwise a note, and that test fails saying so
browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 \
	  || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 \
	       && apt-get update && apt-get install -y chromium; } \
	  || echo "NOTE: no Chromium and no root to install it: the browser test of the report" \
	          "will fail; install Debian's chromium (apt-get install chromium) or set" \
	          "BPMPIPE_CHROMIUM to a Chromium binary"

$(STAMP): pyproject.toml
	test -d $(VENV) || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,mpi]'
	touch $(STAMP)

# Snakemake under the campaign lock (docs/campaign.md): a second campaign started in this
# folder is refused; after a kill the same command resumes, with no `snakemake --unlock`
CAMPAIGN_RUN := $(BIN)/python -m bpmpipe.campaign run

# the default calibration campaign (profiles/default): results/lac_du_bonnet/report.html;
# CONFIG=config/my_rock.yaml runs another rock's (written by `bpmpipe init --lab ...`)
CONFIG ?=
run: setup
	$(CAMPAIGN_RUN) $(if $(CONFIG),--configfile $(CONFIG))

# PROFILE=profiles/ci runs the next three targets on the tiny CI campaign instead
PROFILE ?=
CAMPAIGN_OPTIONS = $(if $(PROFILE),--workflow-profile $(PROFILE)) $(if $(CONFIG),--configfile $(CONFIG))

# every effect's signature of the campaign (docs/signatures.md), resumable
signatures: setup
	$(CAMPAIGN_RUN) signatures $(CAMPAIGN_OPTIONS)

# the gap diagnosis of the campaign on the lab data its config names (`lab:`; docs/gap.md)
gap: setup
	$(CAMPAIGN_RUN) gap $(CAMPAIGN_OPTIONS)

# the gap diagnosis scored blind on cases drawn from gap_benchmark.seed (docs/gap.md),
# resumable: <campaign>/gap_benchmark/seed_<S>/benchmark.json and confusion.png
gap-benchmark: setup
	$(CAMPAIGN_RUN) gap_benchmark $(CAMPAIGN_OPTIONS)

# the tiny campaign of the CI profile, the whole DAG in a few minutes
run-ci: setup
	$(CAMPAIGN_RUN) --workflow-profile profiles/ci

# one default virtual UCS test, with its plot
run-ucs: setup
	$(BIN)/bpmpipe ucs --out results/default_ucs/run.nc --plot results/default_ucs/curve.png --json

# the README's default UCS figures: docs/figures/default_ucs.json, docs/img/default_ucs.png,
# and the table row (printed)
figures: setup
	$(BIN)/python -m bpmpipe.figures

# one pytest worker per core (pytest-xdist); a module's tests stay on one worker, so its
# module fixtures (specimens, campaigns) are made once.  TEST_WORKERS=0 runs them in one
# process.  Modules go out in collection order, the longest first (tests/conftest.py:
# FIRST).  The 25 slowest tests and set-ups are listed at the end
TEST_WORKERS ?= auto
test: setup
	$(BIN)/python -m pytest -m "not slow and not slurm" -n $(TEST_WORKERS) --dist loadscope \
	  --no-loadscope-reorder --durations=25

test-slow: setup
	$(BIN)/python -m pytest -m slow

# the ci campaign through profiles/slurm (2-rank MPI jobs) against a running SLURM, vs the
# local ci campaign (docs/slurm.md); fails if no SLURM is up.  On one machine, as root:
#   bash ci/slurm-up.sh && make test-slurm; bash ci/slurm-down.sh
test-slurm: setup
	BPMPIPE_REQUIRE_SLURM=1 $(BIN)/python -m pytest -m slurm -s tests/slurm

lint: setup
	$(BIN)/ruff check src tests

# the seeded benchmark packing is made once (results/bench/packing_10k.txt), then timed
bench: setup
	$(BIN)/bpmpipe bench --steps 2000 --json

# the same benchmark in LAMMPS's BPM package, timed alternately with bpmpipe's in one run
# (the optional extra `bench`: the PyPI lammps build)
bench-lammps: setup
	$(BIN)/python -m pip install --quiet -e '.[bench]'
	$(BIN)/python -m bpmpipe.bench_lammps --steps 2000 --repeats 3 --json

clean:
	rm -rf $(VENV) .numba_cache .pytest_cache
