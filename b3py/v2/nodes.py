"""The 41 built-in nodes of npm ``behavior3`` 1.3.0, each as its ``on_tick`` (composites,
decorators, actions, conditions). Ported one for one; where 1.3.0 reads JavaScript values
(``Math``, ``Log``), the port says how it maps them."""

from __future__ import annotations

from typing import Any

from b3py.v2.compiled import compiled
from b3py.v2.data_nodes import (  # (the data nodes: their own module)
    MAX_SAFE_INTEGER,
    Calculate,
    Concat,
    Filter,
    ForEach,
    GetField,
    Includes,
    Index,
    IsNull,
    Let,
    MathNode,
    NotNull,
    Now,
    Push,
    RandomIndex,
    SetField,
)
from b3py.v2.runtime import (
    ERROR,
    FAILURE,
    NODE_CLASSES,
    RUNNING,
    SUCCESS,
    Blackboard,
    Stack,
    StackSlice,
    Tree,
    V2Node,
    _js_str,
)


# ---- composites ---------------------------------------------------------------------------
class _Ordered(V2Node):
    """Sequence and Selector: children in order, resumed at the one that was running; a child
    finishing with a ``go_on`` status moves on, any other ends the node with that status."""

    type, children = "Composite", -1
    go_on: tuple[str, ...] = (SUCCESS,)
    all_done = SUCCESS  # when every child moved on
    resume_error = "unexpected status error: running"
    _run: Any = None  # b3py.v2.compiled's function for this node (False: it has too many children)
    _rows: list | None = None  # per child: (node, plain, input, output, yield key), made once

    def on_tick(self, tree: Tree, status: str) -> str:
        values = tree.blackboard.values
        last = values.get(self.yield_key)  # (tree.resume(self))
        kids = self.children_nodes
        go_on = self.go_on
        start = 0
        if last is not None and type(last) is int:
            if status == RUNNING:
                self.throw(self.resume_error)
            if status not in go_on:
                return status
            start = last + 1
        if tree.watch:  # (a traced tree: every node through its driver)
            return self._by_drivers(tree, start, go_on)
        nodes = tree.stack.nodes  # (the stack's list is never replaced)
        run = self._run
        if run is None:
            run = self._run = compiled(self) or False
        if run:
            return run(tree, start, values, nodes)
        rows = self._rows  # (more children than b3py.v2.compiled unrolls: the same, in a loop)
        if rows is None:
            rows = self._rows = [(k, k._plain, k.input, k.output, k.yield_key) for k in kids]
        for i in range(start, len(rows)):
            k, plain, k_in, k_out, k_yield = rows[i]
            if plain:  # (V2Node.tick's steps that have work to do, inline: a call less)
                if not nodes or nodes[-1] is not k:
                    nodes.append(k)
                if k_in:
                    k_in.clear()
                if k_out:
                    k_out.clear()
                tree.running_node = k
                try:
                    status = k.on_tick(tree, tree.last_status)
                except Exception as e:  # noqa: BLE001
                    status = FAILURE
                    k._failed(tree, e)
                if tree.interrupted:
                    return tree.yield_(self, i)  # (the child's driver returns running)
                if status != RUNNING:
                    tree.last_status = status
                    if nodes:
                        top = nodes.pop()
                        if top.yield_key in values:
                            del values[top.yield_key]
                    if status not in go_on:
                        return status
                    continue
                if values.get(k_yield) is None:
                    values[k_yield] = True
                tree.last_status = status
                return tree.yield_(self, i)
            status = k.tick(tree)
            if status == RUNNING:
                return tree.yield_(self, i)
            if status not in go_on:
                return status
        return self.all_done

    def _by_drivers(self, tree: Tree, start: int, go_on: tuple) -> str:
        kids = self.children_nodes
        for i in range(start, len(kids)):
            status = kids[i].tick(tree)
            if status == RUNNING:
                return tree.yield_(self, i)
            if status not in go_on:
                return status
        return self.all_done


class Sequence(_Ordered):
    name = "Sequence"


