# JSON schema (draft 2020-12) of a bpmpipe campaign configuration (config/config.yaml).
#
# Checked by bpmpipe.campaign.config.validate_config before any job runs, which also
# fills in the defaults given here and makes the checks a schema cannot express
# (factor names, low < high, design feasibility, seeds).  Every object rejects keys it
# does not list (additionalProperties: false), so a misspelt key is an error, not a
# silently ignored setting.  The physics sections list exactly the parameters of
# bpmpipe.params.SPECS (a test keeps the two in step).
$schema: "https://json-schema.org/draft/2020-12/schema"
title: bpmpipe calibration campaign
type: object
additionalProperties: false
required: [campaign, targets, factors]
properties:
  campaign:
    description: name of the campaign; its outputs go to results/<campaign>/
    type: string
    pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"

  targets:
    description: lab values the calibrated model must reproduce (SI units)
    type: object
    additionalProperties: false
    required: [ucs, young]
    properties:
      ucs: {type: number, exclusiveMinimum: 0, description: "uniaxial compressive strength [Pa]"}
      young: {type: number, exclusiveMinimum: 0, description: "Young's modulus [Pa]"}
      poisson: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.5,
                description: "Poisson's ratio (optional third target)"}
      bts: {type: number, exclusiveMinimum: 0,
            description: "Brazilian tensile strength [Pa] (needs a Brazilian test per design run)"}
      sigma1: {type: number, exclusiveMinimum: 0,
               description: "peak axial stress of the triaxial test at test.confining_stress [Pa] (needs triaxial in design.tests)"}
      friction_angle: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90,
                       description: "friction angle of the triaxial envelope [deg] (needs triaxial runs at several confining stresses)"}
      ci_ratio: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1,
                 description: "crack-initiation stress (lateral strain response) / UCS [1], read off every UCS test's curve"}

  target_sd:
    description: lab standard deviation of each target; residuals are scaled by it, and a miss by more than it is a conflict (default none - relative errors; null - none for that target)
    type: object
    additionalProperties: false
    default: {}
    properties:
      ucs: {type: [number, "null"], exclusiveMinimum: 0}
      young: {type: [number, "null"], exclusiveMinimum: 0}
      poisson: {type: [number, "null"], exclusiveMinimum: 0}
      bts: {type: [number, "null"], exclusiveMinimum: 0}
      sigma1: {type: [number, "null"], exclusiveMinimum: 0}
      friction_angle: {type: [number, "null"], exclusiveMinimum: 0}
      ci_ratio: {type: [number, "null"], exclusiveMinimum: 0}

  diagnostic:
    description: lab features the calibration does not fit (compared by the gap diagnosis only), SI units; null - not in the lab data
    type: object
    default: {}
    additionalProperties: {type: [number, "null"]}

  weights:
    description: weight of each target's squared scaled residual (matters only when not all can be hit)
    type: object
    additionalProperties: false
    default: {}
    properties:
      ucs: {type: number, exclusiveMinimum: 0}
      young: {type: number, exclusiveMinimum: 0}
      poisson: {type: number, exclusiveMinimum: 0}
      bts: {type: number, exclusiveMinimum: 0}
      sigma1: {type: number, exclusiveMinimum: 0}
      friction_angle: {type: number, exclusiveMinimum: 0}
      ci_ratio: {type: number, exclusiveMinimum: 0}

  factors:
    description: the design factors, by dotted parameter name, with their range in natural units; a factor set to null (in a file merged over another with --configfile) is taken out
    type: object
    minProperties: 2
    additionalProperties:
      type: object
      additionalProperties: false
      required: [low, high]
      properties:
        low: {type: number}
        high: {type: number}

  design:
    type: object
    additionalProperties: false
    default: {}
    properties:
      fraction: {enum: [full, half], default: half}
      alpha: {enum: [rotatable, orthogonal, face-centred, face-centered], default: rotatable}
      levels: {enum: [factorial, axial], default: axial}
      center_points: {type: integer, minimum: 0, default: 6}
      base_seed: {type: integer, minimum: 0, default: 1}
      blocks: {type: integer, minimum: 1, default: 1}
      centre_replicate_seeds: {type: boolean, default: true}
      tests:
        description: the virtual tests run at every design point and validation seed (ucs always; bts adds a Brazilian test on a disc of the same seed, triaxial a triaxial test at test.confining_stress on the seed's cylinder; each then is fitted and can be a target)
        type: array
        items: {enum: [ucs, bts, triaxial]}
        minItems: 1
        uniqueItems: true
        default: [ucs]

  fit:
    type: object
    additionalProperties: false
    default: {}
    properties:
      transform:
        type: object
        additionalProperties: false
        default: {}
        properties:
          ucs: {enum: [none, log, boxcox], default: none}
          young: {enum: [none, log, boxcox], default: none}
          poisson: {enum: [none, log, boxcox], default: none}
          # no default: a campaign without a Brazilian test keeps the fit arguments it had
          bts: {enum: [none, log, boxcox]}
          sigma1: {enum: [none, log, boxcox]}
          ci_ratio: {enum: [none, log, boxcox]}
      eliminate: {type: boolean, default: true}
      p_to_remove: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}

  optimize:
    type: object
    additionalProperties: false
    default: {}
    properties:
      rule: {type: string, default: closest-to-centre}
      search: {enum: [factorial, axial], default: factorial}
      tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.001}
      starts: {type: integer, minimum: 1, default: 32}
      seed: {type: integer, minimum: 0, default: 0}
      level: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.95}

  validation:
    type: object
    additionalProperties: false
    default: {}
    properties:
      replicates:
        description: validation seeds of the pick, or `power` (the fewest whose equivalence test has `power`, at most max_replicates)
        oneOf: [{type: integer, minimum: 1}, {const: power}]
        default: power
      max_replicates: {type: integer, minimum: 2, default: 8}
      power: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.8}
      alpha: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.5, default: 0.05}
      extremes: {type: boolean, default: true}
      extreme_replicates: {type: integer, minimum: 1, default: 2}
      first_seed: {type: [integer, "null"], minimum: 0, default: null}
      tolerance:
        type: object
        additionalProperties: false
        default: {}
        properties:
          ucs: {type: number, exclusiveMinimum: 0, default: 0.05}
          young: {type: number, exclusiveMinimum: 0, default: 0.03}
          poisson: {type: number, exclusiveMinimum: 0, default: 0.15}
          # defaults when design.tests has the test (bpmpipe.campaign.config)
          bts: {type: number, exclusiveMinimum: 0}
          sigma1: {type: number, exclusiveMinimum: 0}
          ci_ratio: {type: number, exclusiveMinimum: 0}

  convergence:
    # `snakemake convergence`: the pick at these resolutions on this many fresh seeds
    type: object
    additionalProperties: false
    default: {}
    properties:
      resolutions:
        type: array
        minItems: 2
        items: {type: number, minimum: 6}
        default: [10, 13.5, 17, 20]
      seeds: {type: integer, minimum: 2, default: 3}

  signatures:
    # `snakemake signatures`: every effect's signature of the calibrated model, re-tuned
    # to the targets on paired seeds (docs/signatures.md)
    type: object
    additionalProperties: false
    default: {}
    properties:
      effects:
        # effect names (`bpmpipe effect list`); empty: every effect of the library
        type: array
        items: {type: string}
        uniqueItems: true
        default: []
      levels:
        # effect name -> its levels eta > 0; an effect not named: half its largest and
        # its largest level
        type: object
        additionalProperties:
          type: array
          minItems: 1
          items: {type: number, exclusiveMinimum: 0}
        default: {}
      tests: {type: string, minLength: 1, default: ucs}
      seeds: {type: integer, minimum: 2, default: 5}
      first_seed: {type: [integer, "null"], minimum: 0, default: null}
      interactions:
        # pairs "a+b" of physical effects whose interaction is measured (one joint run
        # per seed and test, at the level of each nearest half its largest) and added
        # to their pair fits; empty: every pair is fitted as the sum of its singles
        type: array
        items: {type: string, pattern: "^[a-z_]+\\+[a-z_]+$"}
        uniqueItems: true
        default: []

  lab:
    # the rock's lab data set (docs/lab-data.md) that `snakemake gap` diagnoses the
    # calibrated model on (docs/gap.md); null: none
    type: [string, "null"]
    default: null

  gap_benchmark:
    # `snakemake gap_benchmark`: the gap diagnosis scored blind on pseudo-lab cases
    # drawn from `seed` (docs/gap.md); needs the signatures
    type: object
    additionalProperties: false
    default: {}
    properties:
      seed: {type: integer, minimum: 0, default: 0}
      effect_cases: {type: integer, minimum: 0, default: 30}
      pairs: {type: integer, minimum: 0, default: 10}
      controls: {type: integer, minimum: 0, default: 10}
      out_of_library: {type: integer, minimum: 0, default: 4}
      replicates: {type: integer, minimum: 1, default: 3}
      seeds: {type: integer, minimum: 2, default: 5}
      # data at the campaign's own resolution (default: the campaign's / 1.1)
      own_resolution: {type: boolean, default: false}

  run:
    type: object
    additionalProperties: false
    default: {}
    properties:
      ranks: {type: integer, minimum: 1, default: 1}
      mpi_launcher: {type: string, minLength: 1, default: mpiexec}

  # --- physics sections: the parameters of bpmpipe.params.SPECS (see `bpmpipe ucs --help`)
  bond:
    type: object
    additionalProperties: false
    default: {}
    properties:
      tensile_strength: {type: number, description: "parallel-bond tensile strength sigma_c [Pa]"}
      cohesion: {type: number, description: "parallel-bond cohesion c [Pa]"}
      effective_modulus: {type: number, description: "parallel-bond effective modulus E_bar [Pa]"}
      friction_angle: {type: number, description: "parallel-bond friction angle phi_bar [deg]"}
      stiffness_ratio: {type: number, description: "parallel-bond normal/shear stiffness ratio kappa_bar"}
      radius_multiplier: {type: number, description: "bond radius / smaller ball radius lambda_bar"}
      moment_factor: {type: number, description: "moment-contribution factor beta_bar"}
      model: {enum: [parallel, flat_joint], description: "contact of the bonded pairs (docs/flat-joint.md)"}
      fj_fraction: {type: number, description: "flat_joint: fraction of the bonded pairs flat-jointed"}
      fj_radial_elements: {type: integer, description: "flat_joint: element rings N_r"}
      fj_angular_elements: {type: integer, description: "flat_joint: element sectors N_alpha"}
      fj_tensile_strength: {type: number, description: "flat_joint: element tensile strength [Pa]"}
      fj_cohesion: {type: number, description: "flat_joint: element cohesion [Pa]"}
      fj_friction_angle: {type: number, description: "flat_joint: element friction angle [deg]"}
      fj_residual_friction: {type: number, description: "flat_joint: friction coefficient of a broken element"}
      fj_slit_fraction: {type: number, description: "flat_joint: fraction of the flat joints installed slit"}
  contact:
    type: object
    additionalProperties: false
    default: {}
    properties:
      effective_modulus: {type: [number, "null"], description: "contact effective modulus E*; null = bond.effective_modulus [Pa]"}
      stiffness_ratio: {type: [number, "null"], description: "contact stiffness ratio kappa*; null = bond.stiffness_ratio"}
      friction: {type: number, description: "ball-ball friction coefficient mu"}
  material:
    type: object
    additionalProperties: false
    default: {}
    properties:
      density: {type: number, description: "grain density [kg/m^3]"}
      damping: {type: number, description: "local damping coefficient alpha"}
  specimen:
    type: object
    additionalProperties: false
    default: {}
    properties:
      shape: {enum: [cylinder, disc], description: "specimen shape"}
      diameter: {type: number, description: "specimen diameter D [m]"}
      resolution: {type: number, description: "particles across the diameter, D / (2 R_mean)"}
      radius_ratio: {type: number, description: "R_max / R_min of the uniform radius distribution"}
      locked_in_stress: {type: number, description: "isotropic stress the packing is servoed to [Pa]"}
      install_gap_ratio: {type: number, description: "bonds installed where gap <= ratio * mean radius"}
      genesis_modulus: {type: number, description: "contact modulus during packing [Pa]"}
      seed: {type: integer, description: "not set here: seeds come from design.base_seed and validation.first_seed"}
      even_cloud: {type: boolean, description: "genesis's initial cloud gives every height band its share of the solid volume (docs/specimens.md)"}
      balanced_servo: {type: boolean, description: "genesis's last servo shrinks no faster than it grew, evens the caps' forces and ten height bands' contact overlap, and the packing is bonded at its stop (docs/specimens.md)"}
      match_ends: {type: boolean, description: "bond each end layer of a cylinder to the interior's coordination (docs/specimens.md)"}
  test:
    type: object
    additionalProperties: false
    default: {}
    properties:
      strain_per_transit: {type: number, description: "loading rate: strain while a P-wave crosses the specimen once"}
      strain_per_step: {type: [number, "null"], description: "expert override of the loading rate: strain per time step; null = from strain_per_transit"}
      ramp_transits: {type: number, description: "platens brought from rest to the loading speed over this many P-wave transits (UCS, triaxial); 0 = full speed at once"}
      timestep_safety: {type: number, description: "time step = safety * the packing's stability limit"}
      timestep: {type: [number, "null"], description: "fixed time step; null = safety * stability limit [s]"}
      stop_fraction: {type: number, description: "stop when post-peak stress < fraction * peak"}
      max_strain: {type: number, description: "stop at this axial strain whatever happens"}
      platen_friction: {type: number, description: "platen-ball friction coefficient"}
      relax_steps: {type: integer, description: "steps of relaxation after the vessel is removed"}
      sample_every: {type: integer, description: "record the curve every this many steps"}
      progress_every: {type: integer, description: "status line every this many steps; 0 = quiet"}
      restart_every: {type: integer, description: "restart file every this many loading steps; 0 = never"}
      post_peak_strain: {type: number, description: "BTS/triaxial: stop this fraction of the peak strain past the peak"}
      confining_stress: {type: number, description: "triaxial: confining stress sigma_3 [Pa]"}
      servo_gain: {type: number, description: "triaxial: servo relaxation factor"}
      servo_tolerance: {type: number, description: "triaxial: consolidation tolerance (fraction of sigma_3)"}
      bts_contact_arc: {type: number, description: "BTS: arc of the rim each jaw holds [deg]"}
  effect:
    type: object
    additionalProperties: false
    default: {}
    properties:
      flaws:
        type: object
        additionalProperties: false
        properties:
          fraction: {type: number, description: "flaws: fraction of the bonded pairs that start as open microcracks (the level eta); 0 = off"}
          gap: {type: number, description: "flaws: mean crack gap / mean particle radius"}
          gap_spread: {type: number, description: "flaws: half-width of the uniform gap distribution / the mean gap"}
      heterogeneity:
        type: object
        additionalProperties: false
        properties:
          cv: {type: number, description: "heterogeneity: coefficient of variation of the per-bond strength factor (the level eta); 0 = off"}
          distribution: {enum: [lognormal, weibull], description: "heterogeneity: distribution of the per-bond strength factor"}
