"""Static checks of the package structure: import cycles and private names used across modules.

The import graph of ``core/``, ``cwf_addon/``, ``operators/`` and ``panels/`` is read with
:mod:`ast` (module-level and function-local imports alike; no module is executed). An edge
``a -> b`` means module ``a`` imports module ``b`` (``from .x import y`` is an edge to ``x``,
or to ``x.y`` when that is a module); importing a package is an edge to its ``__init__``.

    python tools/import_graph.py            # prints the cycles and private uses; exit 1 if any
"""
from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("core", "cwf_addon", "operators", "panels")


def modules(root=ROOT):
    """{dotted name: path} of every module of :data:`PACKAGES` (a package is its name)."""
    out = {}
    for pkg in PACKAGES:
        for p in sorted((root / pkg).rglob("*.py")):
            parts = list(p.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = p
    return out


def _package(name, path):
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def _resolve(node, name, path):
    """The dotted base of an ImportFrom (relative levels resolved), or None outside."""
    if node.level == 0:
        return node.module
    base = _package(name, path).split(".") if _package(name, path) else []
    base = base[:len(base) - (node.level - 1)]
    if node.module:
        base += node.module.split(".")
    return ".".join(base)


def imports(name, path, known):
    """[(imported module, line)] of module ``name``: every import in the file, at any depth."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names if a.name in known]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(node, name, path)
            if base is None:
                continue
            for a in node.names:
                sub = f"{base}.{a.name}" if base else a.name
                if sub in known:
                    out.append((sub, node.lineno))
                elif base in known:
                    out.append((base, node.lineno))
    return out


def graph(root=ROOT):
    """{module: {imported module: first line}} (self-imports left out)."""
    known = modules(root)
    g = {}
    for name, path in known.items():
        edges = {}
        for dst, line in imports(name, path, known):
            if dst != name:
                edges.setdefault(dst, line)
        g[name] = edges
    return g


def cycles(g):
    """Strongly connected components with more than one module (Tarjan), sorted."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(max(10_000, sys.getrecursionlimit()))
    for v in sorted(g):
        if v not in index:
            visit(v)
    return sorted(out)


def private_uses(root=ROOT):
    """[(module, line, 'alias._name')]: a ``_private`` name of another project module, read
    through an imported module name (``cli._save_blend``) or imported by name (``from .edit
    import _run``)."""
    known = modules(root)
    out = []
    for name, path in known.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                base = _resolve(node, name, path)
                for a in node.names:
                    sub = f"{base}.{a.name}" if base else a.name
                    if sub in known:
                        aliases[a.asname or a.name] = sub
                    elif (base in known and base != name and a.name.startswith("_")
                          and not a.name.startswith("__")):
                        out.append((name, node.lineno, f"{base}.{a.name}"))
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name in known and a.asname:
                        aliases[a.asname] = a.name
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and node.attr.startswith("_")
                    and not node.attr.startswith("__") and aliases[node.value.id] != name):
                out.append((name, node.lineno, f"{node.value.id}.{node.attr}"))
    return sorted(set(out))


def main():
    g = graph()
    bad = 0
    for comp in cycles(g):
        bad += 1
        print("cycle: " + " -> ".join(comp))
        for v in comp:
            for w, line in g[v].items():
                if w in comp:
                    print(f"    {v}:{line} imports {w}")
    for mod, line, what in private_uses():
        bad += 1
        print(f"private: {mod}:{line} uses {what}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