class Selector(_Ordered):
    name, go_on, all_done = "Selector", (FAILURE, ERROR), FAILURE
    resume_error = "unexpected status error"


_EMPTY = StackSlice()


def _run_slice(tree: Tree, child: V2Node, slice_: StackSlice | None, level: int) -> str:
    """Tick a child afresh, or resume its running nodes kept in ``slice_``."""
    stack = tree.stack
    if slice_ is None:
        return child.tick(tree)
    status = FAILURE
    slice_.move(stack, 0)
    while len(stack) > level:
        status = stack.top().tick(tree)
        if status == RUNNING:
            break
    return status


class _Concurrent(V2Node):
    """Parallel and Race: every child runs each tick, running children kept in their own
    stack slices between ticks."""

    type, children = "Composite", -1
    idle = SUCCESS  # the status of a child that already finished
    wins_on: str | None = None  # a child finishing so ends the node at once (Race: success)
    all_done = SUCCESS  # when every child has finished

    def on_tick(self, tree: Tree, status: str) -> str:
        last = tree.resume(self) or []
        stack = tree.stack
        level = len(stack)
        kids = self.kids
        count = 0
        for i, child in enumerate(kids):
            slot = last[i] if i < len(last) else None
            status = self.idle
            if slot is None or len(slot) > 0:
                status = _run_slice(tree, child, slot, level)
            if status == RUNNING:
                if slot is None:
                    slot = StackSlice()
                stack.move(slot, level)
            elif status == self.wins_on:
                for s in last:
                    if s is not _EMPTY:
                        s.drop(tree)
                return status
            else:
                count += 1
                slot = _EMPTY
            if i < len(last):
                last[i] = slot
            else:
                last.append(slot)
        if count == len(kids):
            return self.all_done
        return tree.yield_(self, last)


class Parallel(_Concurrent):
    """Succeeds once every child has finished, whatever they returned."""

    name = "Parallel"


class Race(_Concurrent):
    """Succeeds with the first child that succeeds (dropping the others); fails when all
    fail."""

    name, idle, wins_on, all_done = "Race", FAILURE, SUCCESS, FAILURE


class IfElse(V2Node):
    name, type, children = "IfElse", "Composite", 3

    def _branch(self, tree: Tree, status: str) -> str:
        if status == ERROR:
            return ERROR
        i = 1 if status == SUCCESS else 2
        s = self.kids[i].tick(tree)
        return tree.yield_(self, i) if s == RUNNING else s

    def on_tick(self, tree: Tree, status: str) -> str:
        i = tree.resume(self)
        if i is not None:
            if status == RUNNING:
                self.throw("unexpected status error")
            elif i == 0:
                return self._branch(tree, status)
            else:
                return status
        status = self.kids[0].tick(tree)
        if status == RUNNING:
            return tree.yield_(self, 0)
        return self._branch(tree, status)


class Switch(V2Node):
    name, type, children = "Switch", "Composite", -1

    def __init__(self, *a: Any):
        super().__init__(*a)
        for c in self.kids:
            if c.name != "Case":
                self.throw("only allow Case node")

    def on_tick(self, tree: Tree, status: str) -> str:
        step = tree.resume(self)
        kids = self.kids
        if isinstance(step, int) and not isinstance(step, bool):
            if status == RUNNING:
                self.throw("unexpected status error")
            if step % 2 == 0:
                step += 1 if status == SUCCESS else 2
            else:
                return status
        else:
            step = 0
        i = step >> 1
        while i < len(kids):
            first, second = kids[i].kids[0], kids[i].kids[1]
            if step % 2 == 0:
                status = first.tick(tree)
                if status == RUNNING:
                    return tree.yield_(self, step)
                step = i * 2 + 1 if status == SUCCESS else i * 2 + 2
            if step % 2 == 1:
                status = second.tick(tree)
                if status == RUNNING:
                    return tree.yield_(self, step)
                return status
            i += 1
        return FAILURE


