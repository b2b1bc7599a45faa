"""The package's layers: every import inside porosph goes down the stack, never up, and
no subpackage imports another in a cycle."""
import ast
from pathlib import Path

import porosph

PKG = Path(porosph.__file__).parent

#: each room and the rooms it may import (the base modules are rooms of their own)
BASE = {"material", "settings", "physics", "checks", "io", "__version__", "published"}
MAY = {
    "base": set(),
    "sph": {"base"},
    "solvers": {"base", "sph"},
    "scenes": {"base", "sph"},
    "run": {"base", "sph", "solvers", "scenes"},
    "analysis": {"base", "sph", "solvers", "scenes", "run"},
    "replication": {"base", "sph", "solvers", "scenes", "run", "analysis"},
    "report": {"base", "sph", "solvers", "scenes", "run", "analysis", "replication"},
    "cli": {"base", "sph", "solvers", "scenes", "run", "analysis", "replication", "report"},
    "top": {"base", "sph", "solvers", "scenes", "run", "analysis", "replication", "report",
            "cli"},
}


def room(parts) -> str:
    """The room of porosph.<parts...>."""
    head = parts[0] if parts else "top"
    if head in BASE:
        return "base"
    if head in ("__init__", "__main__"):
        return "top"
    return head


def imports(path: Path):
    """The porosph modules (as parts under porosph) a source file imports."""
    here = list(path.relative_to(PKG).with_suffix("").parts)
    pkg = here[:-1]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[:len(pkg) - (node.level - 1)]
                mod = base + (node.module.split(".") if node.module else [])
            elif node.module and node.module.split(".")[0] == "porosph":
                mod = node.module.split(".")[1:]
            else:
                continue
            names = [a.name for a in node.names]
            if node.module is None:
                for n in names:
                    yield mod + [n]
            else:
                yield mod
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "porosph":
                    yield a.name.split(".")[1:]


def test_imports_only_go_down_the_layers():
    bad = []
    for path in PKG.rglob("*.py"):
        src = room(list(path.relative_to(PKG).with_suffix("").parts))
        for mod in imports(path):
            dst = room(mod)
            if dst != src and dst not in MAY[src]:
                bad.append(f"{path.relative_to(PKG)} ({src}) imports porosph.{'.'.join(mod)} ({dst})")
    assert not bad, "\n".join(bad)


def test_each_layer_says_what_it_may_import():
    for sub in ("sph", "solvers", "run", "analysis", "report"):
        doc = (PKG / sub / "__init__.py").read_text()
        assert "May import" in doc, sub


def test_no_module_over_500_lines_but_the_pair_loop():
    long = {str(p.relative_to(PKG)): len(p.read_text().splitlines())
            for p in PKG.rglob("*.py") if len(p.read_text().splitlines()) > 500}
    assert set(long) <= {"sph/equations.py"}, long
