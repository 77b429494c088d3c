# =====================================================================================
# bpmpipe calibration campaign: the default campaign, and the user manual of its config.
#
# What a campaign does (see docs/design.md §7-§10):
#   1. builds a central composite design (CCD) over the `factors` below,
#   2. packs one specimen per seed and runs one virtual UCS test per design point,
#   3. fits quadratic response surfaces for UCS, Young's modulus and Poisson's ratio,
#   4. finds the factor settings whose predicted UCS and E hit the lab `targets`,
#   5. validates them by fresh UCS tests on new specimens, and writes a report.
#
# Run it:            make run          (= .venv/bin/python -m bpmpipe.campaign run)
# Small CI version:  make run-ci       (the same with --workflow-profile profiles/ci)
# Progress:          .venv/bin/bpmpipe status results/<campaign>
#                    .venv/bin/bpmpipe runs   results/<campaign>
# Resume after Ctrl-C, a kill (even SIGKILL) or a failed run: run the same command
# again; finished runs are kept, only unfinished ones are redone.  A second campaign
# started in this folder while one runs is refused (docs/campaign.md).
#
# Units are SI (Pa, m, kg/m^3, s) except angles, in degrees.
#
# YAML pitfall: YAML 1.1 (what Python's yaml reads) takes 2e8 or 2.0e8 as TEXT.  Write
# numbers with a point in the mantissa and a sign in the exponent: 2.0e+8.
#
# Every key is checked against workflow/schemas/config.schema.yaml before any job runs;
# a misspelt or unknown key is an error.  Keys left out take the defaults shown here.
# To change a few keys for one campaign, put them in a second file and pass it with
# `--configfile my.yaml` (it is merged over this one; see config/ci.yaml).  A factor set
# to null there is taken out of this file's factors (config/flat_joint.yaml, the
# flat-joint campaign).
# =====================================================================================

# Name of the campaign: every output goes to results/<campaign>/.
campaign: lac_du_bonnet

# -------------------------------------------------------------------------------------
# Lab data, split in two (one split, shared with the gap diagnosis; optimum.json records
# it): `targets` are what the calibration fits; `diagnostic` is every other feature the
# lab data hold, compared with the calibrated model by the gap diagnosis only.
# Lac du Bonnet granite (Martin 1993, as cited by Potyondy & Cundall 2004;
# config/lab/lac_du_bonnet.yaml): UCS 200 +/- 22 MPa, E 69 +/- 5.8 GPa, nu 0.26 +/- 0.04,
# BTS 9.3 +/- 1.3 MPa, sigma_ci ~ 0.4 UCS.
# `ucs` and `young` are required (> 0); `poisson` may be a third target (a parallel-
# bond model often cannot reach a lab Poisson's ratio, so it is diagnostic here).
# `bts` and `sigma1` (the triaxial peak at test.confining_stress) may be targets when
# design.tests runs the Brazilian / triaxial test at every design point (below);
# `ci_ratio` (sigma_ci / UCS, read off every UCS curve) may be a target (then set
# diagnostic.ci_ratio to null); friction_angle no campaign test measures: diagnostic.
# -------------------------------------------------------------------------------------
targets:
  ucs: 2.0e+8          # Pa
  young: 6.9e+10       # Pa
  # poisson: 0.26      # 1

# Lab standard deviation of each target: the pick minimises the residuals scaled by it
# (sum of ((predicted - target) / sd)^2), and a target missed by more than its sd is a
# conflict, reported with every target's residual.  Without it: relative errors.
target_sd:
  ucs: 2.2e+7          # Pa
  young: 5.8e+9        # Pa

# Not fitted: compared by the gap diagnosis (SI units; ci_ratio = sigma_ci / UCS).
diagnostic:
  poisson: 0.26
  bts: 9.3e+6
  ci_ratio: 0.4

# Weight of each target's squared scaled residual in the objective (default 1 each).
# Weights only matter when the targets cannot all be hit at once.
weights: {}

