"""The package has no import circles and every module imports on its own.

The graph holds every bpmpipe-internal import, at module level and inside functions (a
deferred import still ties two modules together), read from the source with
:mod:`ast`; an edge goes to the module named, so importing a name from a package's
``__init__`` is an edge to the package.  A circle is reported as its strongly
connected component with one cycle through it.
"""

import ast
import json
import subprocess
import sys
from pathlib import Path

import bpmpipe

SOURCE = Path(bpmpipe.__file__).resolve().parent
#: modules that run a command when imported (``python -m``), not imported here
ENTRY_POINTS = {"bpmpipe.__main__", "bpmpipe.campaign.__main__"}


def module_files():
    """Dotted module name -> source file, for every module of the package."""
    modules = {}
    for path in sorted(SOURCE.rglob("*.py")):
        parts = ("bpmpipe",) + path.relative_to(SOURCE).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = path
    return modules


def _absolute(name, level, module, is_package):
    """The absolute dotted name of ``from <level dots><name> import``."""
    if not level:
        return name
    base = module.split(".")
    base = base[:len(base) - level + (1 if is_package else 0)]
    return ".".join(base + ([name] if name else []))


def imported_modules(module, path, modules):
    """The bpmpipe modules that ``module`` imports anywhere in its source."""
    tree = ast.parse(path.read_text(), str(path))
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            source = _absolute(node.module, node.level, module, is_package)
            for alias in node.names:
                submodule = f"{source}.{alias.name}"
                found.add(submodule if submodule in modules else source)
    return {name for name in found if name in modules and name != module}


def import_graph():
    modules = module_files()
    return {name: imported_modules(name, path, modules) for name, path in modules.items()}


def circles(graph):
    """Strongly connected components of more than one module (Tarjan), each with one
    cycle through its first module, as lists ``[a, b, ..., a]``."""
    index, low, stack, on_stack, components = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph[node]):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(component)

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return [_cycle_within(graph, sorted(component)) for component in components]


def _cycle_within(graph, component):
    """A shortest path from the component's first module back to itself."""
    start, members = component[0], set(component)
    previous, frontier = {start: None}, [start]
    while frontier:
        following = []
        for node in frontier:
            for target in sorted(graph[node] & members):
                if target == start:
                    path = [node]
                    while previous[path[-1]] is not None:
                        path.append(previous[path[-1]])
                    return path[::-1] + [start]
                if target not in previous:
                    previous[target] = node
                    following.append(target)
        frontier = following
    raise AssertionError(f"no cycle in the component {component}")


def test_the_cycle_finder_finds_every_circle_and_only_circles():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a", "e"}, "e": {"d"}, "f": {"a"}}
    assert sorted(circles(graph)) == [["a", "b", "c", "a"], ["d", "e", "d"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_deferred_and_relative_imports():
    graph = import_graph()
    assert "bpmpipe.cli.lab" in graph["bpmpipe.cli.main"]
    # bpmpipe.cli.lab imports bpmpipe.lab.ucs inside cmd_ucs only
    assert "bpmpipe.lab.ucs" in graph["bpmpipe.cli.lab"]
    assert "bpmpipe.params" in graph["bpmpipe.cli.options"]


def test_no_module_imports_itself_back_through_others():
    found = circles(import_graph())
    assert not found, "import circles:\n" + "\n".join(" -> ".join(c) for c in found)


#: imports each module named in argv in an interpreter without any bpmpipe module
#: loaded before it; prints {module: error} for those that fail
IMPORT_ONE_BY_ONE = """
import importlib, json, sys, traceback
failed = {}
for name in sys.argv[1:]:
    for loaded in [m for m in sys.modules if m == "bpmpipe" or m.startswith("bpmpipe.")]:
        del sys.modules[loaded]
    try:
        importlib.import_module(name)
    except Exception:
        failed[name] = traceback.format_exc(limit=-3)
print(json.dumps(failed))
"""


def test_every_module_imports_on_its_own():
    names = sorted(set(module_files()) - ENTRY_POINTS)
    done = subprocess.run([sys.executable, "-c", IMPORT_ONE_BY_ONE, *names],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    failed = json.loads(done.stdout.splitlines()[-1])
    assert not failed, "\n".join(f"{name}:\n{error}" for name, error in failed.items())
