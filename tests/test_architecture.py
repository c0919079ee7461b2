"""The house rules, checked on the source (docs/architecture.md): the layers import only
downwards, no module imports itself back through others, engine names appear only in the
engine adapters, and nothing refers to a file outside the repository."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from workbench.engines import ENGINE_NAMES

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("own_solver", "workbench", "comparisons")


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """The project modules ``name`` imports at run time (TYPE_CHECKING blocks excluded)."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(node, guarded=False):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            guarded = True
        if not guarded and isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        if not guarded and isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child, guarded)

    visit(tree)
    return {m for m in found if m in MODULES and m != name}


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def test_own_solver_imports_nothing_of_the_rest_and_comparisons_never_imports_workbench():
    for name, deps in GRAPH.items():
        if name.startswith("own_solver"):
            assert not [d for d in deps if not d.startswith("own_solver")], name
        if name.startswith("comparisons"):
            assert not [d for d in deps if d.startswith("workbench")], name


def test_no_import_cycles():
    """Every module's imports (lazy ones inside functions included) form a DAG; a package's
    __init__ importing its own submodules is the only edge allowed back to a package."""
    def edges(name):
        return {d for d in GRAPH[name] if not name.startswith(d + ".")}

    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(name):
        state[name] = 1
        stack.append(name)
        for dep in sorted(edges(name)):
            if state.get(dep) == 1:
                cycle = stack[stack.index(dep):] + [dep]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if dep not in state:
                visit(dep)
        stack.pop()
        state[name] = 2

    for name in sorted(GRAPH):
        if name not in state:
            visit(name)


def _string_literals(path: Path):
    """(line, text) of every string constant that is not a docstring."""
    tree = ast.parse(path.read_text())
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and id(node) not in docstrings:
            yield node.lineno, node.value


def test_engine_names_are_data_of_the_adapters_only():
    """No code outside workbench/engines/ branches on or names an engine: the adapters declare
    what differs (style, models, MPI, timing) and everything else reads it."""
    names = re.compile(r"\b(" + "|".join(n for n in ENGINE_NAMES if n != "own") + r")\b",
                       re.IGNORECASE)
    offenders = []
    for name, path in MODULES.items():
        if name.startswith("workbench.engines"):
            continue
        for line, text in _string_literals(path):
            if names.search(text) or text == "own":
                offenders.append(f"{path.relative_to(ROOT)}:{line}: {text[:60]!r}")
    assert not offenders, "\n".join(offenders)


def test_the_repository_stands_alone():
    """Nothing refers to the design pages outside the repository."""
    pattern = re.compile(r"\.\./shared|shared/(DESIGN|STYLE)\.md|reference/(physics|engines)"
                         r"\.md|(?<![\w/])(physics|DESIGN|STYLE)\.md")
    offenders = []
    for path in sorted(ROOT.rglob("*")):
        rel = path.relative_to(ROOT)
        if not path.is_file() or rel.parts[0] in (".git", ".venv", "build") \
                or "__pycache__" in rel.parts or ".egg-info" in str(rel) \
                or path.suffix in (".parquet", ".png", ".pyc", ".nbi", ".nbc"):
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        for k, line in enumerate(text.splitlines(), 1):
            if pattern.search(line) and rel != Path(__file__).relative_to(ROOT):
                offenders.append(f"{rel}:{k}: {line.strip()[:80]}")
    assert not offenders, "\n".join(offenders[:40]) + f"\n({len(offenders)} in all)"
