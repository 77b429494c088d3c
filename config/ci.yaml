# Overrides of config/config.yaml for the CI profile (profiles/ci): the same DAG, tiny.
# Merged over config/config.yaml, key by key.
campaign: ci

# resolution 7: ~540 particles, a genesis takes ~5 s; twice the default loading rate
# and a shorter relaxation halve the steps of a UCS test (the CI checks the DAG, not
# the physics; the quasi-static rate is the default campaign's)
specimen:
  resolution: 7.0
  # the earlier genesis: the gap benchmark's signatures and spent seeds (docs/gap.md) were
  # all measured on its specimens
  even_cloud: false
  balanced_servo: false
  match_ends: false
test:
  strain_per_transit: 1.32e-4
  relax_steps: 1000
  # a sample every 10 steps (default 40): at this rate and resolution the default gave
  # 47 samples up to the peak, too few for the tangent-profile, rounding and post-peak
  # features, which the gap diagnosis then had to leave out (sampling is output only)
  sample_every: 10
  # the platens start from rest and reach the loading speed over 3 P-wave transits
  # (bpmpipe.lab.ramp): at full speed from the first step a curve starts with an impact
  # kink, 3 % of the peak on 2e-5 of strain, which no real specimen has and on which
  # the importer seats a raw record 2.6 rows early (0.8 with the ramp; UCS within the
  # seed scatter, E within 0.2 %, 3 % more steps: measured on seeds 1-3, docs/lab-data.md)
  ramp_transits: 3.0

# 16 factorial + 10 axial + 3 centre = 29 runs (centre c01 on the common seed 1, c02 and
# c03 on seeds 2 and 3: 2 degrees of freedom of seed-to-seed scatter)
design:
  center_points: 3

# At most 3 validation seeds of the pick (the power the equivalence test would need at
# this size, ~45 UCS seeds with 3 packings' worth of seed variance, is not the CI's
# point) and one seed per extreme of the family: 5 validation runs.
validation:
  max_replicates: 3
  extreme_replicates: 1

# At resolution 7, this loading rate and the default campaign's installation gap, UCS ~
# 0.86 sigma_c and E ~ 0.62 E_bar (measured: sigma_c = c = 400 MPa, E_bar = 160 GPa
# give 345 MPa and 99 GPa on seeds 1-2), so the ranges that put the Lac du Bonnet
# targets near the centre differ from the default campaign's.
factors:
  bond.tensile_strength: {low: 1.2e+8, high: 3.5e+8}
  bond.cohesion: {low: 1.2e+8, high: 3.5e+8}
  bond.effective_modulus: {low: 7.0e+10, high: 1.5e+11}

# The effect library's signatures of this tiny campaign with the Brazilian test too (it
# separates platen friction from loading rate), so that the gap benchmark can run on it
# in well under an hour: `make signatures gap-benchmark PROFILE=profiles/ci`
# (docs/gap.md).  The benchmark keeps the default sizes (30 effect cases of which 10
# pairs, 10 controls, 4 out-of-library cases).  Seed 0 was the development run that
# showed the interlocking signature needed more levels, seed 1 the blind run after that,
# which showed the curve features missing (sample_every above); seed 2 the blind run
# after that (docs/gap.md).
signatures:
  # the 10 MPa triaxial test too, as the default campaign's: confined features for the
  # attribution and the held-out shrink (a triaxial run at this size costs about 1.6
  # UCS runs; benchmark seed 13 is the first with it, docs/gap.md)
  tests: ucs,bts,triaxial:1.0e+7
  # the resolution artefact coarsens the specimen to resolution / (1 + eta); at 7 the
  # smallest allowed resolution, 6, is eta = 1/6
  levels:
    resolution: [0.08, 0.16]
    # four levels where the change is far from linear in eta (the interlocking effect's
    # Poisson ratio rises to eta 0.5 and falls back by 1; measured at 0.5 and 1 only,
    # linear interpolation misread every interlocking case of the first benchmark)
    interlocking: [0.25, 0.5, 0.75, 1.0]
    heterogeneity: [0.25, 0.5, 0.75, 1.0]
gap_benchmark:
  seed: 2
