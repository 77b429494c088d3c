"""The laboratory data format (``bpmpipe-lab/1``): a rock's tests, read, checked, written.

A data set is a YAML file (schema: ``labdata.schema.json`` next to this module; the
format is described in ``docs/virtual-lab.md``)::

    format: bpmpipe-lab/1
    rock: Lac du Bonnet granite
    units: {stress: MPa, modulus: GPa, length: mm}   # of every number below
    features: {tangent_window: 0.1}   # optional: windows of the curve features
    specimens:
      - id: LdB-ucs-01
        test: ucs                     # ucs | bts | triaxial (then also `confining`)
        group: grey                   # optional: rock group; pooled per group
        units: {stress: Pa, modulus: Pa, length: m}   # optional: this entry's own
        geometry: {diameter: 61, height: 152}        # a disc has `thickness`
        replicates: 1                 # > 1: the entry summarises that many specimens
        results: {ucs: 213, young: {mean: 69, sd: 5.8}, poisson: 0.26}
        curve:                        # optional; CSV relative to this file
          file: ldb-ucs-01.csv
          rows: {first: 412, last: 2630}   # optional: the rows the features use
          columns:                    # role: the CSV column and its unit
            time: {column: t, unit: s}
            axial_stress: {column: sigma, unit: MPa}       # or axial_load (force)
            axial_strain: {column: eps_a, unit: microstrain}  # or axial_displacement
            lateral_strain: {column: eps_l, unit: microstrain, sign: -1}

Compression is positive and lateral expansion negative (``sign: -1`` flips a column
recorded the other way); strains and displacements count from the first row.  A
triaxial curve gives the total axial stress sigma_1.  Everything is converted to SI
on reading.  Nothing is guessed: a file that breaks a rule is rejected with a
:class:`~bpmpipe.errors.FileInputError` naming the file and the field, or the line and
column of the CSV.
"""

import csv
import json
import math
import re
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path

import jsonschema
import numpy as np
import yaml

from bpmpipe.data.atomic import atomic_path, write_text_atomic
from bpmpipe.data.jsonable import plain
from bpmpipe.data.yamlio import load_yaml
from bpmpipe.errors import FileInputError

FORMAT = "bpmpipe-lab/1"

#: unit -> factor to SI, per kind of quantity
UNITS = {
    "stress": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "psi": 6894.757293168361,
               "ksi": 6894757.293168361},
    "force": {"N": 1.0, "kN": 1e3, "MN": 1e6, "lbf": 4.4482216152605, "kip": 4448.2216152605},
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "in": 0.0254},
    "strain": {"1": 1.0, "%": 1e-2, "microstrain": 1e-6},
    "time": {"s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0},
}
#: curve column roles and the kind of their unit
ROLES = {"time": "time", "axial_stress": "stress", "axial_load": "force",
         "axial_strain": "strain", "axial_displacement": "length", "lateral_strain": "strain"}
#: columns of a raw machine record only (``lab import``), and the kind of their unit
RAW_ROLES = {"circumference": "length"}
#: SI unit written for each role
SI_UNIT = {"time": "s", "axial_stress": "Pa", "axial_load": "N", "axial_strain": "1",
           "axial_displacement": "m", "lateral_strain": "1"}
#: summary results each test may give, and the unit kind of each
RESULTS = {
    "ucs": ("ucs", "young", "poisson", "sigma_ci", "sigma_cd"),
    "triaxial": ("sigma1", "young", "poisson", "sigma_ci", "sigma_cd"),
    "bts": ("bts",),
}
RESULT_KIND = {"ucs": "stress", "bts": "stress", "sigma1": "stress", "sigma_ci": "stress",
               "sigma_cd": "stress", "young": "modulus", "poisson": None}
#: a curve needs at least this many rows
MIN_ROWS = 3


@dataclass(frozen=True)
class Value:
    """A measured value, or the mean and sd of the replicates an entry summarises (SI)."""

    mean: float
    sd: float | None = None


@dataclass
class Curve:
    """A test curve in SI: one array per column role, all of the same length."""

    columns: dict
    file: str = ""
    #: (first, last) data rows the features use, inclusive; None: all of them
    span: tuple | None = None
    #: what ``lab import`` found and did (a record; the analysis does not read it)
    info: dict = field(default_factory=dict)

    def __eq__(self, other):
        return (isinstance(other, Curve) and self.columns.keys() == other.columns.keys()
                and self.span == other.span and self.info == other.info
                and all(np.array_equal(v, other.columns[k]) for k, v in self.columns.items()))

    @property
    def rows(self):
        return len(self.columns["time"])

    @property
    def used(self):
        """The columns over :attr:`span` (all of them without one)."""
        if self.span is None:
            return self.columns
        first, last = self.span
        return {k: v[first: last + 1] for k, v in self.columns.items()}


