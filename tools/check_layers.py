"""The house rules of b3py's imports (docs/architecture.md), checked on the source:

- each layer imports only the layers under it: base < core < learning < v2 < classic < batch <
  traces < runs < debug (the package facade ``b3py/__init__.py``, the entry points and ``cli/`` sit on top);
- no import circle between modules, counting the imports inside functions (only ``if
  TYPE_CHECKING:`` blocks, which never run, are left out);
- no module of the package over 800 lines, none of the command line over 500.

Run from the repository's root: ``python tools/check_layers.py`` prints every breach and exits 1
if there is one. ``tests/test_layers.py`` runs it.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LAYERS = ["b3py.base", "b3py.core", "b3py.learning", "b3py.v2", "b3py.classic", "b3py.batch",
          "b3py.traces", "b3py.runs", "b3py.debug"]
TOP = {"b3py", "b3py._entry", "b3py._source_cli", "b3py._version"}
MOST_LINES = {"b3py": 800, "cli": 500}


def modules(root: Path = ROOT) -> dict[str, Path]:
    out = {}
    for top in ("b3py", "cli"):
        for p in (root / top).rglob("*.py"):
            rel = p.relative_to(root).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            name = ".".join(parts)
            out[name if top == "b3py" else "b3py." + name] = p
    return out


def imports(name: str, path: Path, mods: dict[str, Path]) -> set[str]:
    """The package's modules ``name`` imports, anywhere in it but ``if TYPE_CHECKING:``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for n in ast.walk(tree):
        if isinstance(n, ast.If) and "TYPE_CHECKING" in ast.unparse(n.test):
            n.body = []
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                target = ".".join(base[:len(base) - node.level + 1] +
                                  ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target == "cli" or target.startswith("cli."):
                target = "b3py." + target
            subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in mods]
            # ``from pkg import mod`` imports mod (pkg's __init__ is that of a parent package)
            cands = subs if len(subs) == len(node.names) else [target, *subs]
        elif isinstance(node, ast.Import):
            cands = [a.name for a in node.names]
        else:
            continue
        for c in cands:
            while c and c not in mods:
                c = c.rpartition(".")[0]
            if c and c != name and c.startswith("b3py"):
                out.add(c)
    return out


def layer(mod: str) -> int | None:
    for i, lay in enumerate(LAYERS):
        if mod == lay or mod.startswith(lay + "."):
            return i
    return None


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iteratively)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out = []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on.add(start)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in graph:
                    continue
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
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
    return out


def breaches(root: Path = ROOT) -> list[str]:
    mods = modules(root)
    graph = {m: imports(m, p, mods) for m, p in mods.items()}
    out = []
    for m, deps in sorted(graph.items()):
        lm = layer(m)
        for d in sorted(deps):
            ld = layer(d)
            if lm is not None and (ld is None and d not in TOP or ld is not None and ld > lm):
                out.append(f"{m} imports {d}: a layer above its own ({LAYERS[lm]})")
            if lm is not None and d in TOP - {"b3py._version"}:
                out.append(f"{m} imports {d}: the package facade, above every layer")
    for comp in cycles(graph):
        out.append("import circle: " + " → ".join(comp))
    for m, p in sorted(mods.items()):
        most = MOST_LINES["cli" if m.startswith("b3py.cli") else "b3py"]
        n = len(p.read_text(encoding="utf-8").splitlines())
        if n > most:
            out.append(f"{p.relative_to(root)}: {n} lines, over {most}")
    return out


if __name__ == "__main__":
    found = breaches()
    for line in found:
        print(line)
    print(f"{len(found)} breach(es)")
    sys.exit(1 if found else 0)
