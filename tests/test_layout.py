"""The package's shape (README "Layout"): its folders are the pipeline's stages, each importing
only itself and earlier stages, with no import circle anywhere. Every import counts, also those
inside functions and under TYPE_CHECKING: a lazy import is still an arrow."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "shoulder_mj"

STAGES = ("errors", "names", "choices", "io", "model", "kinematics", "dynamics", "forward",
          "export", "view", "workflows", "envs", "cli")
"""Earliest first; the top-level ``__init__`` (the public API, names loaded on first use) comes
after all of them."""

MAX_MODULES_PER_FOLDER = 12


def module_name(path: Path, package: Path = PACKAGE) -> str:
    parts = list(path.relative_to(package.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules(package: Path = PACKAGE) -> dict[str, Path]:
    return {module_name(p, package): p for p in package.rglob("*.py") if "assets" not in p.parts}


def imported(path: Path, known: set[str], package_root: Path = PACKAGE) -> set[str]:
    """The package's modules that ``path`` imports (absolute or relative, anywhere in it)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = module_name(path, package_root).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{a.name}" for a in node.names)
    return {m for m in found if m in known and m != module_name(path, package_root)}


def stage_of(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:
        return len(STAGES)  # the public API at the top
    return STAGES.index(parts[1])


def import_graph(package: Path = PACKAGE) -> dict[str, set[str]]:
    mods = modules(package)
    return {m: imported(p, set(mods), package) for m, p in mods.items()}


def backward_imports(graph: dict[str, set[str]]) -> list[str]:
    return sorted(f"{m} -> {d}" for m, deps in graph.items() for d in deps
                  if stage_of(d) > stage_of(m))


def import_circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return circles


def test_every_module_is_in_a_stage():
    unknown = [m for m in modules() if m.count(".") >= 1 and m.split(".")[1] not in STAGES]
    assert not unknown, f"modules outside the stages {STAGES}: {unknown}"


def test_no_stage_imports_a_later_one():
    backwards = backward_imports(import_graph())
    assert not backwards, "imports that run back up the stages:\n" + "\n".join(backwards)


def test_no_import_circle():
    circles = import_circles(import_graph())
    assert not circles, f"import circles: {circles}"


@pytest.mark.parametrize("folder", sorted({p.parent for p in modules().values()}),
                         ids=lambda p: p.name)
def test_folders_stay_small(folder: Path):
    count = len([p for p in folder.glob("*.py") if p.name != "__init__.py"])
    assert count <= MAX_MODULES_PER_FOLDER, f"{folder.name}/ has {count} modules"


def test_each_stage_says_what_it_owns_and_may_import():
    for stage in STAGES[STAGES.index("io"):]:  # the folders
        doc = ast.get_docstring(ast.parse((PACKAGE / stage / "__init__.py").read_text()))
        assert doc and "import" in doc, f"{stage}/__init__.py: no docstring naming its imports"


def test_the_walk_sees_lazy_backward_imports_and_circles(tmp_path: Path):
    """The checker itself, on a small package: a function-level import of a later stage, a
    relative circle between two modules of one stage."""
    root = tmp_path / "shoulder_mj"
    for folder in ("io", "model"):
        (root / folder).mkdir(parents=True)
        (root / folder / "__init__.py").write_text("")
    (root / "__init__.py").write_text("")
    (root / "io" / "storage.py").write_text(
        "def f():\n    from shoulder_mj.model.definition import load_model\n")
    (root / "model" / "definition.py").write_text("from .skeleton import Skeleton\n")
    (root / "model" / "skeleton.py").write_text("from . import definition\n")
    graph = import_graph(root)
    assert backward_imports(graph) == ["shoulder_mj.io.storage -> shoulder_mj.model.definition"]
    assert import_circles(graph) == [["shoulder_mj.model.definition",
                                      "shoulder_mj.model.skeleton"]]