# -------------------------------------------------------------------------------------
# Design factors: the parallel-bond micro-parameters calibrated (the five of the seed
# method, Chehrehgani et al., Particuology), each with its range in natural units.
# Any numeric parameter of bpmpipe (see `bpmpipe ucs --help`) can be a factor; at least
# two, at least five for a half fraction.  A factor may not also be set in the physics
# sections below.
#
# With `design.levels: axial` (the default) low and high are the extreme axial points
# (-alpha, +alpha): every run stays inside these ranges, and the factorial runs sit at
# coded -1/+1, i.e. at centre -/+ (high - low) / (2 alpha).  With `levels: factorial`
# low/high are the -1/+1 levels and the axial runs go beyond them by alpha.
#
# The optimiser searches the factorial cube (coded -1..+1, `optimize.search`), so the
# targets should lie well inside the ranges.  Measured with this DEM at resolution 13.5
# and the installation gap below (seed 1), on the earlier genesis: sigma_c = c = 175
# MPa, E_bar = 90 GPa give UCS 208 MPa, E 68.7 GPa; sigma_c = c = 275 MPa, E_bar = 120
# GPa give UCS 321 +/- 10 MPa, E 91 GPa (8 seeds).  So UCS ~ 1.17 sigma_c and E ~ 0.76
# E_bar, and the Lac du Bonnet targets sat near the centre of ranges of 100-250 MPa and
# 60-120 GPa.  With the first version of the genesis switches that centre gave UCS
# 246.7 MPa, E 71.5 GPa (6 seeds): UCS ~ 1.41 sigma_c, E ~ 0.79 E_bar, and the pick's
# sigma_c sat at the factorial cube's lower edge.  So the ranges below are centred on
# the targets by that scaling, with the same relative widths, as `bpmpipe init` centres
# them; with the three switches of `specimen:` their centre gives UCS 194.8 MPa, E 68.8
# GPa (6 seeds) and the pick lies near it (docs/specimens.md).
# -------------------------------------------------------------------------------------
factors:
  bond.tensile_strength: {low: 8.0e+7, high: 2.0e+8}     # Pa, sigma_c
  bond.cohesion: {low: 8.0e+7, high: 2.0e+8}             # Pa, c
  bond.effective_modulus: {low: 5.8e+10, high: 1.16e+11} # Pa, E_bar
  bond.friction_angle: {low: 0.0, high: 60.0}            # deg, phi_bar
  bond.stiffness_ratio: {low: 1.5, high: 3.5}            # 1, kappa_bar

# -------------------------------------------------------------------------------------
# The central composite design.
# -------------------------------------------------------------------------------------
design:
  # Factorial core: `full` 2^k, or `half` 2^(k-1) with the last factor the product of
  # the others (E = ABCD for five factors: resolution V, enough for a quadratic model).
  # Five factors: half = 16 + 10 axial + centre runs; full = 32 + 10 + centre.
  fraction: half
  # Axial distance: `rotatable` (alpha = F^(1/4) = 2 for F = 16), `orthogonal`, or
  # `face-centred` (alpha = 1, three levels per factor).
  alpha: rotatable
  # Meaning of factors' low/high: `axial` (the +/-alpha extremes) or `factorial` (+/-1).
  levels: axial
  # Centre points: the first `blocks` sit one on each block packing (so each packing's
  # offset is measured at the centre, not aliased with the square terms), the others
  # each on a fresh seed: together they measure the seed-to-seed scatter.  6 recommended.
  center_points: 6
  # Packing seed of the factorial core (common random numbers within a packing).
  base_seed: 1
  # Packings carrying the factorial and axial runs: 1 = all on base_seed; B >= 2 = the
  # axial pairs on base_seed + 1 .. base_seed + B - 1 (each pair on one packing).  The
  # surfaces are fitted with the packing as a random effect whatever B.  1 is the
  # default: in 4000 simulated campaigns per case with the measured scatter
  # (tests/rsm/measure_blocks.py) 1, 2 and 3 blocks all cover 0.95-0.97, and the median
  # fresh-seed half-width of E is 2.81 GPa with 1 block against 3.60 with 2 (UCS: 17.8
  # against 16.5 MPa); docs/campaign.md.  Same run count either way.
  blocks: 1
  centre_replicate_seeds: true
  # The virtual tests of every design run and validation seed: ucs always; bts adds a
  # Brazilian test on a disc of the run's seed, triaxial a triaxial test at
  # test.confining_stress on its cylinder.  Each is then fitted (bts, sigma1), predicted
  # at the pick, validated, and can be a target (docs/campaign.md).
  tests: [ucs]

