"""Drawing trees: an indented unicode tree for terminals, and Graphviz dot."""

from __future__ import annotations

from typing import Any

from b3py.core.node import BaseNode, SubTree
from b3py.learning.nodes import LearningAction, LearningComposite, _Learner

LEARNS = "◆"


def _num(v: Any) -> str:
    """A number as the editor would show it; huge integers are shortened, never overflow."""
    if isinstance(v, int):
        t = str(v) if abs(v) < 10 ** 50 else f"{str(v)[:12]}…({len(str(abs(v)))} digits)"
        return t
    return f"{v:g}"


def _summary(n: BaseNode, sep: str = " · ", greek: bool = True) -> str:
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
        a, g, e = ("α", "γ", "ε") if greek else ("alpha", "gamma", "epsilon")
        bits.append(f"{a}={n.alpha:g} {g}={n.gamma:g} {e}={n.epsilon:g}")
    else:
        for p in cls.props:
            v = getattr(n, p.key, None)
            bits.append(f"{p.key}={_num(v)}" if isinstance(v, (int, float)) and
                        not isinstance(v, bool) else f"{p.key}={v}")
    return sep.join(bits)


def _ascii(text: str) -> str:
    """ASCII only: typographic marks spelled out, anything else escaped (\\u....)."""
    for a, b in (("…", "..."), ("—", "-"), ("→", "->"), ("·", "|"), (LEARNS, "*")):
        text = text.replace(a, b)
    return text.encode("ascii", "backslashreplace").decode("ascii")


def render(tree: Any, ascii_only: bool = False) -> str:
    """The tree as indented text: titles with ``<key>`` templates filled, names, key props.
    ``ascii_only``: nothing but ASCII (learning nodes marked ``*``)."""
    tee, last, pipe, blank = ("|-- ", "`-- ", "|   ", "    ") if ascii_only else \
        ("├── ", "└── ", "│   ", "    ")
    lines = [f"{tree.title}" + (f"  — {tree.description}" if tree.description else "")]
    if tree.root is None:
        lines.append(f"{last}(no root: ticking returns ERROR)")
        return _finish(lines, ascii_only)

    def walk(n: BaseNode, prefix: str, is_last: bool) -> None:
        mark = f"{LEARNS} " if isinstance(n, (LearningAction, LearningComposite)) else ""
        lines.append(f"{prefix}{last if is_last else tee}{mark}{n.display_title()}  "
                     f"[{_summary(n, ' | ' if ascii_only else ' · ', not ascii_only)}]")
        kids = n.children or ([n.child] if n.child is not None else [])
        for i, k in enumerate(kids):
            walk(k, prefix + (blank if is_last else pipe), i == len(kids) - 1)

    walk(tree.root, "", True)
    return _finish(lines, ascii_only)


def _finish(lines: list[str], ascii_only: bool) -> str:
    text = "\n".join(terminal_safe(line) for line in lines) + "\n"
    return _ascii(text) if ascii_only else text


def terminal_safe(text: str) -> str:
    """Control characters (terminal escape sequences among them) shown as \\x.., not obeyed;
    lone surrogates escaped."""
    out = []
    for ch in text:
        o = ord(ch)
        if o < 32 or 0x7F <= o < 0xA0:
            out.append(f"\\x{o:02x}")
        elif 0xD800 <= o < 0xE000:
            out.append(f"\\u{o:04x}")
        else:
            out.append(ch)
    return "".join(out)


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