class Case(V2Node):
    name, type, children = "Case", "Composite", 2

    def on_tick(self, tree: Tree, status: str) -> str:
        raise RuntimeError("tick children by Switch")


class Watchdog(V2Node):
    name, type, children = "Watchdog", "Composite", 3

    def on_tick(self, tree: Tree, status: str) -> str:
        last = tree.resume(self)
        stack = tree.stack
        level = len(stack)
        last_status = tree.last_status
        status = self.kids[0].tick(tree)
        tree.last_status = last_status
        if status == RUNNING:
            # 1.3.0 returns error with the condition left on the stack, and its next tick can
            # loop forever (defect 2 of docs/v2.md): b3py ends the condition's run here
            stack.pop_to(level)
            self.error("unexpected status error: running")
            return ERROR
        if status == ERROR:
            return status
        if status == FAILURE:
            self.kids[2].tick(tree)
            stack.pop_to(level)
            return FAILURE
        status = _run_slice(tree, self.kids[1], last, level)
        if status == RUNNING:
            if last is None:
                last = StackSlice()
            stack.move(last, level)
            return tree.yield_(self, last)
        return status


# ---- decorators ---------------------------------------------------------------------------
class _Finishing(V2Node):
    """A decorator whose status follows from its child's once the child has finished: the
    child is ticked (or, on a resume, its status is taken), the node yields while the child
    runs, then ``finish`` turns the child's status into the node's."""

    type, children = "Decorator", 1

    def finish(self, tree: Tree, status: str) -> str:
        return status

    def on_tick(self, tree: Tree, status: str) -> str:
        if isinstance(tree.resume(self), bool):  # resumed: the child has finished
            if status == RUNNING:
                self.throw("unexpected status error")
        else:
            status = self.kids[0].tick(tree) if self.kids else SUCCESS
            if status == RUNNING:
                return tree.yield_(self)
        return self.finish(tree, status)


class _Always(_Finishing):
    result = SUCCESS

    def finish(self, tree: Tree, status: str) -> str:
        return self.result


class AlwaysFailure(_Always):
    name, result = "AlwaysFailure", FAILURE


class AlwaysSuccess(_Always):
    name, result = "AlwaysSuccess", SUCCESS


class AlwaysRunning(V2Node):
    name, type, children = "AlwaysRunning", "Decorator", 1

    def on_tick(self, tree: Tree, status: str) -> str:
        self.kids[0].tick(tree)
        return RUNNING


class Assert(_Finishing):
    name = "Assert"

    def finish(self, tree: Tree, status: str) -> str:
        if status != SUCCESS:
            self.throw(str(self.args.get("message")))
        return SUCCESS


class Invert(_Finishing):
    name = "Invert"

    def finish(self, tree: Tree, status: str) -> str:
        return ERROR if status == ERROR else SUCCESS if status == FAILURE else FAILURE


class Once(_Finishing):
    name = "Once"

    def __init__(self, *a: Any):
        super().__init__(*a)
        self.once_key = Blackboard.private_var(self, "ONCE")

    def on_tick(self, tree: Tree, status: str) -> str:
        if tree.blackboard.get(self.once_key) is True:
            return FAILURE
        return super().on_tick(tree, status)

    def finish(self, tree: Tree, status: str) -> str:
        tree.blackboard.set(self.once_key, True)
        return SUCCESS


class Repeat(V2Node):
    name, type, children = "Repeat", "Decorator", 1

    def on_tick(self, tree: Tree, status: str) -> str:
        count = self.one_of(0, self.args.get("count"), MAX_SAFE_INTEGER)
        i = self._resumed_index(tree, status)
        return i if isinstance(i, str) else self._iterate(tree, i, count)


class _RetryUntil(V2Node):
    type, children = "Decorator", 1
    goal = SUCCESS

    def on_tick(self, tree: Tree, status: str) -> str:
        most = self.one_of(0, self.args.get("count"), MAX_SAFE_INTEGER)
        count = tree.resume(self)
        if isinstance(count, int) and not isinstance(count, bool):
            if status == ERROR:
                return ERROR
            if status == self.goal:
                return SUCCESS
            if count >= most:
                return FAILURE
            count += 1
        else:
            count = 1
        status = self.kids[0].tick(tree)
        if status == ERROR:
            return ERROR
        if status == self.goal:
            return SUCCESS
        return tree.yield_(self, count)