# -------------------------------------------------------------------------------------
# Response surfaces: full quadratic OLS in coded factors, then backward elimination of
# terms with p > p_to_remove (respecting hierarchy).  Transform per response: none, log
# or boxcox (lambda by profile likelihood).
# -------------------------------------------------------------------------------------
fit:
  transform: {ucs: none, young: none, poisson: none}
  eliminate: true
  p_to_remove: 0.05

# -------------------------------------------------------------------------------------
# Calibration: weighted least squares on the residuals scaled by target_sd, multi-start
# L-BFGS-B, never outside the search box (no extrapolation).  optimum.json gives each
# factor's feasible range over the solution set and marks those the targets leave free
# ("not identified by these targets"), and the family's two extremes.
# -------------------------------------------------------------------------------------
optimize:
  # With 5 factors and 2 targets the solutions form a family; this rule picks one:
  #   closest-to-centre  least coded distance from the design centre (default),
  #   min-<factor>       the least value of that factor, e.g. min-bond.cohesion,
  #   max-<factor>       the greatest value of that factor.
  rule: closest-to-centre
  # Search box: `factorial` (coded -1..+1, where the fit is supported by the design) or
  # `axial` (-alpha..+alpha; its corners are far from every run).
  search: factorial
  # A target counts as hit when the predicted relative error is below this.
  tolerance: 0.001
  starts: 32           # optimiser starts: the centre plus a Latin hypercube
  seed: 0              # seed of the Latin hypercube
  level: 0.95          # coverage of the prediction intervals

# -------------------------------------------------------------------------------------
# Validation: fresh UCS tests at the calibrated parameters, on new packing seeds, and
# an equivalence test (TOST) of their mean against each target.
# -------------------------------------------------------------------------------------
validation:
  # Fresh seeds of the pick: a number, or `power`: the fewest whose TOST shows
  # equivalence with probability `power` when the model is on target, from the fitted
  # fresh-seed sd (seed-to-seed + within-seed); at most max_replicates (seeds reserved).
  # With the scatter issue #13 measured (UCS 6.5 MPa, E 1.08 GPa) that is 5 seeds for
  # UCS within 5 % and 3 for E within 3 %.
  replicates: power
  max_replicates: 8
  power: 0.8
  alpha: 0.05          # level of each one-sided test (the TOST has size alpha)
  # Validate the two extremes of the solution family (the ends of the least identified
  # factor's range) beside the pick, on its first seeds: shows how much the factors the
  # targets leave free change what was not targeted.
  extremes: true
  extreme_replicates: 2
  first_seed: null     # null = one above the largest design seed
  # Equivalence margin: |mean of the replicates / target - 1| below this, per response.
  tolerance: {ucs: 0.05, young: 0.03, poisson: 0.15}

# -------------------------------------------------------------------------------------
# The sim-to-real gap (docs/gap.md), after `make signatures`:
#   make gap            the calibrated model diagnosed on the lab data set `lab` names
#   make gap-benchmark  the diagnosis scored blind on cases drawn from gap_benchmark.seed
# -------------------------------------------------------------------------------------
lab: config/lab/lac_du_bonnet.yaml
# Every effect's signature (docs/signatures.md), each level re-tuned to the targets.
# All three tests: the Brazilian and the 10 MPa triaxial test separate effects that
# the UCS test alone cannot (platen friction from the loading rate, for one).
signatures:
  tests: ucs,bts,triaxial:1.0e+7
  seeds: 5             # paired seeds: the design's first five, whose specimens exist
  levels: {}           # effect -> levels; not named: half its largest and its largest
