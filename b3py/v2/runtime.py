"""The Behavior3 v2 runtime: the stack-resume driver of npm ``behavior3`` 1.3.0, in Python.

v2 trees are not classic trees. A node returning ``running`` stays on the tree's stack; the next
``tree.tick()`` re-ticks the top of the stack and pops upward, each parent's ``on_tick(tree,
status)`` continuing from the state it saved with ``tree.yield_(node, value)`` and reads back with
``tree.resume(node)``. There are no open/close hooks; statuses are strings (``success``,
``failure``, ``running``, ``error``); time is logical seconds, advanced by the caller with
``context.update(dt)``, which also fires timers (``Delay``); events (``Listen``,
``WaitForEvent``) go through ``context.dispatch``.

The driver (``V2Node.tick``) is fixed; node classes override ``on_tick`` only. Exact against
1.3.0 (a differential test ticks random trees with both), except for two defects of 1.3.0 that
b3py fixes (``docs/v2.md``): a node dropped by ``Race`` or an expired ``Timeout`` keeps no stale
resume state, and a ``Watchdog`` whose condition returns ``running`` ends the tick with ``error``
instead of looping.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

from b3py.base.errors import B3Error
from b3py.v2.expr import (  # noqa: F401  (_js_str, _js_float: the nodes use them from here)
    EvalError,
    Evaluator,
    ExprError,
    _js_float,
    _js_numbers,
    _js_str,
)

SUCCESS, FAILURE, RUNNING, ERROR = "success", "failure", "running", "error"
INTERRUPTED = "interrupted"
PREFIX_PRIVATE = "__PRIVATE_VAR"
PREFIX_TEMP = "__TEMP_VAR"
#: Node executions the looping nodes of one v2 tick may spend before it ends with ``error``
#: (``tick_budget=``, ``--tick-budget``): a fifth of the classic default, as a v2 node execution
#: costs more (every node runs the full driver), so a runaway loop ends in seconds
DEFAULT_TICK_BUDGET = 1_000_000


class V2Error(B3Error):
    """A node threw (``node.throw``): the tree is interrupted, as 1.3.0 does."""

    exit_code = 1


class Blackboard:
    """The tree's variables; setting None removes a variable (JavaScript's undefined/null)."""

    __slots__ = ("values",)

    def __init__(self) -> None:
        self.values: dict[str, Any] = {}

    def get(self, k: str | None) -> Any:
        return self.values.get(k) if k else None

    def set(self, k: str | None, v: Any) -> None:
        if k:
            if v is None:
                self.values.pop(k, None)
            else:
                self.values[k] = v

    def clear(self) -> None:
        self.values.clear()  # (in place: the drivers hold the dict through a node's tick)

    def user_values(self) -> dict[str, Any]:
        """The variables a tree's author sees (without the runtime's temp variables)."""
        return {k: v for k, v in self.values.items() if not k.startswith(PREFIX_TEMP)}

    @staticmethod
    def private_var(node: V2Node, k: str) -> str:
        return f"{PREFIX_PRIVATE}_NODE#{node.id}_{k}"

    @staticmethod
    def temp_var(node: V2Node, k: str) -> str:
        return f"{PREFIX_TEMP}_NODE#{node.id}_{k}"


class StackSlice:
    """Running nodes kept aside (Parallel, Race, Timeout, Watchdog hold their children's)."""

    __slots__ = ("nodes",)

    def __init__(self) -> None:
        self.nodes: list[V2Node] = []

    def __len__(self) -> int:
        return len(self.nodes)

    def move(self, dest: StackSlice, start: int) -> None:
        dest.nodes.extend(self.nodes[start:])
        del self.nodes[start:]

    def drop(self, tree: Tree) -> None:
        """Forget these running nodes, and their resume state with them (1.3.0 forgets only the
        nodes: their next activation resumed stale state, defect 1 of docs/v2.md)."""
        for n in self.nodes:
            tree.blackboard.set(n.yield_key, None)
        self.nodes.clear()


class Stack(StackSlice):
    __slots__ = ("tree",)

    def __init__(self, tree: Tree | None):
        super().__init__()
        self.tree = tree

    def top(self) -> V2Node | None:
        return self.nodes[-1] if self.nodes else None

    def push(self, node: V2Node) -> None:
        self.nodes.append(node)

    def pop(self) -> V2Node | None:
        if not self.nodes:
            return None
        node = self.nodes.pop()
        self.tree.blackboard.set(node.yield_key, None)
        return node

    def pop_to(self, index: int) -> None:
        while len(self.nodes) > index:
            self.pop()

    def clear(self) -> None:
        self.pop_to(0)


#: The node classes every context knows (name → class): behavior3 1.3.0's built-ins and b3py's
#: learning nodes, which ``b3py.v2.nodes`` and ``b3py.v2.learning`` add when they are imported
#: (``b3py.v2`` imports both, so every context has them).
NODE_CLASSES: dict[str, type[V2Node]] = {}


class Context:
    """What trees share: logical time, timers, events, compiled expressions, the node classes,
    and where log lines go (``log(level, line)``; default: print)."""

    def __init__(self, nodes: dict[str, type[V2Node]] | None = None,
                 log: Callable[[str, str], None] | None = None, seed: Any = None):
        import numpy as np

        self.node_classes: dict[str, type[V2Node]] = {**NODE_CLASSES, **(nodes or {})}
        self.time = 0.0
        self._timers: list[list] = []  # [expired, callback, tag]
        self._listeners: dict[str, list[list]] = {}  # event -> [[target, callback, tag]]
        self._evaluators: dict[str, Any] = {}
        self.log = log or _print_log
        ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        self.rng = np.random.default_rng(ss.spawn(1)[0])
        self.seed_entropy = ss.entropy  # learning nodes derive their generators from it

    # timers ----------------------------------------------------------------------------
    def delay(self, time: float, callback: Callable[[], None], tag: Any) -> None:
        expired = time + self.time
        timers = self._timers
        for i, t in enumerate(timers):
            if t[1] is callback:
                del timers[i]
                break
        for i, t in enumerate(timers):
            if t[0] > expired:
                timers.insert(i, [expired, callback, tag])
                return
        timers.append([expired, callback, tag])

    def update(self, dt: float) -> None:
        self.time += dt
        while self._timers and self._timers[0][0] <= self.time:
            _, callback, _ = self._timers.pop(0)
            callback()

    # events ----------------------------------------------------------------------------
    def on(self, event: str, target: Any, callback: Callable[..., None], tag: Any) -> None:
        """Listen to ``event`` on ``target`` (the context itself for tree-wide events)."""
        entries = self._listeners.setdefault(event, [])
        for e in entries:
            if _same(e[0], target) and e[1] is callback:
                e[2] = tag
                return
        entries.append([target, callback, tag])

    def dispatch(self, event: str, target: Any = None, *args: Any) -> None:
        target = self if target is None else target
        for e in [e for e in self._listeners.get(event, []) if _same(e[0], target)]:
            e[1](*args)

    def off(self, event: str, tag: Any) -> None:
        if event in self._listeners:
            self._listeners[event] = [e for e in self._listeners[event] if e[2] is not tag]

    def off_all(self, tag: Any) -> None:
        for ev in list(self._listeners):
            self._listeners[ev] = [e for e in self._listeners[ev] if e[2] is not tag]
        self._timers = [t for t in self._timers if t[2] is not tag]

    # expressions -----------------------------------------------------------------------
    def compile(self, code: str) -> Any:
        ev = self._evaluators.get(code)
        if ev is None:
            try:
                ev = Evaluator(code)
            except ExprError as e:
                msg = str(e)  # (the evaluator's message may name the expression already)
                raise V2Error(msg if msg.startswith("invalid expression") else
                              f"invalid expression: {code} ({msg})") from None
            self._evaluators[code] = ev
        return ev

    def create(self, cfg: dict, tree_name: str) -> V2Node:
        cls = self.node_classes.get(cfg.get("name"))
        if cls is None:
            raise V2Error(f"behavior3: node '{tree_name}->{cfg.get('name')}' is not registered")
        node = cls(self, cfg, tree_name)
        want = cls.children
        have = len(node.kids)
        if want is not None and want != -1 and want != have:
            if want == 0:
                node.warn("no children is required")
            elif have < want:
                node.throw(f"at least {want} children are required")
            else:
                node.warn(f"exactly {want} children")
        return node


def _same(a: Any, b: Any) -> bool:
    """JavaScript Map key equality: identity for objects, value for primitives."""
    if isinstance(a, (str, int, float, bool)) and isinstance(b, (str, int, float, bool)):
        return type(a) is type(b) and a == b
    return a is b


def _print_log(level: str, line: str) -> None:
    import sys
    print(line, file=sys.stderr if level in ("error", "warn") else sys.stdout)


class V2Node:
    """The base of v2 node classes: ``on_tick(tree, status) -> status`` is the hook; ``tick``
    is the fixed driver. ``self.input`` holds the input variables' values for this tick,
    ``self.output`` is filled by ``on_tick`` and written to the output variables when the node
    finishes; ``self.args`` are the constant arguments (a fresh copy of objects each tick)."""

    name = ""
    type = "Action"
    children: int | None = None  # the arity the palette declares (-1 any)

    def __init__(self, context: Context, cfg: dict, tree_name: str):
        self.context = context
        self.cfg = cfg
        self.tree_name = tree_name
        self.id = str(cfg.get("id", ""))
        self.args: dict[str, Any] = {}
        self._object_args: dict[str, Any] = {}
        for k, v in (cfg.get("args") or {}).items():
            if isinstance(v, (dict, list)):
                self._object_args[k] = v
            else:
                self.args[k] = v
        self.in_names: list[str] = list(cfg.get("input") or [])
        self.out_names: list[str] = list(cfg.get("output") or [])
        self.input: list[Any] = []
        self.output: list[Any] = []
        self.debug_flag = bool(cfg.get("debug"))
        self.parent: V2Node | None = None
        self.yield_key = f"{PREFIX_TEMP}_NODE#{self.id}_YIELD"
        kids = []
        for c in cfg.get("children") or []:
            if not c.get("disabled"):
                child = context.create(c, tree_name)
                child.parent = self
                kids.append(child)
        self.children_nodes: list[V2Node] = kids
        #: node executions one run of this subtree costs at most: what a looping node charges
        #: the tick's budget per iteration (``Tree.charge``)
        self.cost: int = 1 + sum(k.cost for k in kids)
        #: the driver has nothing to do but push, run ``on_tick`` and pop (no inputs, outputs,
        #: object arguments or debug line): a Sequence or Selector runs it inline (``_Ordered``)
        self._plain = not (self.in_names or self.out_names or self._object_args
                           or self.debug_flag) and type(self).tick is V2Node.tick

    @property
    def kids(self) -> list[V2Node]:
        return self.children_nodes

    #: extra palette keys of this class (desc, args, input, output, status, group, doc), as
    #: behavior3's static ``descriptor``: what ``b3py nodes --format v2`` writes for it
    palette: dict = {}

    @classmethod
    def descriptor(cls) -> dict:
        d = {"name": cls.name, "type": cls.type}
        if cls.children is not None:
            d["children"] = cls.children
        d.update(cls.palette)
        return d

    def on_tick(self, tree: Tree, status: str) -> str:
        raise NotImplementedError(f"{type(self).__name__}.on_tick")

    def tick(self, tree: Tree) -> str:
        """The driver (do not override): push, read inputs, run ``on_tick``, pop and write
        outputs when finished; an exception interrupts the tree."""
        nodes = tree.stack.nodes
        if not nodes or nodes[-1] is not self:
            nodes.append(self)
        # the same two lists every tick, refilled (as 1.3.0 does): no allocation per tick
        inp = self.input
        if inp:
            inp.clear()
        if self.in_names:
            inp.extend(map(tree.blackboard.values.get, self.in_names))  # ("": no variable)
        if self.output:
            self.output.clear()
        if self._object_args:
            for k, v in self._object_args.items():
                self.args[k] = copy.deepcopy(v)
        tree.running_node = self
        try:
            status = self.on_tick(tree, tree.last_status)
        except Exception as e:  # noqa: BLE001 (a node's code is the user's: report, interrupt)
            status = FAILURE
            self._failed(tree, e)
        if tree.interrupted:
            return RUNNING
        values = tree.blackboard.values  # (read after on_tick: a node may clear the board)
        if status != RUNNING:
            if self.out_names:
                bb = tree.blackboard
                for i, k in enumerate(self.out_names):
                    bb.set(k, self.output[i] if i < len(self.output) else None)
            if nodes:  # (Stack.pop: the top leaves, and its resume state with it)
                values.pop(nodes.pop().yield_key, None)
        elif values.get(self.yield_key) is None:
            values[self.yield_key] = True
        tree.last_status = status
        if tree.watch or self.debug_flag:  # (one test on the path: tracing or debug logging)
            self._watched(tree, status)
        return status

    def _failed(self, tree: Tree, e: Exception) -> None:
        """``on_tick`` raised: the error is logged and the tree interrupted (as 1.3.0 does)."""
        self.error(str(e) if isinstance(e, (V2Error, EvalError)) else f"{type(e).__name__}: {e}")
        tree.interrupt()

    def _watched(self, tree: Tree, status: str) -> None:
        """A traced tree's tick event (``Tree.trace``), and 1.3.0's debug log line."""
        tracer = tree.tracer
        if tracer is not None:
            tracer.events.append(["tick", self.id, status.upper()])
        if self.debug_flag or tree._debug:
            import json
            stack, bb = tree.stack, tree.blackboard
            shown = "".join(f"{k}:{_js_str(v)}, " for k, v in bb.values.items()
                            if not k.startswith((PREFIX_TEMP, PREFIX_PRIVATE)))
            indent = " " * len(stack) if tree._debug else ""
            args = json.dumps(_js_numbers(self.cfg.get("args") or {}), ensure_ascii=False,
                              separators=(",", ":"))
            self.context.log("info", f"[DEBUG] behavior3 -> {indent}{self.name}: "
                             f"tree:{self.tree_name} tree_id:{tree.id}, node:{self.id}, "
                             f"status:{status}, values:{{{shown}}} args:{args}")

    # helpers ---------------------------------------------------------------------------
    def _resumed_index(self, tree: Tree, status: str) -> int | str:
        """Where a looping decorator (Repeat, ForEach) goes on: 0 on a fresh run, the next
        index after its running child finished (``status``), or the status that ends it."""
        i = tree.resume(self)
        if i is None:
            return 0
        if status == RUNNING:
            self.throw("unexpected status error")
        if status in (FAILURE, ERROR):
            return status
        return i + 1

    def _iterate(self, tree: Tree, i: int, n: int,
                 each: Callable[[int], None] | None = None) -> str:
        """Run the only child for iterations ``i`` to ``n - 1`` (``each(i)`` before each), each
        charged its subtree size to the tick's budget: ``running`` yields the index, a failure
        or an error ends the loop with it."""
        child = self.children_nodes[0]
        while i < n:
            if tree.charge(self, child.cost):
                return RUNNING  # (the budget is spent: the tree is interrupted)
            if each is not None:
                each(i)
            status = child.tick(tree)
            if status == RUNNING:
                return tree.yield_(self, i)
            if status in (FAILURE, ERROR):
                return status
            i += 1
        return SUCCESS

    def _where(self) -> str:
        return f"{self.tree_name}->{self.name}#{self.id}"

    def throw(self, msg: str) -> None:
        raise V2Error(f"{self._where()}: {msg}")

    def error(self, msg: str) -> None:
        self.context.log("error", f"{self._where()}: {msg}")

    def warn(self, msg: str) -> None:
        self.context.log("warn", f"{self._where()}: {msg}")

    def one_of(self, index: int, arg: Any, default: Any = None) -> Any:
        """An input slot or its ``oneof`` argument (1.3.0's ``_checkOneof``): the input when the
        slot names a variable (missing: an error without a default, a warning with one), else
        the argument; ``default`` when the value is absent. ``NO_DEFAULT``: there is none."""
        name = self.in_names[index] if index < len(self.in_names) else ""
        if name:
            value = self.input[index] if index < len(self.input) else None
            if value is None:
                if default is NO_DEFAULT:
                    self.throw(f"missing input '{name}'")
                self.warn(f"missing input '{name}'")
        else:
            value = arg
        if value is None:
            return None if default is NO_DEFAULT else default
        return value


NO_DEFAULT = object()


class Tree:
    """One agent's run of a tree: its stack, blackboard and status (``success``, ``failure``,
    ``running`` or ``interrupted``)."""

    _ids = 0

    def __init__(self, context: Context, root: V2Node, name: str = ""):
        Tree._ids += 1
        self.id = Tree._ids
        self.context = context
        self.root = root
        self.name = name
        self.blackboard = Blackboard()
        self.stack = Stack(self)
        self.tracer: Any = None  # a b3py.Tracer while one is attached (``trace``)
        self._debug = False
        #: debug logging or a tracer is on: the one flag the driver reads for both
        self.watch = False
        self.status = SUCCESS
        self.ticking = False
        self.interrupted = False
        self.last_status = SUCCESS
        self.running_node: V2Node | None = None
        self.after_tick: list[Callable[[Tree], None]] = []  # b3py: run after every tick
        self.warnings: list = []
        #: node executions the looping nodes of one tick may spend before it ends with
        #: ``error`` (as classic trees' ``tick_budget``: each iteration costs its child's subtree
        #: size): a ``Repeat`` with ``count: 1e15`` cannot hang the process
        self.tick_budget: int = DEFAULT_TICK_BUDGET
        self.budget_left = DEFAULT_TICK_BUDGET
        self.exhausted: str | None = None  # why the last tick ended with ``error`` (budget)
        self._log: Any = None

    @property
    def debug(self) -> bool:
        """Log every node's tick, as 1.3.0's ``tree.debug`` does."""
        return self._debug

    @debug.setter
    def debug(self, on: bool) -> None:
        self._debug = bool(on)
        self.watch = self._debug or self.tracer is not None

    def agent(self) -> Tree:
        """Another agent of this tree: a new Tree over the same node objects and context, with
        its own stack, blackboard and status. The nodes keep no agent's state (a running node's
        progress is in the agent's blackboard), so each agent ticks exactly as a tree loaded on
        its own would, for a few microseconds instead of a load (``docs/v2.md``: many agents).
        The agents share the context's time, timers and events, as trees of one context do.
        Trace one agent of a learning tree at a time: the learning nodes, shared, send their
        Q-value updates to the tracer last attached."""
        t = Tree(self.context, self.root, self.name)
        t.tick_budget = self.tick_budget
        t.warnings = self.warnings
        return t

    def nodes(self) -> list[V2Node]:
        """Every node of the tree, depth first in child order."""
        out, todo = [], [self.root]
        while todo:
            n = todo.pop()
            out.append(n)
            todo.extend(reversed(n.children_nodes))
        return out

    def trace(self, tracer: Any) -> None:
        """Attach a ``b3py.Tracer`` (None detaches): each node's finished tick is a
        ``["tick", id, STATUS]`` event, learning decisions and updates go to it, and the
        context's log lines are kept in ``tracer.logs`` (and still logged)."""
        ctx = self.context
        if self._log is not None:
            ctx.log, self._log = self._log, None
        self.tracer = tracer
        self.watch = self._debug or tracer is not None
        for n in self.nodes():
            if hasattr(n, "_choices_by_tree"):  # a learning node: its updates go to the trace
                n._tracer = tracer
        if tracer is not None:
            original = self._log = ctx.log
            logs = tracer.logs = []

            def log(level: str, line: str) -> None:
                logs.append({"level": level, "line": line})
                original(level, line)
            ctx.log = log

    def charge(self, node: V2Node, cost: int) -> bool:
        """A looping node (``Repeat``, ``ForEach``, ``Filter``) pays ``cost`` node executions of
        the tick's budget before it runs its child again; True when the budget is spent (the
        tree is then interrupted: the loop returns at once)."""
        left = self.budget_left - cost
        self.budget_left = left
        if left < 0:
            self._exhaust(node)
            return True
        return False

    def _exhaust(self, node: V2Node) -> str:
        """The budget is used up at ``node``: interrupt the tree (every running node returns at
        once, as after a thrown error); the tick ends with ``error``."""
        if self.exhausted is None:
            self.exhausted = (f"the tick used up its budget of {self.tick_budget:,} node "
                              f"executions in tree {self.name!r} at "
                              + " > ".join(f"{n.name}#{n.id}" for n in self.stack.nodes
                                           + ([] if self.stack.top() is node else [node]))
                              + ": the tick ends with error (raise Tree.tick_budget, or "
                              "--tick-budget, if it is meant to run that long)")
            self.interrupt()
        return RUNNING

    def yield_(self, node: V2Node, value: Any = None) -> str:
        """Save ``node``'s resume state and return ``running``."""
        self.blackboard.set(node.yield_key, True if value is None else value)
        return RUNNING

    def resume(self, node: V2Node) -> Any:
        return self.blackboard.get(node.yield_key)

    def tick(self) -> str:
        if self.ticking:
            top = self.stack.top()
            raise V2Error(f"tree '{self.name}' already ticking: "
                          f"{top.name if top else None}#{top.id if top else None}")
        self.ticking = True
        self.budget_left = self.tick_budget
        self.exhausted = None
        status = FAILURE
        ctx = self.context
        try:
            if len(self.stack):
                node = self.stack.top()
                while node is not None:
                    status = node.tick(self)
                    if status == RUNNING:
                        break
                    node = self.stack.top()
            else:
                ctx.dispatch("treeBeforeTicked", self)
                status = self.root.tick(self)
            if status == SUCCESS:
                self.running_node = None
                self.status = SUCCESS
                ctx.dispatch("treeAfterTicked", self)
                ctx.dispatch("treeTickedSuccess", self)
            elif status in (FAILURE, ERROR):
                self.status = FAILURE
                self.running_node = None
                ctx.dispatch("treeAfterTicked", self)
                ctx.dispatch("treeTickedFailure", self)
            else:
                self.status = RUNNING
            if self.interrupted:
                self._do_interrupt()
                if self.exhausted is not None:
                    self.status = ERROR
            for hook in self.after_tick:  # learning nodes collect their rewards here
                hook(self)
        finally:
            self.ticking = False
        return self.status

    def interrupt(self) -> None:
        """Stop the running nodes: clear the stack and the runtime's temp variables."""
        if self.status == RUNNING or self.ticking:
            self.context.dispatch("treeInterrupted", self)
            self.interrupted = True
            if not self.ticking:
                self._do_interrupt()

    def clear(self) -> None:
        """Back to a fresh start: interrupt, empty blackboard, listeners and timers removed."""
        was = self.interrupted
        self.interrupted = False
        self.context.dispatch("treeCleaned", self)
        self.interrupted = was
        self.interrupt()
        self.debug = False
        self.interrupted = False
        self.status = SUCCESS
        self.stack.clear()
        self.blackboard.clear()
        self.context.off_all(self)

    def _do_interrupt(self) -> None:
        self.status = INTERRUPTED
        self.stack.clear()
        for k in [k for k in self.blackboard.values if k.startswith(PREFIX_TEMP)]:
            del self.blackboard.values[k]
        self.interrupted = False
