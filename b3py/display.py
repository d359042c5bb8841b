"""Drawing trees: an indented unicode tree for terminals, and Graphviz dot."""

from __future__ import annotations

from typing import Any

from .learning import LearningAction, LearningComposite, _Learner
from .node import BaseNode, SubTree

LEARNS = "◆"


def _summary(n: BaseNode) -> str:
    cls = type(n)
    if isinstance(n, SubTree):
        return f"subtree {n.tree_id[:8]}…"
    bits = [cls.name]
    if isinstance(n, _Learner):
        bits.append("learns")
        if isinstance(n, LearningAction):
            bits.append("actions " + ",".join(n.actions))
        if n.state:
            bits.append("state " + ",".join(n.state))
        bits.append(f"α={n.alpha:g} γ={n.gamma:g} ε={n.epsilon:g}")
    else:
        for p in cls.props:
            v = getattr(n, p.key, None)
            bits.append(f"{p.key}={v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool)
                        else f"{p.key}={v}")
    return " · ".join(bits)


def render(tree: Any, ascii_only: bool = False) -> str:
    """The tree as indented text: titles with ``<key>`` templates filled, names, key props."""
    tee, last, pipe, blank = ("|-- ", "`-- ", "|   ", "    ") if ascii_only else \
        ("├── ", "└── ", "│   ", "    ")
    lines = [f"{tree.title}" + (f"  — {tree.description}" if tree.description else "")]
    if tree.root is None:
        lines.append(f"{last}(no root: ticking returns ERROR)")
        return "\n".join(lines) + "\n"

    def walk(n: BaseNode, prefix: str, is_last: bool) -> None:
        mark = f"{LEARNS} " if isinstance(n, (LearningAction, LearningComposite)) else ""
        lines.append(f"{prefix}{last if is_last else tee}{mark}{n.display_title()}  "
                     f"[{_summary(n)}]")
        kids = n.children or ([n.child] if n.child is not None else [])
        for i, k in enumerate(kids):
            walk(k, prefix + (blank if is_last else pipe), i == len(kids) - 1)

    walk(tree.root, "", True)
    return "\n".join(lines) + "\n"


def dot(tree: Any) -> str:
    """Graphviz dot source of the tree (learning nodes drawn bold)."""
    def q(s: str) -> str:
        return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'
    out = ["digraph b3py {", "  rankdir=TB;", "  node [shape=box, fontname=Helvetica];",
           f"  label={q(tree.title)};"]
    for i, n in enumerate(tree.nodes()):
        shape = {"composite": "box", "decorator": "diamond", "action": "box",
                 "condition": "ellipse", "tree": "folder"}.get(n.category, "box")
        style = ', style="bold,filled", fillcolor="#e8f0ff"' if isinstance(n, _Learner) else ""
        label = f"{n.display_title()}\\n{type(n).name}" if n.display_title() != type(n).name \
            else type(n).name
        out.append(f"  n{i} [label={q(label).replace(chr(92) * 2 + 'n', chr(92) + 'n')}, "
                   f"shape={shape}{style}];")
    index = {id(n): i for i, n in enumerate(tree.nodes())}
    for n in tree.nodes():
        for k in n.children or ([n.child] if n.child is not None else []):
            out.append(f"  n{index[id(n)]} -> n{index[id(k)]};")
    out.append("}")
    return "\n".join(out) + "\n"
