"""The import rule (DESIGN, "Layering rule"): ``vls`` on top of three libraries that do not know
each other or it, and no import cycle between the parts of ``vls``.

Every import counts, also one inside a function (a lazy import is still a dependency)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LIBRARIES = ("sim", "perception", "rewards", "prompts")


def imports_of(path: Path) -> set[str]:
    """Absolute module names a file imports, anywhere in it."""
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return names


def files_of(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


@pytest.mark.parametrize("library", LIBRARIES)
def test_a_library_imports_neither_vls_nor_another_library(library):
    others = {"vls", *LIBRARIES} - {library}
    bad = [f"{path.relative_to(ROOT)} imports {name}" for path in files_of(library)
           for name in sorted(imports_of(path)) if name.split(".")[0] in others]
    assert not bad, "upward or sideways imports:\n" + "\n".join(bad)


def part_of(module: str) -> str | None:
    """``vls.steering.sampler`` -> ``vls.steering``; ``vls.runner`` -> ``vls.runner``."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "vls" and len(parts) > 1 else None


def test_the_parts_of_vls_form_no_cycle():
    graph: dict[str, set[str]] = {}
    for path in files_of("vls"):
        rel = path.relative_to(ROOT).with_suffix("")
        src = part_of(".".join(rel.parts)) or "vls"
        for name in imports_of(path):
            dst = part_of(name)
            if dst and dst != src and src != "vls":
                graph.setdefault(src, set()).add(dst)
    cycles = []

    def visit(node: str, stack: list[str]) -> None:
        for nxt in sorted(graph.get(node, ())):
            if nxt in stack:
                cycles.append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in done:
                visit(nxt, stack + [nxt])
        done.add(node)

    done: set[str] = set()
    for start in sorted(graph):
        if start not in done:
            visit(start, [start])
    assert not cycles, "import cycles between parts of vls:\n" + "\n".join(sorted(set(cycles)))
