"""The campaign configuration: schema validation, defaults and the checks a schema can't make.

:func:`validate_config` is what the Snakefile calls before it builds the DAG, so a bad
configuration stops the campaign before any job runs, with one line per problem that
names the key (``factors[bond.cohesion]: missing 'high' ...``).  It

1. drops the factors set to ``null`` (how a file merged over another with
   ``--configfile`` takes out factors of the one below: Snakemake merges the
   ``factors`` mappings key by key, so a file that lists other factors would add them
   to the base file's; config/flat_joint.yaml does this), then validates against the
   JSON schema ``workflow/schemas/config.schema.yaml`` and fills in the defaults the
   schema gives (unknown keys are errors: every object of the schema has
   ``additionalProperties: false``);
2. checks what a schema cannot: factor names are numeric parameters of
   :mod:`bpmpipe.params`, ``low < high``, every design run gives each factor an allowed
   value, the physics sections resolve, the optimisation rule names a factor, the
   validation seeds are fresh;
3. returns a :class:`Campaign`, the validated settings in the form the rest of the
   campaign code takes.
"""

import copy
import math
from dataclasses import dataclass
from pathlib import Path

import jsonschema

from bpmpipe.campaign.design import design_table, validation_seeds
from bpmpipe.campaign.layout import (
    BASE_TEST,
    DERIVED_RESPONSES,
    EFFECT_SECTION,
    PHYSICS_SECTIONS,
    RESPONSES,
    SPECIMEN_SECTIONS,
    TEST_OF,
    TEST_RESPONSES,
    campaign_responses,
)
from bpmpipe.data.yamlio import load_yaml
from bpmpipe.errors import FileInputError, InputError
from bpmpipe.params import SPECS, flatten, resolve
from bpmpipe.rsm.terms import quadratic_terms

#: the rules that choose one member of the family of solutions (besides min-/max-<factor>)
CLOSEST_RULES = ("closest-to-centre", "closest-to-center")

#: the parameter that the design sets per run and a config may not set
SEED_KEY = "specimen.seed"

#: validation tolerance of a response the schema gives no default for (a response of an
#: optional test: a default there would change the arguments, and so rerun the stages,
#: of every campaign without the test): twice the UCS's for the BTS and for sigma_ci /
#: UCS (a choice, not a measurement: each reads one point, of a small disc or of a
#: curve; docs/campaign.md), the UCS's for a triaxial peak
OPTIONAL_TOLERANCES = {"bts": 0.10, "sigma1": 0.05, "ci_ratio": 0.10}

#: keys of the design section that are not arguments of the design table
DESIGN_TESTS_KEY = "tests"


class ConfigError(InputError):
    """A campaign configuration with one or more problems; each names its key.

    Attributes
    ----------
    problems : list[str]
        One line per problem, ``<key>: <what is wrong and what is allowed>``.
    """

    def __init__(self, problems):
        self.problems = list(problems)
        self.parameter = "config"
        self.value = None
        self.allowed = "; ".join(self.problems)
        ValueError.__init__(
            self, "invalid campaign configuration:\n  " + "\n  ".join(self.problems)
        )


