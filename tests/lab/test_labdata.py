"""The lab data format: it round-trips, the shipped Lac du Bonnet set reads, bad files
are rejected with a message naming the file and the field or the line and column,
the machine-record importer corrects the machine's compliance, and ``lab show`` reports
each specimen and the mean ± sd per test type."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from lab_cli import run_cli

from bpmpipe.errors import FileInputError, InputError
from bpmpipe.lab.labdata import LabData, Value, read_labdata, schema, write_labdata
from bpmpipe.lab.labimport import import_machine_curve
from bpmpipe.lab.labsummary import pooled, summarize

ROOT = Path(__file__).resolve().parents[2]
LDB = ROOT / "config" / "lab" / "lac_du_bonnet.yaml"
YOUNG = 50e9
NU = 0.25


def ucs_rows(n=60, peak=150e6):
    """A linear-elastic UCS record with a drop: (time s, stress MPa, strain and lateral
    strain in microstrain, lateral recorded expansion-negative)."""
    sig = np.concatenate([np.linspace(0.0, peak, n), [0.8 * peak, 0.5 * peak]])
    eps = np.concatenate([sig[:n] / YOUNG, [peak / YOUNG * 1.05, peak / YOUNG * 1.1]])
    return np.arange(len(sig)) * 0.5, sig / 1e6, eps * 1e6, -NU * eps * 1e6


def write_csv(path, header, columns):
    lines = [",".join(header)] + [",".join(repr(float(v)) for v in row)
                                  for row in zip(*columns, strict=True)]
    path.write_text("\n".join(lines) + "\n")


def dataset(tmp_path, **changes):
    """A data set with a UCS curve, a triaxial summary and a BTS summary; ``changes``
    are merged into the first specimen entry."""
    write_csv(tmp_path / "ucs1.csv", ["t", "sigma", "eps_a", "eps_l"], ucs_rows())
    ucs = {"id": "U1", "test": "ucs", "geometry": {"diameter": 50, "height": 100},
           "curve": {"file": "ucs1.csv", "columns": {
               "time": {"column": "t", "unit": "s"},
               "axial_stress": {"column": "sigma", "unit": "MPa"},
               "axial_strain": {"column": "eps_a", "unit": "microstrain"},
               "lateral_strain": {"column": "eps_l", "unit": "microstrain"}}}}
    ucs.update(changes)
    tree = {"format": "bpmpipe-lab/1", "rock": "test granite", "source": "synthetic",
            "units": {"stress": "MPa", "modulus": "GPa", "length": "mm"},
            "specimens": [
                ucs,
                {"id": "U2", "test": "ucs", "replicates": 1, "results": {"ucs": 170.0}},
                {"id": "T10", "test": "triaxial", "confining": 10, "replicates": 3,
                 "results": {"sigma1": {"mean": 250.0, "sd": 12.0}}},
                {"id": "B1", "test": "bts", "geometry": {"diameter": 50, "thickness": 25},
                 "results": {"bts": 9.0}},
            ]}
    path = tmp_path / "rock.yaml"
    path.write_text(yaml.safe_dump(tree, sort_keys=False))
    return path


# --- the format and the shipped example -------------------------------------------------
def test_lac_du_bonnet_ships_as_summary_values_of_design_section_12():
    data = read_labdata(LDB)
    ucs, bts = data.specimens
    assert ucs.results["ucs"] == Value(200e6, 22e6)
    assert ucs.results["young"] == Value(69e9, 5.8e9)
    assert ucs.results["poisson"].mean == pytest.approx(0.26)
    assert ucs.results["sigma_ci"] == Value(80e6)
    assert bts.results["bts"] == Value(9.3e6, 1.3e6)


def test_the_schema_is_valid_json_schema():
    import jsonschema

    jsonschema.Draft202012Validator.check_schema(schema())


@pytest.mark.parametrize("source", ["ldb", "curves"])
def test_the_format_round_trips(tmp_path, source):
    path = LDB if source == "ldb" else dataset(tmp_path)
    first = read_labdata(path)
    out = tmp_path / "copy" / "again.yaml"
    write_labdata(first, out)
    second = read_labdata(out)
    assert second == first
    if source == "curves":
        np.testing.assert_array_equal(second.specimens[0].curve.columns["axial_stress"],
                                      ucs_rows()[1] * 1e6)


def test_curves_are_read_in_si_with_declared_units_and_signs(tmp_path):
    path = dataset(tmp_path)
    cols = read_labdata(path).specimens[0].curve.columns
    t, sig, eps, lat = ucs_rows()
    np.testing.assert_allclose(cols["axial_stress"], sig * 1e6)
    np.testing.assert_allclose(cols["axial_strain"], eps * 1e-6)
    np.testing.assert_allclose(cols["lateral_strain"], lat * 1e-6)


# --- bad files ------------------------------------------------------------------------
def rewrite_csv(tmp_path, edit):
    """The dataset with its curve CSV's lines passed through ``edit``."""
    path = dataset(tmp_path)
    csv = tmp_path / "ucs1.csv"
    csv.write_text("\n".join(edit(csv.read_text().splitlines())) + "\n")
    return path, csv


