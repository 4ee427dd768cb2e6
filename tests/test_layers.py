"""The architecture of docs/architecture.md, checked on the source: layers, Spot, cycles, size.

Every import statement of both packages (module level, inside functions, and under
``TYPE_CHECKING``) is read with :mod:`ast`; ``from X import Y`` counts as an import
of the module ``X.Y`` when that is a module, else of ``X``.  Importing a module
also runs its parent packages' ``__init__``; that implicit step is not an edge here
(every package's ``__init__`` imports its own modules, which import nothing back).
"""

import ast
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("abstraction", "ltlsyn")
MAX_LINES = 500

#: What each part of the code may import from the two packages (prefixes), besides itself.
#: Anything not listed is forbidden; docs/architecture.md draws the same table.
ALLOWED = {
    "abstraction": (),
    "abstraction.exceptions": (),
    "abstraction.geometry": ("abstraction.exceptions",),
    "abstraction.dynamics": ("abstraction.exceptions",),
    "abstraction.partition": ("abstraction.exceptions", "abstraction.geometry"),
    "abstraction.certify": (
        "abstraction.exceptions",
        "abstraction.geometry",
        "abstraction.dynamics",
        "abstraction.partition",
    ),
    "ltlsyn.exceptions": ("abstraction.exceptions",),
    "ltlsyn.status": (),
    "ltlsyn.expressions": ("ltlsyn.exceptions",),  # the expression language: numpy only
    "ltlsyn.runtime": ("ltlsyn.exceptions", "ltlsyn.expressions"),  # numpy only
    "ltlsyn.certificate": ("ltlsyn.exceptions", "ltlsyn.runtime"),
    "ltlsyn.options": ("ltlsyn.exceptions",),
    "ltlsyn.logic": ("ltlsyn.exceptions",),
    "ltlsyn.problem": ("abstraction", "ltlsyn.exceptions", "ltlsyn.options", "ltlsyn.logic"),
    "ltlsyn.planning": (
        "abstraction",
        "ltlsyn.exceptions",
        "ltlsyn.options",
        "ltlsyn.logic",
        "ltlsyn.problem",
    ),
    "ltlsyn.execution": (
        "abstraction",
        "ltlsyn.exceptions",
        "ltlsyn.options",
        "ltlsyn.planning",
        "ltlsyn.runtime",
    ),
    "ltlsyn.monitor": ("ltlsyn.exceptions",),
    "ltlsyn.verification": (
        "abstraction",
        "ltlsyn.exceptions",
        "ltlsyn.status",
        "ltlsyn.logic",
        "ltlsyn.problem",
        "ltlsyn.planning",
        "ltlsyn.execution",
        "ltlsyn.monitor",
    ),
    "ltlsyn.run_setup": (
        "abstraction",
        "ltlsyn.exceptions",
        "ltlsyn.options",
        "ltlsyn.problem",
        "ltlsyn.execution",
    ),
    "ltlsyn.figures": ("abstraction", "ltlsyn.problem", "ltlsyn.execution"),  # matplotlib
    "ltlsyn.solution": (
        "abstraction",
        "ltlsyn.status",
        "ltlsyn.figures",
        "ltlsyn.logic",
        "ltlsyn.problem",
        "ltlsyn.planning",
        "ltlsyn.execution",
        "ltlsyn.verification",
    ),
    "ltlsyn.pipeline": (
        "abstraction",
        "ltlsyn.exceptions",
        "ltlsyn.status",
        "ltlsyn.options",
        "ltlsyn.logic",
        "ltlsyn.problem",
        "ltlsyn.planning",
        "ltlsyn.execution",
        "ltlsyn.monitor",
        "ltlsyn.verification",
        "ltlsyn.solution",
        "ltlsyn.run_setup",
    ),
    "ltlsyn.io": (
        "abstraction",
        "ltlsyn.exceptions",
        "ltlsyn.status",
        "ltlsyn.options",
        "ltlsyn.logic",
        "ltlsyn.problem",
        "ltlsyn.planning",
        "ltlsyn.execution",
        "ltlsyn.monitor",
        "ltlsyn.verification",
        "ltlsyn.solution",
        "ltlsyn.run_setup",
        "ltlsyn.pipeline",
        "ltlsyn.runtime",
        "ltlsyn.expressions",
        "ltlsyn.figures",
    ),
    "ltlsyn.cli": ("abstraction", "ltlsyn"),
    "ltlsyn.__main__": ("ltlsyn.cli",),
    "ltlsyn": ("abstraction", "ltlsyn"),  # the public API: the top-level __init__
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {
    _module_name(p): p
    for package in PACKAGES
    for p in sorted((ROOT / package).rglob("*.py"))
    if "__pycache__" not in p.parts
}


def _imports(path: Path) -> set[str]:
    """Every module (of any package) imported anywhere in the file."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                child = f"{node.module}.{alias.name}"
                found.add(child if child in MODULES else node.module)
    return found


IMPORTS = {name: _imports(path) for name, path in MODULES.items()}


def _part(module: str) -> str:
    """The entry of :data:`ALLOWED` a module belongs to (the longest matching prefix)."""
    best = max((key for key in ALLOWED if module == key or module.startswith(key + ".")), key=len)
    return best


def _inside(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def test_every_module_belongs_to_a_listed_part():
    assert len(MODULES) > 60
    for module in MODULES:
        assert _part(module), module


def test_abstraction_never_imports_ltlsyn():
    offenders = {
        m: sorted(i for i in imps if _inside(i, "ltlsyn"))
        for m, imps in IMPORTS.items()
        if _inside(m, "abstraction")
    }
    assert {m: i for m, i in offenders.items() if i} == {}


def test_only_the_spot_package_imports_spot():
    importers = sorted(m for m, imps in IMPORTS.items() if any(_inside(i, "spot") for i in imps))
    assert importers, "nothing imports spot: the check looks at the wrong files"
    assert [m for m in importers if not _inside(m, "ltlsyn.logic.spot")] == []


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_respect_the_layers(module):
    part = _part(module)
    allowed = (part, *ALLOWED[part])
    ours = [i for i in IMPORTS[module] if any(_inside(i, p) for p in PACKAGES)]
    bad = sorted(i for i in ours if not any(_inside(i, a) for a in allowed))
    assert bad == [], f"{module} ({part}) may import only {allowed}"


def test_no_import_cycle_between_modules():
    graph = nx.DiGraph()
    graph.add_nodes_from(MODULES)
    graph.add_edges_from(
        (m, i) for m, imps in IMPORTS.items() for i in imps if i in MODULES and i != m
    )
    cycles = [sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1]
    assert cycles == []


def test_the_cycle_check_sees_a_cycle():
    graph = nx.DiGraph([("a", "b"), ("b", "a")])
    assert [c for c in nx.strongly_connected_components(graph) if len(c) > 1] == [{"a", "b"}]


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_source_file_is_longer_than_the_limit(module):
    lines = MODULES[module].read_text().count("\n")
    assert lines <= MAX_LINES, f"{MODULES[module]} has {lines} lines; split it along a concept"
