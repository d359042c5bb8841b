"""Drawing a resolved v2 tree: one line per node, as the editors show it (name, description,
arguments, input → output), subtrees and disabled nodes marked."""

from __future__ import annotations

import json

from b3py.v2.document import Node


def _line(n: Node) -> str:
    d = n.data
    bits = [str(d.get("name", "?"))]
    if d.get("desc"):
        bits.append(f"“{d['desc']}”")
    args = d.get("args")
    if isinstance(args, dict) and args:
        bits.append(" ".join(f"{k}={json.dumps(v, ensure_ascii=False)}" for k, v in args.items()))
    ins = [x for x in d.get("input") or [] if x]
    outs = [x for x in d.get("output") or [] if x]
    if ins or outs:
        bits.append(f"{','.join(map(str, ins)) or '·'} → {','.join(map(str, outs)) or '·'}")
    if n.subtree:
        bits.append(f"[subtree {d.get('path')}]")
    if d.get("disabled"):
        bits.append("[disabled]")
    if d.get("debug"):
        bits.append("[debug]")
    return "  ".join(bits)


def render(root: Node, title: str = "", ascii_only: bool = False) -> str:
    lines = [title] if title else []
    branch, last, pipe, blank = ("├─ ", "└─ ", "│  ", "   ") if not ascii_only else \
        ("|- ", "`- ", "|  ", "   ")
    stack = [(root, "", "", True)]
    while stack:
        n, lead, own, is_root = stack.pop()
        lines.append(own + _line(n))
        kids = n.children
        for i in range(len(kids) - 1, -1, -1):
            end = i == len(kids) - 1
            stack.append((kids[i], lead + (blank if end else pipe),
                          lead + (last if end else branch), False))
    text = "\n".join(lines) + "\n"
    if ascii_only:
        text = text.replace("→", "->").replace("“", '"').replace("”", '"').replace("·", "-")
        text = text.encode("ascii", "backslashreplace").decode("ascii")
    return text