@dataclass
class LabSpecimen:
    """One specimen (or one summarised group of replicates), in SI units.

    ``geometry`` holds ``diameter`` and ``height`` (cylinder) or ``thickness`` (disc) in
    metres; ``results`` maps result names (:data:`RESULTS`) to :class:`Value`.
    """

    id: str
    test: str
    group: str | None = None
    confining: float | None = None
    replicates: int | None = None
    geometry: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict)
    curve: Curve | None = None


@dataclass
class LabData:
    """A rock's laboratory data set."""

    rock: str
    specimens: list
    source: str = ""
    notes: str = ""
    #: windows of the curve features (``tangent_window``, ``closure_window``)
    features: dict = field(default_factory=dict)

    def __eq__(self, other):
        return (isinstance(other, LabData)
                and (self.rock, self.source, self.notes, self.features)
                == (other.rock, other.source, other.notes, other.features)
                and self.specimens == other.specimens)


def schema():
    """The JSON schema of the format."""
    text = resources.files("bpmpipe.lab").joinpath("labdata.schema.json").read_text()
    return json.loads(text)


def _where(path_parts):
    text = ""
    for part in path_parts:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "top level"


def _check_schema(tree, path):
    validator = jsonschema.Draft202012Validator(schema())
    error = jsonschema.exceptions.best_match(validator.iter_errors(tree))
    if error is not None:
        raise FileInputError("lab data", path, f"{_where(error.absolute_path)}: {error.message}")


def _fail(path, where, reason):
    raise FileInputError("lab data", path, f"{where}: {reason}")


def _check_specimen(entry, k, path, seen):
    where = f"specimens[{k}] (id {entry['id']!r})"
    if entry["id"] in seen:
        _fail(path, where, "id used twice; every specimen needs its own id")
    seen.add(entry["id"])
    test = entry["test"]
    if "results" not in entry and "curve" not in entry:
        _fail(path, where, "needs results, a curve, or both")
    if test == "triaxial" and "confining" not in entry:
        _fail(path, where, "a triaxial test needs its confining stress (confining)")
    if test != "triaxial" and "confining" in entry:
        _fail(path, where, f"confining is only for triaxial tests, not {test}")
    for name in entry.get("results", {}):
        if name not in RESULTS[test]:
            _fail(path, f"{where}.results.{name}",
                  f"not a result of a {test} test; allowed: {', '.join(RESULTS[test])}")
    geometry = entry.get("geometry", {})
    wrong, right = ("height", "thickness") if test == "bts" else ("thickness", "height")
    if wrong in geometry:
        _fail(path, f"{where}.geometry.{wrong}",
              f"a {'disc' if test == 'bts' else 'cylinder'} has a {right}, not a {wrong}")
    curve = entry.get("curve")
    if curve is None:
        return
    roles = curve["columns"]
    for a, b in (("axial_stress", "axial_load"), ("axial_strain", "axial_displacement")):
        if (a in roles) == (b in roles):
            _fail(path, f"{where}.curve.columns", f"give exactly one of {a} and {b}")
    if test == "bts" and "axial_load" not in roles:
        _fail(path, f"{where}.curve.columns", "a Brazilian curve gives the load (axial_load)")
    need = {"axial_load": ("diameter",) + (("thickness",) if test == "bts" else ()),
            "axial_displacement": ("diameter",) if test == "bts" else ("height",)}
    for role, dims in need.items():
        for dim in dims:
            if role in roles and dim not in geometry:
                _fail(path, f"{where}.geometry",
                      f"the curve's {role} needs the specimen's {dim}")


def _number(text, csv_path, line, column):
    try:
        value = float(text)
    except ValueError:
        raise FileInputError("curve", csv_path,
                             f"line {line}, column {column!r}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise FileInputError("curve", csv_path,
                             f"line {line}, column {column!r}: {text} is not finite")
    return value


