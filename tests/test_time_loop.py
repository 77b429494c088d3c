"""One time loop: every test and genesis steps through ``Model.step`` and extends it
only through boundaries (bpmpipe.dem.hooks), never by replacing a method of the model
or writing its private attributes from outside; the virtual tests share one loading
driver.  Checked on the source itself, so a new module cannot quietly break the rule."""

import ast
from pathlib import Path

import numpy as np

import bpmpipe
from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.hooks import Boundary
from bpmpipe.dem.model import Laws, Model
from bpmpipe.dem.state import Particles

SRC = Path(bpmpipe.__file__).parent
#: methods of a model that nothing may assign to (``step`` is also a break log's field,
#: so it is checked on owners named like a model)
MODEL_METHODS = {"compute_forces", "rebuild", "estimate_critical_timestep", "add_boundary",
                 "remove_boundary"}


def modules():
    return sorted(SRC.rglob("*.py"))


def stored_attributes(tree):
    """(line, owner source, attribute) of every attribute assignment."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            yield node.lineno, ast.unparse(node.value), node.attr


def test_no_module_replaces_a_model_method_or_writes_a_private_attribute_from_outside():
    offences = []
    for path in modules():
        tree = ast.parse(path.read_text())
        for line, owner, attr in stored_attributes(tree):
            if attr in MODEL_METHODS or (attr == "step" and owner.endswith("model")):
                offences.append(f"{path.relative_to(SRC)}:{line} assigns {owner}.{attr}")
            if attr.startswith("_") and owner not in ("self", "cls"):
                offences.append(f"{path.relative_to(SRC)}:{line} writes {owner}.{attr}")
    assert not offences, "\n".join(offences)


def calls_of(path, name):
    tree = ast.parse(path.read_text())
    return [node for node in ast.walk(tree) if isinstance(node, ast.Call)
            and getattr(node.func, "id", getattr(node.func, "attr", None)) == name]


def test_the_integrator_is_called_by_the_model_alone():
    callers = [path.relative_to(SRC).as_posix() for path in modules()
               if calls_of(path, "leapfrog")]
    assert callers == ["dem/model.py"]


def test_every_virtual_test_runs_its_loading_through_the_one_driver():
    for name in ("ucs", "bts", "triaxial"):
        assert calls_of(SRC / "lab" / f"{name}.py", "run_loading"), name


class Recorder(Boundary):
    """Records when the model calls it and pushes particle 0 along x."""

    def __init__(self, log, name, push=0.0):
        self.log = log
        self.name = name
        self.push = push

    def forces(self, model):
        self.log.append((self.name, "forces", model.step_count))
        model.particles.force[0, 0] += self.push

    def after_integrate(self, model):
        self.log.append((self.name, "after", model.step_count))
        return 0.0


def lone_ball_model():
    p = Particles.from_spheres(np.zeros((1, 3)), np.array([1e-3]), 2650.0)
    laws = Laws(1e9, 2.5, 1.0, 1.0, 0.5, 1e9, 2.5, 0.5, 0.0)
    return Model(p, BondedPairs.install([], [], p.pos, p.radius, p.gid, 1e6, 1e6), laws, dt=1e-6)


def test_boundaries_act_in_order_each_step_and_their_forces_move_the_particles():
    model = lone_ball_model()
    log = []
    model.add_boundary(Recorder(log, "a", push=1e-3))
    model.add_boundary(Recorder(log, "b"))
    model.step(2)
    assert log == [("a", "forces", 0), ("b", "forces", 0), ("a", "after", 0),
                   ("b", "after", 0), ("a", "forces", 1), ("b", "forces", 1),
                   ("a", "after", 1), ("b", "after", 1)]
    # leapfrog from rest, no damping: v = n F dt / m, x = F dt^2 / m (1 + 2)
    p = model.particles
    np.testing.assert_allclose(p.vel[0, 0], 2 * 1e-3 * 1e-6 / p.mass[0], rtol=1e-12)
    np.testing.assert_allclose(p.pos[0, 0], 3 * 1e-3 * 1e-12 / p.mass[0], rtol=1e-12)


def test_a_removed_boundary_no_longer_acts():
    model = lone_ball_model()
    log = []
    boundary = Recorder(log, "a")
    model.add_boundary(boundary)
    model.step()
    model.remove_boundary(boundary)
    model.step()
    assert [entry[2] for entry in log] == [0, 0]