def reject(path, *names):
    with pytest.raises(FileInputError) as err:
        read_labdata(path)
    text = str(err.value)
    for name in names:
        assert str(name) in text, text
    return text


def test_missing_column_is_rejected_naming_file_and_column(tmp_path):
    path, csv = rewrite_csv(tmp_path, lambda lines: [lines[0].replace("eps_a", "eps_x")]
                            + lines[1:])
    reject(path, csv, "'eps_a'", "header")


def test_unknown_unit_is_rejected_naming_file_and_field(tmp_path):
    path = dataset(tmp_path)
    tree = yaml.safe_load(path.read_text())
    tree["specimens"][0]["curve"]["columns"]["axial_stress"]["unit"] = "MPaa"
    path.write_text(yaml.safe_dump(tree))
    reject(path, path, "specimens[0].curve.columns.axial_stress.unit", "'MPaa'")


def test_negative_dimension_is_rejected_naming_file_and_field(tmp_path):
    path = dataset(tmp_path, geometry={"diameter": -50, "height": 100})
    reject(path, path, "specimens[0].geometry.diameter", "-50")


def test_columns_of_different_lengths_are_rejected(tmp_path):
    def cut_strain(lines):
        return lines[:-3] + [",".join(line.split(",")[:2] + ["", line.split(",")[3]])
                             for line in lines[-3:]]

    path, csv = rewrite_csv(tmp_path, cut_strain)
    reject(path, csv, "'eps_a'", "59 values", "has 62", "empty from line 61")


def test_non_monotone_time_is_rejected_naming_the_line(tmp_path):
    def swap(lines):
        lines[5], lines[6] = lines[6], lines[5]
        return lines

    path, csv = rewrite_csv(tmp_path, swap)
    reject(path, csv, "line 7", "'t'", "does not increase")


def test_a_non_number_is_rejected_naming_line_and_column(tmp_path):
    def spoil(lines):
        cells = lines[3].split(",")
        cells[1] = "12.5x"
        lines[3] = ",".join(cells)
        return lines

    path, csv = rewrite_csv(tmp_path, spoil)
    reject(path, csv, "line 4", "'sigma'", "not a number")


def test_a_hole_inside_a_column_is_rejected(tmp_path):
    def hole(lines):
        cells = lines[10].split(",")
        cells[2] = ""
        lines[10] = ",".join(cells)
        return lines

    path, csv = rewrite_csv(tmp_path, hole)
    reject(path, csv, "line 11", "'eps_a'", "empty cell")


@pytest.mark.parametrize(("change", "names"), [
    ({"test": "triaxial"}, ["specimens[0]", "confining"]),
    ({"confining": 5}, ["specimens[0]", "only for triaxial"]),
    ({"results": {"bts": 9.0}}, ["specimens[0]", "results.bts", "not a result of a ucs test"]),
    ({"geometry": {"diameter": 50, "thickness": 25}}, ["geometry.thickness", "height"]),
    ({"id": "U2"}, ["id used twice"]),
    ({"curve": {"file": "nowhere.csv", "columns": {"time": {"column": "t", "unit": "s"},
                                                   "axial_stress": {"column": "s",
                                                                    "unit": "MPa"}}}},
     ["give exactly one of axial_strain and axial_displacement"]),
    ({"colour": "grey"}, ["specimens[0]", "colour"]),
])
def test_rules_across_fields_name_the_specimen_and_field(tmp_path, change, names):
    reject(dataset(tmp_path, **change), *names)