@dataclass(frozen=True)
class Campaign:
    """A validated campaign configuration.

    Attributes
    ----------
    name : str
        Campaign name; outputs go to ``results/<name>``.
    config : dict
        The whole configuration with defaults filled in (what ``config/campaign.yaml``
        records).
    targets : dict[str, float]
        What the calibration fits: response name (``ucs``, ``young``, ``poisson``) -> lab
        value, SI units.
    target_sd : dict[str, float]
        Response name -> lab standard deviation of its target (may be empty).
    diagnostic : dict[str, float]
        Every other lab feature: not fitted, compared by the gap diagnosis only.
    weights : dict[str, float]
        Response name -> weight of its squared scaled residual.
    factors : dict[str, tuple[float, float]]
        Factor name -> (low, high) in natural units, in design order.
    physics : dict[str, object]
        Every physics parameter (dotted names, defaults resolved) except the factors
        and the seed, which each run sets.
    design, fit, optimize, validation, run : dict
        The sections of the same names, defaults filled in.
    tests : tuple[str, ...]
        The virtual tests run at every design point and validation seed
        (``design.tests``), the UCS test first.
    """

    name: str
    config: dict
    targets: dict
    target_sd: dict
    diagnostic: dict
    weights: dict
    factors: dict
    physics: dict
    design: dict
    fit: dict
    optimize: dict
    validation: dict
    run: dict
    tests: tuple

    @property
    def responses(self):
        """The responses the campaign fits (name -> run-file variable)."""
        return campaign_responses(self.tests, self.targets)

    @property
    def other_tests(self):
        """The tests besides the UCS test, in order."""
        return tuple(test for test in self.tests if test != BASE_TEST)

    def design_table(self):
        """The design table (run id, point type, coded and natural values, seed)."""
        return design_table(self.factors, **design_geometry(self.design))

    def validation_seeds(self):
        """Packing seeds the validation runs may use (fresh: used by no design run).

        With ``validation.replicates: power`` these are ``max_replicates`` seeds, of which
        the optimize stage takes the first n, n chosen by the power of the equivalence
        test (:func:`bpmpipe.campaign.optimize.validation_plan`).
        """
        return validation_seeds(self.design_table(), pool_size(self.validation),
                                self.validation["first_seed"])

    def record(self):
        """The configuration as ``config/campaign.yaml`` records it: :attr:`config`, with
        ``design.tests`` left out when it is the UCS test alone (the record, and so every
        job that reads it, stays what it was before campaigns could run other tests;
        readers take a missing ``design.tests`` as the UCS test)."""
        recorded = copy.deepcopy(self.config)
        if self.tests == (BASE_TEST,):
            recorded["design"].pop(DESIGN_TESTS_KEY, None)
        return recorded

    def split(self):
        """The split of the lab features: what is fitted and what is diagnostic."""
        return {"targets": dict(self.targets), "target_sd": dict(self.target_sd),
                "diagnostic": dict(self.diagnostic)}

    def physics_sections(self, sections=PHYSICS_SECTIONS):
        """The physics parameters of ``sections`` as a nested mapping (a config file).

        Settings of optional mechanisms at their defaults (every effect off, the
        parallel bond with no flat joint: :func:`optional_mechanism`) are left out, so a
        campaign without them writes the physics file it wrote before they existed, and
        its finished jobs stay up to date.
        """
        tree = {}
        for key, value in self.physics.items():
            *path, name = key.split(".")
            if optional_mechanism(key) and value == SPECS[key].default:
                continue
            if path[0] in sections:
                node = tree
                for part in path:
                    node = node.setdefault(part, {})
                node[name] = value
        return tree

    def specimen_sections(self):
        """The sections specimen genesis reads."""
        return self.physics_sections(SPECIMEN_SECTIONS)


def design_geometry(design):
    """The design section's arguments of :func:`bpmpipe.campaign.design.design_table`."""
    return {key: value for key, value in design.items() if key != DESIGN_TESTS_KEY}


def campaign_tests(design):
    """The tests of a design section, the UCS test first, in the order of
    :data:`bpmpipe.campaign.layout.TEST_RESPONSES`."""
    named = set(design.get(DESIGN_TESTS_KEY, [BASE_TEST])) | {BASE_TEST}
    return tuple(test for test in TEST_RESPONSES if test in named)


def optional_mechanism(key):
    """Whether ``key`` sets a mechanism a campaign may switch on: an effect of the
    library (``effect.*``) or the flat-joint contact (``bond.model``, ``bond.fj_*``)."""
    return key.split(".")[0] == EFFECT_SECTION or key == "bond.model" \
        or key.startswith("bond.fj_")


def pool_size(validation):
    """Number of validation seeds to reserve: the replicates, or the power's upper limit."""
    replicates = validation["replicates"]
    return validation["max_replicates"] if replicates == "power" else int(replicates)


def load_schema(path):
    """Read the JSON schema (YAML form) of a campaign configuration."""
    try:
        return load_yaml(Path(path))
    except OSError as error:
        raise FileInputError("schema", path, error.strerror or str(error)) from None


