"""The shape of the package (docs/ARCHITECTURE.md): import graph, sizes, names.

Static checks on the source (AST): they fail when a change reintroduces an
import cycle, a module over 700 lines, a function over 120 lines, or a module
that shares its name with a public function it defines.
"""

from __future__ import annotations

import ast
import os
import re

import pytest

PKG = os.path.join(os.path.dirname(__file__), "..", "src", "gearplay")
MAX_MODULE_LINES = 700
MAX_FUNCTION_LINES = 120


def _modules():
    out = {}
    for dirpath, dirnames, filenames in os.walk(PKG):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
        for f in sorted(filenames):
            if f.endswith(".py"):
                path = os.path.join(dirpath, f)
                rel = os.path.relpath(path, PKG)[:-3].split(os.sep)
                if rel[-1] == "__init__":
                    rel = rel[:-1]
                out[".".join(["gearplay", *rel])] = path
    return out


MODULES = _modules()


def _imports(name, path):
    """Every gearplay module ``name`` imports, at module level or inside a function."""
    tree = ast.parse(open(path).read())
    is_pkg = path.endswith("__init__.py")
    pkg = name if is_pkg else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("gearplay"):
                    found.add(a.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("gearplay"):
                continue
            found.add(mod)
            for a in node.names:
                if f"{mod}.{a.name}" in MODULES:
                    found.add(f"{mod}.{a.name}")
    return {m for m in found if m in MODULES and m != name}


def test_no_import_cycles():
    graph = {n: _imports(n, p) for n, p in MODULES.items()}
    # the package __init__ files are lazy or empty: importing a.b.c runs a.b's __init__, which must not
    # import back (checked as an ordinary edge)
    state: dict = {}
    stack: list = []
    cycles = []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                cycles.append(stack[stack.index(m):] + [m])
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_size(name):
    n = sum(1 for _ in open(MODULES[name]))
    assert n <= MAX_MODULE_LINES, f"{name}: {n} lines (> {MAX_MODULE_LINES}): split it"


def test_function_sizes():
    long = []
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(open(path).read())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{name}.{node.name}: {n} lines")
    assert not long, "functions over 120 lines: " + ", ".join(sorted(long))


def test_no_module_shares_a_name_with_its_function():
    clash = []
    for name, path in MODULES.items():
        leaf = name.rpartition(".")[2]
        tree = ast.parse(open(path).read())
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and node.name == leaf:
                clash.append(name)
    assert not clash, "module and function of the same name: " + ", ".join(clash)


def test_no_callable_module_trick():
    for name, path in MODULES.items():
        text = open(path).read()
        assert "__class__ = _CallableModule" not in text and "sys.modules[__name__].__class__" not in text, name


# packed arrays indexed with a literal number: P[4], C[0], OUT[j, 5], EV[n, 1], data[:, 3], events_raw[:, 0] ...
_LITERAL = re.compile(
    r"\b(P|D|R|C|CS|fail)\[-?[0-9]+(:[0-9]*)?\]"
    r"|\b(OUT|EV|data|events_raw|out)\[[^]\[]*, *[0-9]+\]"
)


def _py_files(*roots):
    for root in roots:
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
            for f in sorted(filenames):
                if f.endswith(".py"):
                    yield os.path.join(dirpath, f)


def test_no_literal_index_of_a_packed_array():
    """Slots of P, D, R, C, CS, fail and the output / event columns have names (gearplay.layout)."""
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.join(here, "..")
    bad = []
    for path in _py_files(PKG, here, os.path.join(root, "benchmarks"), os.path.join(root, "examples")):
        if path.endswith(os.path.join("gearplay", "layout.py")) or os.path.abspath(path) == os.path.abspath(__file__):
            continue
        for no, line in enumerate(open(path), 1):
            code = line.split("#", 1)[0]
            if _LITERAL.search(code):
                bad.append(f"{os.path.relpath(path, root)}:{no}: {line.strip()}")
    assert not bad, "literal indices (use the names of gearplay.layout):\n" + "\n".join(bad)
