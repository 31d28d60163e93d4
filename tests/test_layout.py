"""The package's layout shows its design: imports follow the flow of a run through the
subpackages (dynamics -> robots -> controllers -> sim -> paper -> studies -> cli; plots
and viz draw what they are given and import nothing of sim or studies, so they sit low
in the order), no import cycle (lazy imports included), no module over 400 lines, models
that never parse files, and no reference to a document the repository does not have."""

import ast
import re
from pathlib import Path

import pytest

import adsmc

PACKAGE = Path(adsmc.__file__).resolve().parent
ROOT = PACKAGE.parent

#: each group may import from its own and the earlier groups only
LAYERS = [
    ("adsmc.errors",),
    ("adsmc.checks",),
    ("adsmc.io", "adsmc.interrupts", "adsmc.native", "adsmc.optional", "adsmc.resources"),
    ("adsmc.dynamics",),
    ("adsmc.robots",),
    ("adsmc.controllers",),
    ("adsmc.plots", "adsmc.viz"),
    ("adsmc.sim",),
    ("adsmc.paper",),
    ("adsmc.studies", "adsmc.testing"),
    ("adsmc.cli",),
]


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(path): path for path in PACKAGE.rglob("*.py")}


def resolved_imports(name: str, source: str | None = None) -> set:
    """Every module ``name`` (its ``source``, by default its file's) imports, anywhere in
    its code (functions included), relative imports resolved: ``from ..robots import
    load`` gives adsmc.robots and adsmc.robots.load."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    source = path.read_text(encoding="utf-8") if source is None else source
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return found


def imports_of(name: str) -> set:
    """The adsmc modules ``name`` imports."""
    return {target for target in resolved_imports(name) if target in MODULES and target != name}


def edges_of(name: str) -> set:
    """What importing ``name`` runs: each imported module and its packages' __init__,
    except the packages ``name`` itself is inside (they are already being imported)."""
    edges = set()
    for target in imports_of(name):
        parts = target.split(".")
        for i in range(1, len(parts) + 1):
            ancestor = ".".join(parts[:i])
            if not (name == ancestor or name.startswith(ancestor + ".")):
                edges.add(ancestor)
    return edges


def layer_of(name: str) -> int:
    for index, group in enumerate(LAYERS):
        if any(name == top or name.startswith(top + ".") for top in group):
            return index
    raise AssertionError(f"{name} is in no layer of tests/test_layout.py")


def test_every_module_is_placed_in_a_layer():
    for name in MODULES:
        if name != "adsmc":
            layer_of(name)


@pytest.mark.parametrize("name", sorted(name for name in MODULES if name != "adsmc"))
def test_data_flows_one_way(name):
    upward = sorted(target for target in imports_of(name) if target != "adsmc" and layer_of(target) > layer_of(name))
    assert not upward, f"{name} imports the later {upward}"


def test_no_import_cycle_lazy_imports_included():
    graph = {name: edges_of(name) for name in MODULES}
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for target in sorted(graph[node]):
            if state.get(target) == "open":
                cycle = stack[stack.index(target):] + [target]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if target not in state:
                visit(target)
        stack.pop()
        state[node] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name)


def test_no_module_over_400_lines():
    long = {name: n for name, path in MODULES.items() if (n := len(path.read_text(encoding="utf-8").splitlines())) > 400}
    assert not long


READERS = ("tomllib", "tomli", "xml", "json", "csv", "pickle", "adsmc.robots", "adsmc.io")


def file_access(name: str, source: str | None = None) -> list:
    """What in module ``name`` reads files: imports of readers, robot loading or output,
    and calls that open files."""
    source = MODULES[name].read_text(encoding="utf-8") if source is None else source
    found = [m for m in resolved_imports(name, source) if any(m == r or m.startswith(r + ".") for r in READERS)]
    return found + re.findall(r"\bopen\(|read_text|read_bytes|loadtxt|np\.load\b|genfromtxt", source)


def test_models_never_parse_files():
    """The dynamics and the paper's model import no file reader, no robot loading and no
    output module, and open nothing themselves."""
    models = [name for name in MODULES if name.startswith("adsmc.dynamics") or name in ("adsmc.paper.model", "adsmc.paper.tables")]
    assert len(models) == 5
    for name in models:
        assert not file_access(name), name


@pytest.mark.parametrize("source", ["from ..robots.robot_file import read_robot_file\n", "from .. import robots\n",
                                    "import tomllib\n", "text = path.read_text()\n"])
def test_the_model_check_sees_each_way_of_reading_a_file(source):
    """The check above is not blind to the way the paper's model once read its Table 1."""
    assert file_access("adsmc.paper.model", source)