def validate_config(config, schema):
    """Validate a campaign configuration and return it as a :class:`Campaign`.

    Parameters
    ----------
    config : Mapping
        The configuration as loaded (e.g. Snakemake's ``config``); not modified.  A
        factor whose value is ``null`` is no factor (the module docstring).
    schema : str, Path or dict
        The JSON schema or the path of ``workflow/schemas/config.schema.yaml``.

    Raises
    ------
    ConfigError
        Listing every problem found, each naming its key.
    """
    if not isinstance(schema, dict):
        schema = load_schema(schema)
    filled = copy.deepcopy(dict(config))
    if isinstance(filled.get("factors"), dict):
        filled["factors"] = {name: bounds for name, bounds in filled["factors"].items()
                             if bounds is not None}
    validator = _validator_with_defaults(schema)
    problems = [_describe(error) for error in
                sorted(validator.iter_errors(filled), key=lambda e: list(map(str, e.path)))]
    if problems:
        raise ConfigError(problems)
    problems, physics, factors = _semantic_checks(filled)
    if problems:
        raise ConfigError(problems)
    tests = campaign_tests(filled["design"])
    validation = dict(filled["validation"])
    validation["tolerance"] = {
        **{name: value for name, value in OPTIONAL_TOLERANCES.items()
           if name in campaign_responses(tests, filled["targets"])},
        **validation["tolerance"]}
    return Campaign(
        name=filled["campaign"],
        config=filled,
        targets={name: float(value) for name, value in filled["targets"].items()},
        target_sd={name: float(value) for name, value in filled["target_sd"].items()
                   if value is not None},
        diagnostic={name: float(value) for name, value in filled["diagnostic"].items()
                    if value is not None},
        weights={name: float(value) for name, value in filled["weights"].items()},
        factors=factors,
        physics=physics,
        design=dict(filled["design"]),
        fit=dict(filled["fit"]),
        optimize=dict(filled["optimize"]),
        validation=validation,
        run=dict(filled["run"]),
        tests=tests,
    )


def _semantic_checks(config):
    """Problems a schema cannot find; also the resolved physics and the factor ranges."""
    problems = []
    factors = {}
    for name, bounds in config["factors"].items():
        key = f"factors[{name}]"
        spec = SPECS.get(name)
        if spec is None or spec.kind is not float or spec.choices:
            numeric = sorted(k for k, s in SPECS.items() if s.kind is float and not s.choices)
            problems.append(f"{key}: not a numeric bpmpipe parameter; use one of "
                            + ", ".join(numeric))
            continue
        low, high = float(bounds["low"]), float(bounds["high"])
        unit = f" {spec.unit}" if spec.unit not in ("", "1") else ""
        if not low < high:
            problems.append(f"{key}: low = {low:g} must be < high = {high:g}{unit}")
            continue
        factors[name] = (low, high)

    flat = flatten({section: config[section] for section in PHYSICS_SECTIONS})
    for name in config["factors"]:
        if name in flat:
            problems.append(f"{name}: is a design factor (factors[{name}]); remove it from "
                            f"the {name.split('.')[0]} section")
            flat.pop(name)
    if SEED_KEY in flat:
        problems.append(f"{SEED_KEY}: not set in the config; packing seeds come from "
                        "design.base_seed and validation.first_seed")
        flat.pop(SEED_KEY)
    physics = {}
    try:
        physics = resolve(base=flat)
    except InputError as error:
        problems.append(str(error))
    physics = {key: value for key, value in physics.items()
               if key not in config["factors"] and key != SEED_KEY}

    for section in ("weights", "target_sd"):
        for name, value in config[section].items():
            if name not in config["targets"] and value is not None:
                problems.append(f"{section}.{name}: for a response without a target; "
                                "targets: " + ", ".join(config["targets"]))
    tests = config["design"]["tests"]
    if BASE_TEST not in tests:
        problems.append(f"design.tests = {tests!r}: must include {BASE_TEST} (every campaign "
                        "runs the UCS test; add the others to it)")
    fitted = campaign_responses(campaign_tests(config["design"]), config["targets"])
    for name, value in config["targets"].items():
        if name in fitted:
            continue
        if name in RESPONSES:
            problems.append(
                f"targets.{name} = {value!r}: measured by the {TEST_OF[name]} test, which "
                f"design.tests = {tests!r} does not run; add {TEST_OF[name]} to design.tests "
                "or give it under diagnostic:")
        else:
            problems.append(
                f"targets.{name} = {value!r}: no virtual test of a campaign measures {name} "
                "yet (the design runs' tests give " + ", ".join(RESPONSES) + "); give it "
                "under diagnostic: so the gap diagnosis compares it")
    for key, names in (("fit.transform", config["fit"]["transform"]),
                       ("validation.tolerance", config["validation"]["tolerance"])):
        for name in names:
            if name in fitted:
                continue
            why = (f"it is fitted only when it is a target (targets.{name})"
                   if name in DERIVED_RESPONSES else
                   f"design.tests = {tests!r} does not run the {TEST_OF.get(name, '?')} test")
            problems.append(f"{key}.{name}: for a response this campaign does not fit: {why}")
    for name, value in config["diagnostic"].items():
        if name in config["targets"] and value is not None:
            problems.append(f"diagnostic.{name}: also a target; a lab feature is fitted "
                            "(targets) or diagnostic, not both")
    validation = config["validation"]
    if validation["replicates"] == "power" and validation["extremes"] and \
            validation["extreme_replicates"] > validation["max_replicates"]:
        problems.append(f"validation.extreme_replicates = {validation['extreme_replicates']}: "
                        f"at most validation.max_replicates = {validation['max_replicates']}")

    problems += _signature_checks(config["signatures"])
    if len(factors) == len(config["factors"]):
        problems += _design_checks(config, factors)
    return problems, physics, factors


