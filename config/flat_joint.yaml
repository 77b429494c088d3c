# Overrides of config/config.yaml for the flat-joint calibration of Lac du Bonnet
# granite (issue #15, docs/flat-joint.md): the same targets, design, fit, optimiser and
# validation, with flat joints on every bonded pair and the flat joint's own factors.
#   .venv/bin/python -m bpmpipe.campaign run --configfile config/flat_joint.yaml
# Merged over config/config.yaml key by key (as config/ci.yaml is); outputs go to
# results/lac_du_bonnet_fj/, beside the parallel-bond campaign's results/lac_du_bonnet/,
# so the two models' fits can be compared.
campaign: lac_du_bonnet_fj

# Flat joints on every bonded pair (bond.fj_fraction 1, the default), 1 x 4 elements,
# residual friction 0.6; the interface radius is the parallel bond's (lambda 1).  The
# parallel-bond strengths and friction angle then act nowhere, so they are no factors.
bond:
  model: flat_joint

# The flat joint's ratio gains need bonds across gaps of up to 0.6 mean radii (the
# installation gap sweep of docs/flat-joint.md: UCS/BTS 4.9 at gap 0, 9.6 at 0.6, 6.0 at
# 1.0 on resolution 8); the default campaign's 0.05 only bonds its rattlers.
specimen:
  install_gap_ratio: 0.6

# Five factors, as the parallel-bond campaign has: the flat joint's element tensile
# strength, cohesion and friction angle, and the deformability it shares with the
# parallel bond (E_bar, kappa_bar).  null takes a factor of config/config.yaml out
# (the mappings are merged key by key).  Ranges from the measurements of
# docs/flat-joint.md at resolution 13.5 and gap 0.6 (seed 1): sigma_c 7 MPa, c 106 MPa,
# phi 40 deg, E_bar 90.7 GPa give UCS 204 MPa, E 66.2 GPa; sigma_c 10, c 150 give
# 282 MPa, 66.9 GPa.  So UCS ~ 1.9 c (sigma_c from 2 to 15 MPa moved it by 10 % at
# resolution 8) and E ~ 0.73 E_bar.  Measured for this file: the centre of these ranges
# (sigma_c 7 MPa, c 110 MPa, phi 35 deg, E_bar 95 GPa, kappa_bar 2.5) gives UCS 207 /
# 201 MPa, E 69.9 / 69.8 GPa (seeds 1 / 2); c at its axial extreme, 160 MPa, gives
# 276 MPa, E 70.4 GPa (seed 1): about 1.4 MPa of UCS per MPa of c.  The factorial cube
# the optimiser searches spans c 85-135 MPa (UCS ~ 170-240 MPa) and E_bar 80-110 GPa
# (E ~ 58-80 GPa): the Lac du Bonnet targets lie near its centre.
factors:
  bond.tensile_strength: null
  bond.cohesion: null
  bond.friction_angle: null
  bond.effective_modulus: {low: 6.5e+10, high: 1.25e+11}  # Pa, E_bar
  bond.stiffness_ratio: {low: 1.5, high: 3.5}             # 1, kappa_bar
  bond.fj_tensile_strength: {low: 2.0e+6, high: 1.2e+7}   # Pa, element sigma_c
  bond.fj_cohesion: {low: 6.0e+7, high: 1.6e+8}           # Pa, element c
  bond.fj_friction_angle: {low: 10.0, high: 60.0}         # deg, element phi