def read_curve(csv_path, columns, delimiter=",", context="", check_time=True,
               with_lines=False):
    """Read the declared columns of a curve CSV into SI arrays.

    Parameters
    ----------
    csv_path : Path
    columns : dict
        Role -> ``{"column": header name, "unit": unit, "sign": 1 or -1}``.
    delimiter : str
    context : str
        Which specimen the curve belongs to, for messages.
    check_time : bool
        Refuse a time column that does not increase (``lab import`` checks the clock
        itself, :func:`bpmpipe.lab.record.clock_events`).
    with_lines : bool
        Also return the file's line number of every data row (an int array).

    Raises
    ------
    FileInputError
        Missing file or column, empty or non-numeric cells, columns of different
        lengths, time not increasing, fewer than :data:`MIN_ROWS` rows.  Lines are
        numbered as in the file (the header is usually line 1).
    """
    about = f" ({context})" if context else ""
    whose = f", {context}" if context else ""
    try:
        with open(csv_path, newline="") as fh:
            lines = list(enumerate(csv.reader(fh, delimiter=delimiter), start=1))
    except FileNotFoundError:
        raise FileInputError("curve", csv_path, f"no such file{about}") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise FileInputError("curve", csv_path, f"unreadable ({exc}){about}") from None
    lines = [(n, row) for n, row in lines
             if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")]
    if not lines:
        raise FileInputError("curve", csv_path, f"empty file{about}")
    header = [c.strip() for c in lines[0][1]]
    index = {}
    for role, spec in columns.items():
        name = spec["column"]
        if name not in header:
            raise FileInputError("curve", csv_path,
                                 f"column {name!r} ({role}{whose}) is not in the header; "
                                 f"the header has: {', '.join(header)}")
        if header.count(name) > 1:
            raise FileInputError("curve", csv_path, f"column {name!r} appears twice in the header")
        index[role] = header.index(name)
    rows = lines[1:]
    cells = {role: [] for role in columns}
    ends = {}
    for line, row in rows:
        for role, col in index.items():
            text = row[col].strip() if col < len(row) else ""
            name = columns[role]["column"]
            if text == "":
                ends.setdefault(role, line)
                continue
            if role in ends:
                raise FileInputError("curve", csv_path,
                                     f"line {ends[role]}, column {name!r}: empty cell")
            cells[role].append(_number(text, csv_path, line, name))
    lengths = {role: len(values) for role, values in cells.items()}
    if len(set(lengths.values())) > 1:
        longest = max(lengths, key=lengths.get)
        shortest = min(lengths, key=lengths.get)
        raise FileInputError(
            "curve", csv_path,
            f"column {columns[shortest]['column']!r} ({shortest}) has {lengths[shortest]} "
            f"values but column {columns[longest]['column']!r} ({longest}) has "
            f"{lengths[longest]} (it is empty from line {ends[shortest]} on): every column "
            "must have one value per row")
    count = min(lengths.values())
    if count < MIN_ROWS:
        raise FileInputError("curve", csv_path,
                             f"{count} data rows; a curve needs at least {MIN_ROWS}")
    data = {}
    for role, spec in columns.items():
        kind = ROLES[role] if role in ROLES else RAW_ROLES[role]
        factor = UNITS[kind][spec["unit"]] * spec.get("sign", 1)
        data[role] = np.asarray(cells[role]) * factor
    time = data["time"]
    bad = np.flatnonzero(np.diff(time) <= 0.0) if check_time else []
    if len(bad):
        k = int(bad[0]) + 1
        line = rows[k][0]
        unit = columns["time"]["unit"]
        raise FileInputError(
            "curve", csv_path,
            f"line {line}, column {columns['time']['column']!r}: time "
            f"{cells['time'][k]:g} {unit} does not increase (previous row "
            f"{cells['time'][k - 1]:g} {unit}); time must increase row by row")
    if with_lines:
        return data, np.array([line for line, _ in rows[:count]])
    return data


def _value(raw, factor):
    if isinstance(raw, dict):
        sd = raw.get("sd")
        return Value(raw["mean"] * factor, None if sd is None else sd * factor)
    return Value(raw * factor)


def read_labdata(path):
    """Read and check a lab data set; every number in SI.

    Raises
    ------
    FileInputError
        The YAML is missing or malformed, breaks the schema or a rule across fields, or a
        curve file is bad (see :func:`read_curve`).
    """
    path = Path(path)
    try:
        tree = load_yaml(path, "lab data")
    except UnicodeDecodeError as exc:
        raise FileInputError("lab data", path, f"unreadable ({exc})") from None
    if not isinstance(tree, dict):
        _fail(path, "top level", "must be a mapping (format, rock, units, specimens)")
    _check_schema(tree, path)
    seen = set()
    specimens = []
    for k, entry in enumerate(tree["specimens"]):
        _check_specimen(entry, k, path, seen)
        units = entry.get("units", tree["units"])
        factor = {"stress": UNITS["stress"][units["stress"]],
                  "modulus": UNITS["stress"][units["modulus"]], None: 1.0}
        length = UNITS["length"][units["length"]]
        results = {name: _value(raw, factor[RESULT_KIND[name]])
                   for name, raw in entry.get("results", {}).items()}
        confining = entry.get("confining")
        if confining is not None:
            confining *= factor["stress"]
            s1 = results.get("sigma1")
            if s1 is not None and s1.mean <= confining:
                _fail(path, f"specimens[{k}] (id {entry['id']!r}).results.sigma1",
                      "the peak axial stress must exceed the confining stress")
        curve = None
        if "curve" in entry:
            spec = entry["curve"]
            csv_path = path.parent / spec["file"]
            curve = Curve(read_curve(csv_path, spec["columns"], spec.get("delimiter", ","),
                                     f"specimen {entry['id']!r} of {path}"), spec["file"],
                          info=spec.get("import", {}))
            if "rows" in spec:
                first, last = spec["rows"]["first"], spec["rows"]["last"]
                if not first + MIN_ROWS - 1 <= last < curve.rows:
                    _fail(path, f"specimens[{k}] (id {entry['id']!r}).curve.rows",
                          f"first {first}, last {last}: need first + {MIN_ROWS - 1} <= last "
                          f"<= {curve.rows - 1} (the curve has {curve.rows} data rows)")
                curve.span = (first, last)
        specimens.append(LabSpecimen(
            id=entry["id"], test=entry["test"], group=entry.get("group"), confining=confining,
            replicates=entry.get("replicates"),
            geometry={key: value * length for key, value in entry.get("geometry", {}).items()},
            results=results, curve=curve))
    return LabData(rock=tree["rock"], specimens=specimens, source=tree.get("source", ""),
                   notes=tree.get("notes", ""), features=dict(tree.get("features", {})))


def write_curve_csv(path, columns, comments=()):
    """Write SI curve columns (role -> array) as CSV with the roles as headers, after
    ``comments`` as ``#`` lines (which :func:`read_curve` skips)."""
    roles = [role for role in ROLES if role in columns]
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        for line in comments:
            fh.write(f"# {line}\n")
        out = csv.writer(fh)
        out.writerow(roles)
        for row in zip(*(columns[role] for role in roles), strict=True):
            out.writerow([repr(float(v)) for v in row])


#: the units of every entry written in SI
SI_UNITS = {"stress": "Pa", "modulus": "Pa", "length": "m"}


def curve_entry(file_name, curve):
    """The ``curve`` mapping of a data set for a CSV written by :func:`write_curve_csv`."""
    entry = {"file": file_name}
    if curve.span is not None:
        entry["rows"] = {"first": int(curve.span[0]), "last": int(curve.span[1])}
    entry["columns"] = {role: {"column": role, "unit": SI_UNIT[role]}
                        for role in ROLES if role in curve.columns}
    if curve.info:
        entry["import"] = plain(curve.info, nonfinite_as_none=False)
    return entry


def specimen_entry(specimen, curve_file=None, units=False):
    """The YAML mapping of one specimen in SI units (curve CSV named ``curve_file``);
    with ``units`` it says so itself (``units: {stress: Pa, ...}``), so that pasted into
    a set declared in other units it still reads right."""
    entry = {"id": specimen.id, "test": specimen.test}
    if specimen.group is not None:
        entry["group"] = specimen.group
    if units:
        entry["units"] = dict(SI_UNITS)
    if specimen.confining is not None:
        entry["confining"] = float(specimen.confining)
    if specimen.replicates is not None:
        entry["replicates"] = int(specimen.replicates)
    if specimen.geometry:
        entry["geometry"] = {k: float(v) for k, v in specimen.geometry.items()}
    if specimen.results:
        # YAML has .nan and .inf, so non-finite values are written and read back as such
        entry["results"] = {k: plain(v.mean if v.sd is None else asdict(v),
                                     nonfinite_as_none=False)
                            for k, v in specimen.results.items()}
    if specimen.curve is not None:
        entry["curve"] = curve_entry(curve_file, specimen.curve)
    return entry


def write_labdata(data, path):
    """Write a data set in SI units; curves go to ``{id}.csv`` next to the YAML file.

    ``read_labdata(write_labdata(d, p))`` gives ``d`` back exactly.  Files of those
    names already in the folder are replaced, so write into a folder of its own.
    """
    path = Path(path)
    used = set()
    entries = []
    for specimen in data.specimens:
        curve_file = None
        if specimen.curve is not None:
            stem = re.sub(r"[^A-Za-z0-9._-]+", "_", specimen.id)
            curve_file = f"{stem}.csv"
            k = 1
            while curve_file in used:
                k += 1
                curve_file = f"{stem}-{k}.csv"
            used.add(curve_file)
            write_curve_csv(path.parent / curve_file, specimen.curve.columns)
        entries.append(specimen_entry(specimen, curve_file))
    tree = {"format": FORMAT, "rock": data.rock}
    if data.source:
        tree["source"] = data.source
    if data.notes:
        tree["notes"] = data.notes
    tree["units"] = dict(SI_UNITS)
    if data.features:
        tree["features"] = dict(data.features)
    tree["specimens"] = entries
    write_text_atomic(path, yaml.safe_dump(tree, sort_keys=False, allow_unicode=True))
    return path
