"""YAML files: numbers as scientists write them (2e8), and errors that name the file."""

from pathlib import Path

import pytest
import yaml

from bpmpipe import params
from bpmpipe.data.yamlio import YamlLoader, load_yaml
from bpmpipe.errors import FileInputError


@pytest.mark.parametrize(("text", "value"), [
    ("2e8", 2e8), ("1E-7", 1e-7), (".5e3", 500.0), ("-2e8", -2e8), ("+1e3", 1e3),
    ("0.5E3", 500.0), ("1.5e+3", 1500.0), ("-.5", -0.5), ("3.", 3.0), ("1_000.5", 1000.5),
    (".inf", float("inf")), ("-.Inf", float("-inf")),
])
def test_floats_in_every_usual_spelling(text, value):
    got = load_yaml(f"x: {text}")["x"]
    assert isinstance(got, float)
    assert got == value


@pytest.mark.parametrize(("text", "value"), [
    ("12", 12), ("1_000", 1000), ("0x10", 16), ("true", True), ("null", None),
    ("1e", "1e"), ("e8", "e8"), ("2e8x", "2e8x"), ("1.2.3", "1.2.3"), ("v1", "v1"),
])
def test_everything_else_resolves_as_before(text, value):
    got = load_yaml(f"x: {text}")["x"]
    assert got == value and type(got) is type(value)


def test_nan_and_quoted_numbers():
    tree = load_yaml("a: .nan\nb: '2e8'\n")
    assert tree["a"] != tree["a"]
    assert tree["b"] == "2e8"


def test_safe_loader_itself_is_untouched():
    assert yaml.safe_load("x: 2e8")["x"] == "2e8"
    assert issubclass(YamlLoader, yaml.SafeLoader)
    with pytest.raises(yaml.constructor.ConstructorError):
        load_yaml("x: !!python/object:os.system {}")


def test_path_stream_and_role(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("bond:\n  tensile_strength: 2e8\n")
    assert load_yaml(path) == {"bond": {"tensile_strength": 2e8}}
    with path.open() as fh:
        assert load_yaml(fh) == {"bond": {"tensile_strength": 2e8}}
    with pytest.raises(FileNotFoundError):
        load_yaml(tmp_path / "none.yaml")
    with pytest.raises(FileInputError, match=r"^lab data file = .*none\.yaml'"):
        load_yaml(tmp_path / "none.yaml", role="lab data file")
    path.write_text("a: [1, 2\n")
    with pytest.raises(FileInputError, match="not valid YAML"):
        load_yaml(path, role="lab data file")


def test_config_file_numbers_with_exponents(tmp_path):
    path = tmp_path / "config.yaml"
    path.write_text("bond:\n  tensile_strength: 2e8\n  effective_modulus: 6.2E10\n"
                    "test:\n  strain_per_step: 1E-7\ndesign: {ignored: yes}\n")
    base = params.load_config_sections(path)
    assert base == {"bond.tensile_strength": 2e8, "bond.effective_modulus": 6.2e10,
                    "test.strain_per_step": 1e-7}
    p = params.resolve(base=base)
    assert p["bond.tensile_strength"] == 2e8


@pytest.mark.parametrize(("content", "reason"), [
    (None, "No such file"),
    ("bond: [1, 2\n", "not valid YAML"),
    ("- 1\n- 2\n", "top level must be a mapping"),
])
def test_config_file_errors_name_the_file_not_a_flag(tmp_path, content, reason):
    path = tmp_path / "config.yaml"
    if content is not None:
        path.write_text(content)
    with pytest.raises(FileInputError) as info:
        params.load_config_sections(str(path))
    message = str(info.value)
    assert message.startswith(f"config file = {str(path)!r}: ")
    assert reason in message
    assert "--config" not in message
    assert info.value.parameter == "config file" and Path(info.value.path) == path