def _signature_checks(section):
    """Problems of the signatures section: unknown effects or tests, levels out of range,
    interactions of pairs that are not two physical effects measured."""
    from bpmpipe.effects.registry import EFFECTS, PHYSICAL
    from bpmpipe.effects.runs import parse_tests

    problems = []
    for name in list(section["effects"]) + list(section["levels"]):
        if name not in EFFECTS:
            problems.append(f"signatures: unknown effect {name!r}; known: "
                            + ", ".join(EFFECTS))
    for name, levels in section["levels"].items():
        if name in EFFECTS and max(levels) > EFFECTS[name].max_level:
            problems.append(f"signatures.levels.{name} = {levels!r}: at most "
                            f"{EFFECTS[name].max_level:g} ({EFFECTS[name].meaning})")
    measured = list(section["effects"]) or list(EFFECTS)
    for pair in section["interactions"]:
        names = pair.split("+")
        wrong = [n for n in names if n not in measured or EFFECTS[n].kind != PHYSICAL]
        if wrong or names[0] == names[1]:
            problems.append(f"signatures.interactions: {pair!r}: two different physical "
                            "effects of signatures.effects; physical: "
                            + ", ".join(n for n in measured if EFFECTS[n].kind == PHYSICAL))
    if len({tuple(sorted(p.split("+"))) for p in section["interactions"]}) \
            < len(section["interactions"]):
        problems.append(f"signatures.interactions = {section['interactions']!r}: each pair "
                        "once")
    try:
        parse_tests(section["tests"])
    except InputError as error:
        problems.append(f"signatures.tests = {section['tests']!r}: {error.allowed}")
    return problems


def _design_checks(config, factors):
    """Problems of the design, the optimisation rule and the validation seeds."""
    try:
        table = design_table(factors, **design_geometry(config["design"]))
    except InputError as error:
        parameter = error.parameter
        if parameter in factors:
            parameter = f"factors[{parameter}]"
        elif not parameter.startswith("factors"):
            parameter = f"design.{parameter}"
        return [f"{parameter} = {error.value!r}: {error.allowed}"]
    problems = []
    n_terms = len(quadratic_terms(len(factors)))
    if len(table) <= n_terms:
        problems.append(f"design.center_points = {config['design']['center_points']}: the "
                        f"design has {len(table)} runs, the quadratic model {n_terms} terms; "
                        "add centre points so that runs > terms")
    rule = config["optimize"]["rule"]
    direction, _, factor = rule.partition("-")
    if rule not in CLOSEST_RULES and not (direction in ("min", "max") and factor in factors):
        problems.append(f"optimize.rule = {rule!r}: one of {', '.join(CLOSEST_RULES)}, "
                        "min-<factor> or max-<factor> with <factor> one of "
                        + ", ".join(factors))
    try:
        validation_seeds(table, pool_size(config["validation"]),
                         config["validation"]["first_seed"])
    except InputError as error:
        problems.append(f"validation.first_seed = {error.value!r}: {error.allowed}")
    return problems


