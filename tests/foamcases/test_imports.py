"""foamcases' modules import each other one way only: no circle, not even through an import
inside a function (which only hides one); imports for type hints alone do not count."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "foamcases"


def _imports(path: Path) -> set[str]:
    """The package's modules that path imports when it runs, at the top or in a function."""
    tree = ast.parse(path.read_text())
    hints = {id(n) for node in tree.body if isinstance(node, ast.If)
             and "TYPE_CHECKING" in ast.unparse(node.test) for n in ast.walk(node)}
    out = set()
    for node in ast.walk(tree):
        if id(node) in hints or not isinstance(node, ast.ImportFrom):
            continue
        if node.level == 1:
            names = [node.module] if node.module else [a.name for a in node.names]
        elif (node.module or "").startswith("foamcases."):
            names = [node.module.split(".")[1]]
        else:
            continue
        out |= {n.split(".")[0] for n in names if (PACKAGE / f"{n}.py").exists()
                or (PACKAGE / n).is_dir()}
    return out


def test_no_module_imports_itself_through_others():
    graph = {p.stem: _imports(p) for p in PACKAGE.glob("*.py")}
    assert "spec" in graph["runner"]  # the walk sees imports
    for start in graph:
        path, todo, seen = {start: [start]}, [start], set()
        while todo:
            m = todo.pop()
            for n in graph.get(m, ()):
                assert n != start, f"import circle: {' -> '.join(path[m] + [n])}"
                if n not in seen:
                    seen.add(n)
                    path[n] = path[m] + [n]
                    todo.append(n)