gap_benchmark:
  seed: 0
  effect_cases: 30     # single effects and pairs of the library's physical effects
  pairs: 10            # of the effect cases
  controls: 10         # no effect: the right verdict is `none`
  out_of_library: 4    # a mechanism only synth-lab has: the right verdict is `unexplained`
  replicates: 3        # lab specimens per test of each case
  seeds: 5             # fresh packings of the diagnosing model
  own_resolution: false  # true: data at the campaign's resolution (default its / 1.1)

# -------------------------------------------------------------------------------------
# How each virtual test runs.  ranks > 1 runs each test under `mpi_launcher -n ranks`
# (also inside a SLURM allocation).  Locally each test holds `ranks` cores (threads), so
# at most cores // ranks tests run at once: never more ranks than cores; ranks above
# the cores Snakemake may use is an error.
# -------------------------------------------------------------------------------------
run:
  ranks: 1
  mpi_launcher: mpiexec

# =====================================================================================
# Physics of every virtual test (bpmpipe.params; `bpmpipe ucs --help` lists every key
# with its unit and allowed range).  Keys left out take bpmpipe's defaults.
# =====================================================================================
bond:                          # linear parallel bond (the factors above are set per run)
  radius_multiplier: 1.0       # lambda_bar, bond radius / smaller ball radius
  moment_factor: 1.0           # beta_bar

contact:                       # linear contact model
  effective_modulus: null      # E*, Pa; null = bond.effective_modulus of the run
  stiffness_ratio: null        # kappa*; null = bond.stiffness_ratio of the run
  friction: 0.5                # mu

material:
  density: 2650.0              # kg/m^3
  damping: 0.7                 # local damping coefficient

specimen:                      # genesis: one packing per seed, shared by all design points
  shape: cylinder
  diameter: 0.05               # m; height = 2 diameters
  resolution: 13.5             # particles across the diameter (cost grows as its cube)
  radius_ratio: 1.66           # R_max / R_min
  locked_in_stress: 1.0e+6     # Pa
  # Bonds where gap <= ratio * mean radius.  bpmpipe's default, 0, bonds touching balls
  # only: then ~8 % of the balls (the rattlers of the frictionless packing) get no bond
  # and are dropped, a seed-dependent density of holes that made the centre runs'
  # UCS scatter by 4-6 % (sd) and one fresh seed 13 % weak.  0.05 bonds the rattlers to
  # their near neighbours (< 0.3 % dropped, coordination 6.0 instead of 4.7, as PFC
  # models of granite have) and the UCS scatter falls to 3 %.
  install_gap_ratio: 0.05
  # Ends like the interior (docs/specimens.md; bpmpipe's defaults are off, so single runs
  # and the golden values keep the earlier genesis).  Without them 85 % of a default UCS
  # test's pre-peak breaks lie in the two end quarters: the layer grown against each cap
  # has 20 % fewer bonds per ball, and the packing was bonded after a settle in which it
  # flows once the servo stops (its stress falling, its overlaps graded along the axis).
  even_cloud: true             # every height band of the initial cloud gets its share
  balanced_servo: true         # shrink no faster than grown; caps and 10 height bands even
                               # for 25 checks at the target; bonded at the servo's stop
  match_ends: true             # each end layer bonded to the interior's coordination

test:                          # the virtual UCS test
  strain_per_transit: 6.6e-5   # loading rate: strain while a P-wave crosses the specimen
                               # (quasi-static: halving it moves UCS 0.3 %, E 0.03 %)
  strain_per_step: null        # expert override: strain per time step
  timestep_safety: 0.8         # time step = safety * the packing's stability limit
  stop_fraction: 0.7           # stop when post-peak stress < fraction * peak
  max_strain: 0.05             # stop at this axial strain whatever happens
  platen_friction: 0.0
  relax_steps: 2000            # relaxation after the vessel is removed
  sample_every: 40             # curve sampling interval, steps
  progress_every: 5000         # status line interval, steps (0 = quiet)