class RetryUntilSuccess(_RetryUntil):
    name, goal = "RetryUntilSuccess", SUCCESS


class RetryUntilFailure(_RetryUntil):
    name, goal = "RetryUntilFailure", FAILURE


class Timeout(V2Node):
    name, type, children = "Timeout", "Decorator", 1

    def on_tick(self, tree: Tree, status: str) -> str:
        stack, ctx = tree.stack, tree.context
        level = len(stack)
        last = tree.resume(self)
        if last is not None and ctx.time >= last["expired"]:
            last["stack"].drop(tree)  # and the dropped nodes' resume state (defect 1)
            return FAILURE
        status = _run_slice(tree, self.kids[0], None if last is None else last["stack"], level)
        if status == RUNNING:
            if last is None:
                time = self.one_of(0, self.args.get("time"), 0)
                last = {"stack": StackSlice(), "expired": ctx.time + time}
            stack.move(last["stack"], level)
            return tree.yield_(self, last)
        return status


class Delay(V2Node):
    name, type, children = "Delay", "Decorator", 1

    def on_tick(self, tree: Tree, status: str) -> str:
        delay = self.one_of(0, self.args.get("delay"), 0)
        bb = tree.blackboard
        keys = list(self.args.get("cacheVars") or [])
        cached = [bb.get(k) for k in keys]

        def fire() -> None:
            old = [bb.get(k) for k in keys]
            for k, v in zip(keys, cached):
                bb.set(k, v)
            level = len(tree.stack)
            if self.kids[0].tick(tree) == RUNNING:
                tree.stack.pop_to(level)
            for k, v in zip(keys, old):
                bb.set(k, v)

        tree.context.delay(delay, fire, tree)  # a new callback per tick, as in 1.3.0
        return SUCCESS


TREE_EVENTS = ("treeInterrupted", "treeBeforeTicked", "treeAfterTicked", "treeTickedSuccess",
               "treeTickedFailure", "treeCleaned")


class Listen(V2Node):
    name, type, children = "Listen", "Decorator", 1

    def _outputs(self, tree: Tree, target: Any, *args: Any) -> None:
        if self.out_names and self.out_names[0]:
            tree.blackboard.set(self.out_names[0], target)
        for i in range(1, len(self.out_names)):
            if self.out_names[i]:
                tree.blackboard.set(self.out_names[i], args[i - 1] if i - 1 < len(args) else None)

    def on_tick(self, tree: Tree, status: str) -> str:
        target = self.input[0] if self.input else None
        event = self.args.get("event")
        if event in TREE_EVENTS:
            if target is not None:
                self.warn(f"invalid target {_js_str(target)} for builtin event {event}")
            target = tree

        def callback(t: Any) -> Any:
            def run(*args: Any) -> None:
                self._outputs(tree, t, *args)
                level = len(tree.stack)
                if self.kids[0].tick(tree) == RUNNING:
                    tree.stack.pop_to(level)
            return run

        ctx = tree.context
        if target is not None:
            for t in (target if isinstance(target, list) else [target]):
                ctx.on(event, t, callback(t), tree)
        else:
            ctx.on(event, ctx, callback(None), tree)
        return SUCCESS


# ---- actions ------------------------------------------------------------------------------
class JustSuccess(V2Node):
    name, children = "JustSuccess", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        return SUCCESS


class JustFailure(V2Node):
    name, children = "JustFailure", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        return FAILURE


class Wait(V2Node):
    name, children = "Wait", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        t = tree.resume(self)
        if isinstance(t, (int, float)) and not isinstance(t, bool):
            return SUCCESS if tree.context.time >= t else RUNNING
        time = self.one_of(0, self.args.get("time"), 0)
        if self.args.get("random"):
            time += (float(tree.context.rng.random()) - 0.5) * self.args["random"]
        return tree.yield_(self, tree.context.time + time)