#: the public names of the release before this layout: each is still importable from adsmc
EARLIER_NAMES = (
    "ADSMC AdsmcError ClassicSMC ComputedTorque Controller Disturbance Dynamics Friction GainError InputError "
    "MissingDependencyError ModelError MultiSine NotPositiveDefiniteError OutputError PaperTwoDof Quintic Reference "
    "Result RobotDynamics RobotFileError RobotNotFoundError Sensor SimulationError Sinusoid Spline Study StudyError "
    "SweepResult TrajectoryError UnknownRobotError bundled_robots load_robot paper_disturbance simulate sweep"
).split()


def test_every_public_name_is_importable_from_adsmc():
    for name in adsmc.__all__:
        assert getattr(adsmc, name) is not None
    assert adsmc.__all__ == sorted(adsmc.__all__)
    assert set(EARLIER_NAMES) <= set(adsmc.__all__)


def repository_text_files():
    for path in ROOT.rglob("*"):
        if path.is_file() and path.suffix in (".py", ".md", ".toml", ".urdf", ".txt", ".cfg") and not any(
                part.startswith(".") or part in ("build", "dist", "__pycache__") for part in path.relative_to(ROOT).parts):
            yield path


def test_no_reference_to_a_document_the_repository_does_not_have():
    pattern = re.compile(r"GUIDE|the issue'?s?\b|§")
    found = [f"{path.relative_to(ROOT)}:{i}" for path in repository_text_files()
             for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
             if pattern.search(line) and path.name != "test_layout.py"]
    assert not found


def test_the_paper_notes_exist_with_every_section_cited():
    """Every citation of docs/paper-notes.md names a section it has."""
    notes = (ROOT / "docs" / "paper-notes.md").read_text(encoding="utf-8")
    sections = {line.lstrip("#").strip() for line in notes.splitlines() if line.startswith("#")}
    cited = set()
    for path in repository_text_files():
        text = re.sub(r"\s+", " ", path.read_text(encoding="utf-8"))
        cited.update(re.findall(r'paper-notes\.md(?:\]\([^)]*\))?,? "([^"]+)"', text))
    assert cited, "nothing cites docs/paper-notes.md by section"
    assert cited <= sections, f"cited sections that do not exist: {sorted(cited - sections)}"


def public_callables():
    import adsmc.viz

    yield from (adsmc.load_robot, adsmc.bundled_robots, adsmc.simulate, adsmc.sweep, adsmc.paper_scenario,
                adsmc.robot_scenario, adsmc.paper_disturbance, adsmc.viz.export_html)
    yield from (adsmc.Scenario.run, adsmc.Scenario.controller, adsmc.Result.metrics, adsmc.Study.from_file,
                adsmc.Controller.compute, adsmc.Controller.evaluate, adsmc.ADSMC.compute, adsmc.Reference.sample,
                adsmc.RobotDynamics.with_payload, adsmc.RobotDynamics.with_inertials, adsmc.PaperTwoDof.m11)
    yield from (getattr(adsmc.Dynamics, name) for name in ("mass_matrix", "nonlinear_effects", "gravity", "coriolis_matrix",
                                                            "inverse_dynamics", "forward_dynamics", "difference", "integrate"))


@pytest.mark.parametrize("function", list(public_callables()), ids=lambda f: f.__qualname__)
def test_the_public_api_documents_what_it_returns(function):
    import inspect

    doc = inspect.getdoc(function)
    assert "Returns\n-------" in doc, function.__qualname__


@pytest.mark.parametrize("kind", ["ADSMC", "ClassicSMC", "ComputedTorque", "PaperTwoDof", "Scenario", "Sensor", "Study",
                                  "Sinusoid", "RigidBodyPlant"])
def test_the_public_classes_document_what_they_refuse(kind):
    import inspect

    assert "Raises\n------" in inspect.getdoc(getattr(adsmc, kind)), kind