def test_a_missing_curve_file_names_it_and_its_specimen(tmp_path):
    path = dataset(tmp_path)
    (tmp_path / "ucs1.csv").unlink()
    reject(path, tmp_path / "ucs1.csv", "no such file", "'U1'")


def test_malformed_yaml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: [unclosed\n")
    reject(bad, bad, "not valid YAML")
    reject(tmp_path / "none.yaml", "none.yaml", "No such file")


def test_lab_show_of_a_bad_file_exits_2_with_one_line(tmp_path, monkeypatch, capsys):
    path = dataset(tmp_path, geometry={"diameter": 0, "height": 100})
    assert run_cli(monkeypatch, ["lab", "show", path]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "geometry.diameter" in err[0]


# --- the importer ------------------------------------------------------------------------
def test_the_importer_removes_the_machine_compliance(tmp_path):
    """A record whose stroke includes a machine of 500 kN/mm gives the specimen's own
    modulus back exactly once corrected, and a 70 % lower one if not."""
    diameter, height, k_machine = 0.05, 0.1, 5e8
    area = math.pi * diameter**2 / 4
    force = np.linspace(0.0, 200e3, 80)
    stroke = force / area / YOUNG * height + force / k_machine + 1e-4  # with a seating offset
    raw = tmp_path / "machine.csv"
    write_csv(raw, ["time", "load_kN", "stroke_mm"],
              [np.arange(80.0), force / 1e3, stroke * 1e3])
    spec = {"time": {"column": "time", "unit": "s"},
            "load": {"column": "load_kN", "unit": "kN"},
            "displacement": {"column": "stroke_mm", "unit": "mm"}}
    s = import_machine_curve(raw, specimen_id="M1", test="ucs", diameter=diameter,
                             length=height, machine_stiffness=k_machine, **spec)
    c = s.curve.columns
    np.testing.assert_allclose(c["axial_stress"], force / area)
    slope = np.polyfit(c["axial_strain"], c["axial_stress"], 1)[0]
    assert slope == pytest.approx(YOUNG, rel=1e-9)
    stiff = import_machine_curve(raw, specimen_id="M1", test="ucs", diameter=diameter,
                                 length=height, **spec)
    assert np.polyfit(stiff.curve.columns["axial_strain"], c["axial_stress"], 1)[0] < \
        0.5 * YOUNG


def test_lab_import_writes_a_curve_that_a_data_set_can_use(tmp_path, monkeypatch, capsys):
    diameter_mm, height_mm = 50.0, 100.0
    area = math.pi * (diameter_mm / 1e3) ** 2 / 4
    force = np.concatenate([np.linspace(0.0, 300e3, 60), [200e3]])
    stroke = np.concatenate([force[:60] / area / YOUNG * height_mm, [1.3 * 300e3 / area
                                                                     / YOUNG * height_mm]])
    raw = tmp_path / "raw.csv"
    write_csv(raw, ["t", "F", "d"], [np.arange(61.0), force / 1e3, stroke])
    out = tmp_path / "data" / "m1.csv"
    out.parent.mkdir()
    code = run_cli(monkeypatch, ["lab", "import", raw, "--out", out, "--id", "M1",
                                 "--test", "ucs", "--time", "t:s", "--load", "F:kN",
                                 "--displacement", "d:mm", "--diameter", diameter_mm,
                                 "--length", height_mm])
    assert code == 0
    entry = yaml.safe_load(capsys.readouterr().out)
    data = {"format": "bpmpipe-lab/1", "rock": "imported",
            "units": {"stress": "Pa", "modulus": "Pa", "length": "m"}, "specimens": entry}
    (tmp_path / "data" / "rock.yaml").write_text(yaml.safe_dump(data))
    values = summarize(read_labdata(tmp_path / "data" / "rock.yaml"))["specimens"][0]["values"]
    assert values["young"][0] == pytest.approx(YOUNG, rel=1e-6)
    assert values["ucs"][0] == pytest.approx(300e3 / area, rel=1e-9)



@pytest.mark.parametrize(("quantity", "value", "triaxial"), [
    ("diameter", -0.05, False), ("length", 0.0, False), ("machine_stiffness", -1.0, False),
    ("confining", None, True)])
def test_the_importer_names_the_bad_quantity_not_a_command_line_option(tmp_path, quantity,
                                                                        value, triaxial):
    raw = tmp_path / "raw.csv"
    write_csv(raw, ["t", "F", "d"], [np.arange(5.0), np.arange(5.0), np.arange(5.0)])
    given = {"diameter": 0.05, "length": 0.1, "machine_stiffness": math.inf,
             "confining": None, quantity: value}
    with pytest.raises(InputError) as caught:
        import_machine_curve(raw, specimen_id="M1", test="triaxial" if triaxial else "ucs",
                             time={"column": "t", "unit": "s"},
                             load={"column": "F", "unit": "kN"},
                             displacement={"column": "d", "unit": "mm"}, **given)
    assert caught.value.parameter == quantity
    assert str(caught.value).startswith(f"{quantity} = ") and "--" not in str(caught.value)


def test_lab_import_names_the_option_and_the_value_as_given(tmp_path, monkeypatch, capsys):
    raw = tmp_path / "raw.csv"
    write_csv(raw, ["t", "F", "d"], [np.arange(5.0), np.arange(5.0), np.arange(5.0)])
    out = tmp_path / "m1.csv"
    code = run_cli(monkeypatch, ["lab", "import", raw, "--out", out, "--id", "M1", "--test",
                                 "ucs", "--time", "t:s", "--load", "F:kN", "--displacement",
                                 "d:mm", "--diameter", "-50", "--length", "100"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["bpmpipe lab: error: --diameter = -50 is not allowed: must be > 0"]
    assert not out.exists()

# --- lab show ---------------------------------------------------------------------------
def test_pooled_mean_and_sd_are_those_of_the_union_of_the_replicates():
    rng = np.random.default_rng(1)
    a, b = rng.normal(10, 2, 7), rng.normal(13, 1, 4)
    entries = [(Value(a.mean(), a.std(ddof=1)), 7), (Value(b.mean(), b.std(ddof=1)), 4),
               (Value(12.0), 1)]
    union = np.concatenate([a, b, [12.0]])
    mean, sd, n = pooled(entries)
    assert (mean, sd, n) == (pytest.approx(union.mean()), pytest.approx(union.std(ddof=1)), 12)
    assert pooled([(Value(1.0, 0.1), None), (Value(2.0), 1)])[1] is None


def test_lab_show_prints_every_specimen_and_the_mean_per_test_type(tmp_path, monkeypatch,
                                                                    capsys):
    path = dataset(tmp_path)
    assert run_cli(monkeypatch, ["lab", "show", path, "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    ids = [s["id"] for s in shown["specimens"]]
    assert ids == ["U1", "U2", "T10", "B1"]
    u1 = shown["specimens"][0]
    assert u1["values"]["young"][0] == pytest.approx(YOUNG, rel=1e-6)
    assert u1["values"]["poisson"][0] == pytest.approx(NU, rel=1e-6)
    # 60 samples: no window of 2 % of the peak holds five, and lab show says so
    assert u1["curve"]["sigma_cc_pa"] is None
    assert "closure window" in u1["not_determinable"]["sigma_cc_pa"]
    ucs = next(g for g in shown["groups"] if g["test"] == "ucs" and g["quantity"] == "ucs")
    assert ucs["mean"] == pytest.approx(160e6) and ucs["n"] == 2
    assert ucs["sd"] == pytest.approx(np.std([150e6, 170e6], ddof=1))
    env = shown["envelope"]
    # two points: sigma_1 = 160 + k * sigma_3 through (0, 160) and (10, 250)
    k = (250 - 160) / 10
    assert env["passive_ratio"] == pytest.approx(k)
    assert env["friction_angle_deg"] == pytest.approx(math.degrees(math.asin((k - 1) / (k + 1))))
    assert run_cli(monkeypatch, ["lab", "show", LDB]) == 0
    text = capsys.readouterr().out
    assert "UCS 200 ± 22 MPa" in text and "BTS 9.3 ± 1.3 MPa" in text
    assert "E 69 ± 5.8 GPa" in text and "nu 0.26 ± 0.04" in text


def test_round_trip_keeps_an_empty_source(tmp_path):
    data = LabData(rock="r", specimens=read_labdata(LDB).specimens)
    write_labdata(data, tmp_path / "r.yaml")
    assert read_labdata(tmp_path / "r.yaml") == data