class WaitForEvent(V2Node):
    name, children = "WaitForEvent", 0

    def __init__(self, *a: Any):
        super().__init__(*a)
        self.trigger_key = Blackboard.temp_var(self, "trigger")
        self.expired_key = Blackboard.temp_var(self, "expired")

    def on_tick(self, tree: Tree, status: str) -> str:
        bb, ctx = tree.blackboard, tree.context
        tk, ek = self.trigger_key, self.expired_key
        triggered = bb.get(tk)
        expired = bb.get(ek)
        expired = ctx.time if expired is None else expired
        event = self.args.get("event")
        if triggered is True:
            bb.set(tk, None)
            bb.set(ek, None)
            return SUCCESS
        if triggered is None:
            bb.set(tk, False)
            bb.set(ek, ctx.time + 5)

            def fired(*_: Any) -> None:
                bb.set(tk, True)
                ctx.off(event, tree)
                ctx.off("treeInterrupted", tree)

            def interrupted(*_: Any) -> None:
                bb.set(tk, None)
                bb.set(ek, None)
                ctx.off(event, tree)
                ctx.off("treeInterrupted", tree)

            ctx.on(event, ctx, fired, tree)
            ctx.on("treeInterrupted", ctx, interrupted, tree)
        elif ctx.time >= expired:
            bb.set(ek, ctx.time + 5)
        return RUNNING


class Log(V2Node):
    name, children = "Log", 0
    PREFIX = {"info": "info", "debug": "debug", "warn": "warn", "error": "error"}

    def on_tick(self, tree: Tree, status: str) -> str:
        msg = self.input[0] if self.input else None
        level = self.args.get("level") or "log"
        kind = self.PREFIX.get(level, "log")
        parts = [f"behavior3 -> {kind}:", _js_str(self.args.get("message")),
                 "" if msg is None else _js_str(msg)]
        tree.context.log(kind, " ".join(parts))
        return SUCCESS


class Check(V2Node):
    name, type, children = "Check", "Condition", 0

    def __init__(self, *a: Any):
        super().__init__(*a)
        v = self.args.get("value")
        if not isinstance(v, str) or not v:
            self.throw("args.value is not a expr string")
        self.expr = self.context.compile(v)

    def on_tick(self, tree: Tree, status: str) -> str:
        from b3py.v2.expr import _truthy
        return SUCCESS if _truthy(self.expr.evaluate(tree.blackboard.values)) else FAILURE


# ---- conditions ---------------------------------------------------------------------------


def stand_in(name: str, kind: str) -> type[V2Node]:
    """A class for a palette node that has none (``declared=True``): actions and conditions
    succeed, composites run as Sequence, decorators return their child's status."""
    if kind == "Composite":
        return type(name, (Sequence,), {"name": name, "children": -1})

    if kind == "Decorator":  # (finishing with its child's status)
        return type(name, (_Finishing,), {"name": name, "type": kind, "children": 1})

    def leaf(self: V2Node, tree: Tree, status: str) -> str:
        return SUCCESS
    return type(name, (V2Node,), {"name": name, "type": kind, "children": None,
                                  "on_tick": leaf})


BUILTINS: dict[str, type[V2Node]] = {c.name: c for c in (
    Sequence, Selector, Parallel, Race, IfElse, Switch, Case, Watchdog,
    AlwaysFailure, AlwaysSuccess, AlwaysRunning, Assert, Invert, Once, Repeat,
    RetryUntilSuccess, RetryUntilFailure, Timeout, Delay, Filter, ForEach, Listen,
    JustSuccess, JustFailure, Wait, WaitForEvent, Log, Let, Calculate, Check, Concat,
    GetField, SetField, Index, Push, Now, RandomIndex, MathNode, IsNull, NotNull, Includes)}

__all__ = ["BUILTINS", "Stack"]

NODE_CLASSES.update(BUILTINS)  # every context knows them (b3py.v2 imports this module)
