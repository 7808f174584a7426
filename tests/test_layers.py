"""The package's layers: imports run downward only, Drake systems live in systems/ and above, and
the public names of ``adagrasp_drake`` resolve lazily."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import adagrasp_drake

PACKAGE = Path(adagrasp_drake.__file__).resolve().parent
LAYERS = {"objects": 1, "robot": 2, "grasp": 3, "sensing": 3, "control": 4, "systems": 5,
          "sim": 6, "campaign": 7}
"""Rank of each subpackage: a module imports only lower ranks (or its own subpackage); grasp and
sensing are peers that import neither each other. The top-level modules: ``paths``, ``files``,
``manifest`` and the package itself are the base (rank 0), ``cli`` is on top (rank 8)."""
TOP = {"cli": 8}
DRAKE_SYSTEMS = {"LeafSystem", "DiagramBuilder", "Simulator", "Diagram"}
"""What only systems/ and the layers above may build or run."""


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(("adagrasp_drake",) + parts), path


def _rank(module: str) -> tuple[int, str]:
    """(rank, subpackage) of a dotted module name of this package."""
    parts = module.split(".")[1:]
    if not parts:
        return 0, ""
    if parts[0] in LAYERS:
        return LAYERS[parts[0]], parts[0]
    return TOP.get(parts[0], 0), parts[0]


def _imports(path: Path):
    """(line, imported module, names) of every import in the file, at any depth."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, ()
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = tuple(alias.name for alias in node.names)
            yield node.lineno, node.module, names
            for name in names:  # ``from adagrasp_drake.grasp import maps`` imports a module
                yield node.lineno, f"{node.module}.{name}", ()


MODULES = dict(_modules())


def test_every_import_of_the_package_runs_downward():
    upward = []
    for module, path in MODULES.items():
        rank, package = _rank(module)
        if module == "adagrasp_drake":
            continue  # the lazy face names every layer but imports none of them
        for line, imported, _ in _imports(path):
            if imported not in MODULES or imported == "adagrasp_drake":
                continue
            their_rank, their_package = _rank(imported)
            if their_package == package and package in LAYERS:
                continue
            if their_rank >= rank:
                upward.append(f"{path.relative_to(PACKAGE)}:{line} imports {imported}")
    assert not upward, "imports that do not run downward:\n" + "\n".join(upward)


def test_no_drake_system_diagram_or_simulator_below_the_systems_layer():
    found = []
    for module, path in MODULES.items():
        rank, _ = _rank(module)
        if rank >= LAYERS["systems"] or module == "adagrasp_drake":
            continue
        for line, imported, names in _imports(path):
            if imported.startswith("pydrake.systems") and DRAKE_SYSTEMS & set(names):
                found.append(f"{path.relative_to(PACKAGE)}:{line} imports "
                             f"{', '.join(sorted(DRAKE_SYSTEMS & set(names)))}")
    assert not found, "\n".join(found)


def test_systems_never_import_the_simulation_or_the_campaigns():
    for module, path in MODULES.items():
        if _rank(module)[1] != "systems":
            continue
        for line, imported, _ in _imports(path):
            assert not imported.startswith(("adagrasp_drake.sim", "adagrasp_drake.campaign")), (
                f"{path.relative_to(PACKAGE)}:{line} imports {imported}")


def test_every_subpackage_says_what_lives_there_and_what_it_may_import():
    for package in LAYERS:
        doc = ast.get_docstring(ast.parse((PACKAGE / package / "__init__.py").read_text()))
        assert doc and "import" in doc.lower(), package


def test_no_module_is_over_600_lines():
    long = {str(p.relative_to(PACKAGE)): n for p in MODULES.values()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > 600}
    assert not long, long


@pytest.mark.parametrize("name", sorted(adagrasp_drake.__all__))
def test_each_public_name_resolves(name):
    value = getattr(adagrasp_drake, name)
    module, _, attribute = adagrasp_drake._PUBLIC[name].rpartition(":")
    assert value is getattr(__import__(module, fromlist=[attribute]), attribute)


def test_an_unknown_name_is_an_attribute_error_naming_it():
    with pytest.raises(AttributeError, match="no_such_name"):
        adagrasp_drake.no_such_name  # noqa: B018


def test_importing_the_package_imports_no_layer_and_no_drake():
    code = ("import sys, adagrasp_drake; "
            "print(sorted(m for m in sys.modules if m.startswith(('pydrake', 'adagrasp_drake.'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