def _validator_with_defaults(schema):
    """A draft 2020-12 validator that fills in ``default`` values as it validates."""
    base = jsonschema.Draft202012Validator
    check_properties = base.VALIDATORS["properties"]

    def properties_with_defaults(validator, properties, instance, schema):
        if validator.is_type(instance, "object"):
            for name, subschema in properties.items():
                if "default" in subschema and name not in instance:
                    instance[name] = copy.deepcopy(subschema["default"])
        yield from check_properties(validator, properties, instance, schema)

    extended = jsonschema.validators.extend(base, {"properties": properties_with_defaults})
    return extended(schema)


def _key(path):
    """A readable key for a path into the config: ``factors[bond.cohesion].high``."""
    text = ""
    for part in path:
        part = str(part)
        if "." in part:
            text += f"[{part}]"
        else:
            text += f".{part}" if text else part
    return text or "(top level)"


def _unit(path):
    """Unit of the value at ``path`` (targets and factors), as ' <unit>' or ''."""
    parts = [str(p) for p in path]
    if parts[:1] == ["targets"] and len(parts) == 2:
        return {"ucs": " Pa", "young": " Pa"}.get(parts[1], "")
    if parts[:1] == ["factors"] and len(parts) >= 2 and parts[1] in SPECS:
        unit = SPECS[parts[1]].unit
        return f" {unit}" if unit not in ("", "1") else ""
    return ""


def _describe(error):
    """One line for a schema error, naming the key and saying what is allowed."""
    path = list(error.absolute_path)
    key = _key(path)
    value = error.instance
    kind = error.validator
    if kind == "required":
        missing = [name for name in error.validator_value if name not in value]
        what = "a factor range needs low and high" if path[:1] == ["factors"] else "required"
        unit = _unit(path + missing[:1]) or _unit(path)
        return f"{key}: missing {', '.join(map(repr, missing))} ({what}{unit and ', in' + unit})"
    if kind == "additionalProperties":
        known = sorted(error.schema.get("properties", {}))
        unknown = sorted(set(value) - set(known))
        return (f"{_key(path + unknown[:1])}: unknown key"
                + (f"; allowed here: {', '.join(known)}" if known else ""))
    if kind in ("exclusiveMinimum", "minimum", "exclusiveMaximum", "maximum"):
        relation = {"exclusiveMinimum": ">", "minimum": ">=", "exclusiveMaximum": "<",
                    "maximum": "<="}[kind]
        bounds = error.schema
        allowed = " and ".join(
            f"{symbol} {bounds[name]:g}"
            for name, symbol in (("exclusiveMinimum", ">"), ("minimum", ">="),
                                 ("exclusiveMaximum", "<"), ("maximum", "<="))
            if name in bounds
        ) or f"{relation} {error.validator_value:g}"
        return f"{key} = {value!r}: must be {allowed}{_unit(path)}"
    if kind == "type":
        hint = ""
        if isinstance(value, str) and _looks_numeric(value):
            hint = (f" (YAML reads {value} as text: write the exponent with a sign and the "
                    "mantissa with a point, e.g. 2.0e+8)")
        expected = error.validator_value
        expected = " or ".join(expected) if isinstance(expected, list) else expected
        return f"{key} = {value!r}: must be of type {expected}{hint}"
    if kind == "enum":
        return f"{key} = {value!r}: one of " + ", ".join(map(str, error.validator_value))
    if kind == "minProperties":
        return f"{key}: needs at least {error.validator_value} entries"
    return f"{key} = {value!r}: {error.message}"


def _looks_numeric(text):
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False
