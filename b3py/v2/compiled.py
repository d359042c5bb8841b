"""The compiled v2 Sequence and Selector: one generated function per shape that runs the
children in order, unrolled, with the driver of each *plain* child (``V2Node._plain``: no
inputs, outputs, object arguments or debug flag) inline.

The generated code does what the loop of ``b3py.v2.nodes._Ordered.on_tick`` does, step for
step (the differential tests against npm behavior3 1.3.0 run both: random trees through this
code, composites wider than MAX_CHILDREN through the loop); what it saves is the loop's
bookkeeping: no row unpacked per child, no "is it plain?" test, the statuses compared as
constants. A child's ``on_tick`` is looked up at each call (a debugger replaces it on the
node); a traced tree never gets here (every node goes through its driver).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from b3py.v2.runtime import ERROR, FAILURE, RUNNING, SUCCESS

#: a composite with more children than this runs the loop (a function thousands of lines long
#: would cost more to make than it saves)
MAX_CHILDREN = 128

_CODE: dict[tuple, Callable] = {}


def _factory(plain: tuple[bool, ...], go_on: tuple[str, ...], all_done: str) -> Callable:
    key = (plain, go_on, all_done)
    f = _CODE.get(key)
    if f is not None:
        return f
    n = len(plain)
    moves_on = " and ".join(f"s != {g!r}" for g in go_on)
    params = ", ".join(["node"] + [f"k{i}, in{i}, out{i}, y{i}" for i in range(n)])
    body = [f"def factory({params}):", "    def run(tree, start, values, nodes):"]
    ind = "        "
    for i, p in enumerate(plain):
        body.append(ind + f"if start <= {i}:")
        pad = ind + "    "
        if p:
            body += [pad + f"if not nodes or nodes[-1] is not k{i}:",
                     pad + f"    nodes.append(k{i})",
                     pad + f"if in{i}:", pad + f"    in{i}.clear()",
                     pad + f"if out{i}:", pad + f"    out{i}.clear()",
                     pad + f"tree.running_node = k{i}",
                     pad + "try:",
                     pad + f"    s = k{i}.on_tick(tree, tree.last_status)",
                     pad + "except Exception as e:  # noqa: BLE001",
                     pad + "    s = FAILURE",
                     pad + f"    k{i}._failed(tree, e)",
                     pad + "if tree.interrupted:",
                     pad + f"    return tree.yield_(node, {i})",
                     pad + "if s == RUNNING:",
                     pad + f"    if values.get(y{i}) is None:",
                     pad + f"        values[y{i}] = True",
                     pad + "    tree.last_status = s",
                     pad + f"    return tree.yield_(node, {i})",
                     pad + "tree.last_status = s",
                     pad + "if nodes:",
                     pad + "    top = nodes.pop()",
                     pad + "    if top.yield_key in values:",
                     pad + "        del values[top.yield_key]"]
        else:
            body += [pad + f"s = k{i}.tick(tree)",
                     pad + "if s == RUNNING:",
                     pad + f"    return tree.yield_(node, {i})"]
        body += [pad + f"if {moves_on}:", pad + "    return s"]
    body += [ind + f"return {all_done!r}", "    return run"]
    ns: dict[str, Any] = {"RUNNING": RUNNING, "FAILURE": FAILURE, "SUCCESS": SUCCESS,
                          "ERROR": ERROR}
    name = f"<b3py v2 compiled {'Sequence' if all_done == SUCCESS else 'Selector'} " \
           f"{''.join('p' if p else 'x' for p in plain)}>"
    exec(compile("\n".join(body), name, "exec"), ns)  # noqa: S102
    f = _CODE[key] = ns["factory"]
    return f


def compiled(node: Any) -> Callable | None:
    """``run(tree, start, values, nodes)`` for this Sequence or Selector: its children from
    index ``start``; None when it has more than MAX_CHILDREN children."""
    kids = node.children_nodes
    if len(kids) > MAX_CHILDREN:
        return None
    args: list[Any] = [node]
    for k in kids:
        args += [k, k.input, k.output, k.yield_key]
    return _factory(tuple(k._plain for k in kids), tuple(node.go_on), node.all_done)(*args)
