"""The v2 runtime against the maintainers' own: npm behavior3 1.3.0 under Node ticks the same
built trees, and every tick must agree: the tree's status, the running node, the stack, the
blackboard's variables and the lines Log nodes print. Random trees over the built-in nodes with
scripted leaves, the samples, and the two 1.3.0 defects b3py fixes (each shown against 1.3.0)."""

from __future__ import annotations

import json
import random
import re
from pathlib import Path

import pytest
from helpers import run_v2_oracle

import b3py
from b3py import v2
from b3py.v2.expr import EvalError, Evaluator, ExprError
from b3py.v2.runtime import Context, Tree, V2Node

HERE = Path(__file__).resolve().parent
ORACLE = HERE / "oracle"
SAMPLES = HERE / "data" / "behavior3-v2-samples"


class Script(V2Node):
    """The oracle's scripted leaf (tests/oracle/run_v2.mjs): seq[k % len] on its k-th tick."""

    name, children = "Script", 0

    def on_tick(self, tree, status):
        key = "n" + self.id
        k = tree.blackboard.get(key) or 0
        tree.blackboard.set(key, k + 1)
        self.output.append(k)
        seq = self.args["seq"]
        return seq[k % len(seq)]


def run_ours(case: dict, traced: bool = False) -> dict:
    """The case ticked by b3py (``traced``: with a Tracer attached, every node through its
    driver)."""
    from b3py.v2.nodes import stand_in
    cur: list[list[str]] = [[]]  # the lines of the tick, and of the update after it
    extra = {n: stand_in(n, k) for n, k in (case.get("standins") or {}).items()}
    ctx = Context({"Script": Script, **extra}, log=lambda level, line: cur[0].append(line))
    try:
        name = case["tree"].get("name", "t")
        root = ctx.create(json.loads(json.dumps(case["tree"]["root"])), name)
    except Exception as e:  # noqa: BLE001
        return {"ok": False, "error": str(e)}
    tree = Tree(ctx, root, name)
    if traced:
        tree.trace(b3py.Tracer())
    ticks = []
    for i in range(case["ticks"]):
        cur[0] = lines = []
        status = tree.tick()
        for ev in case["events"].get(str(i), []):
            ctx.dispatch(ev)
        ticks.append({"status": status, "running": tree.running_node.id if tree.running_node
                      else None, "stack": [n.id for n in tree.stack.nodes],
                      "vars": _as_json(dict(sorted(tree.blackboard.user_values().items()))),
                      "lines": lines})
        ctx.update(case["dt"])
    for t in ticks:  # a tree's id counts the trees the process made: not comparable
        t["lines"] = [re.sub(r"tree_id:\d+", "tree_id:*", x) for x in t["lines"]]
    return {"ok": True, "ticks": ticks}


def _as_json(v):
    """A value as JSON.stringify writes it, as the oracle's output reads it back: NaN and
    ±Infinity are null."""
    import math
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, int) and not isinstance(v, bool) and abs(v) >= 2 ** 53:
        return float(v)  # (JSON writes 3.3e20 as 333333333333333300000: read back an int)
    if isinstance(v, dict):
        return {k: _as_json(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_as_json(x) for x in v]
    return v


def run_theirs(cases: list[dict]) -> list[dict]:
    out = run_v2_oracle("run_v2.mjs", cases)
    for r in out:
        for t in r.get("ticks", []):
            t["vars"] = _as_json(t["vars"])
            t["lines"] = [re.sub(r"tree_id:\d+", "tree_id:*", x) for x in t["lines"]]
    return out


# ---- random trees -------------------------------------------------------------------------
class Gen:
    """Random built trees over the built-in nodes whose 1.3.0 behaviour is not one of its two
    defects (Race and Timeout drop running children; a Watchdog condition must not run)."""

    STATUSES = ["success", "failure", "running", "error"]  # ([:2] where a leaf must not run)

    def __init__(self, seed: int):
        self.rng = random.Random(seed)
        self.next = 0

    def node(self, name: str, children=(), args=None, input=(), output=()) -> dict:
        self.next += 1
        return {"id": str(self.next), "name": name, "args": args or {}, "input": list(input),
                "output": list(output), "children": list(children)}

    def leaf(self, running: bool = True) -> dict:
        r = self.rng.random()
        if r < 0.5:
            seq = [self.rng.choice(self.STATUSES if running else self.STATUSES[:2])
                   for _ in range(self.rng.randint(1, 4))]
            # (no output slot: a plain node, whose driver its Sequence or Selector runs inline)
            out = self.rng.choice([["a"], ["b"], [""], []])
            return self.node("Script", args={"seq": seq}, output=out)
        if r < 0.6:
            return self.node(self.rng.choice(["JustSuccess", "JustFailure"]))
        if r < 0.7 and running:
            return self.node("Wait", args={"time": self.rng.choice([0, 0.5, 1])})
        if r < 0.8:
            return self.node("Log", args={"message": f"m{self.next + 1}"},
                             input=[self.rng.choice(["a", ""])])
        if r < 0.9:
            return self.node("Check", args={"value": self.rng.choice(
                ["a > 0", "b == 1", "a + b > 2", "true", "a >= 2 && b < 3",
                 "x.y > 0"])})  # (x.y throws: reading a property of undefined)
        return self.node("Let", args={"value": self.rng.choice([1, 2, "x", 0])},
                         output=[self.rng.choice(["a", "b"])])

    def tree(self, depth: int) -> dict:
        if depth <= 0 or self.rng.random() < 0.25:
            return self.leaf()
        r = self.rng.random()
        kids = lambda lo, hi: [self.tree(depth - 1) for _ in range(self.rng.randint(lo, hi))]  # noqa: E731
        if r < 0.22:
            return self.node("Sequence", kids(1, 4))
        if r < 0.40:
            return self.node("Selector", kids(1, 4))
        if r < 0.50:
            return self.node("Parallel", kids(1, 3))
        if r < 0.57:
            return self.node("IfElse", kids(3, 3))
        if r < 0.62:
            return self.node("Watchdog", [self.leaf(running=False), self.tree(depth - 1),
                                          self.tree(depth - 1)])
        if r < 0.67:
            cases = [self.node("Case", [self.tree(depth - 1), self.tree(depth - 1)])
                     for _ in range(self.rng.randint(1, 3))]
            return self.node("Switch", cases)
        deco = self.rng.choice(["AlwaysSuccess", "AlwaysFailure", "Invert", "Once", "Repeat",
                                "RetryUntilSuccess", "RetryUntilFailure", "AlwaysRunning"])
        args = {"count": self.rng.randint(1, 3)} if deco in ("Repeat", "RetryUntilSuccess",
                                                            "RetryUntilFailure") else {}
        return self.node(deco, [self.tree(depth - 1)], args=args)


def random_cases(n: int, seed: int = 0) -> list[dict]:
    out = []
    for i in range(n):
        g = Gen(seed * 100_000 + i)
        root = g.node("Sequence", [g.tree(g.rng.randint(1, 4)) for _ in range(g.rng.randint(1, 3))])
        out.append({"tree": {"name": "t", "root": root}, "ticks": 12,
                    "dt": g.rng.choice([0.25, 0.5, 1.0]), "events": {}})
    return out


def _compare(cases: list[dict], theirs: list[dict]) -> list[str]:
    bad = []
    for i, (c, t) in enumerate(zip(cases, theirs)):
        o = run_ours(c)
        if o != t:
            for k, (a, b) in enumerate(zip(o.get("ticks", []), t.get("ticks", []))):
                if a != b:
                    bad.append(f"case {i}, tick {k + 1}:\n  b3py  {a}\n  1.3.0 {b}\n  tree "
                               f"{json.dumps(c['tree'])[:1500]}")
                    break
            else:
                bad.append(f"case {i}: b3py {str(o)[:300]} / 1.3.0 {str(t)[:300]}")
    return bad


def test_random_trees_tick_as_behavior3_1_3_0_does():
    cases = random_cases(400)
    theirs = run_theirs(cases)
    bad = _compare(cases, theirs)
    assert not bad, f"{len(bad)} of {len(cases)} trees differ; first:\n" + "\n".join(bad[:3])
    # the trees exercise what they should: running, resuming, interrupts, logs, variables
    flat = [t for r in theirs for t in r["ticks"]]
    assert sum(t["status"] == "running" for t in flat) > 500
    assert any(t["status"] == "interrupted" for t in flat)  # a Check on a missing variable
    assert sum(bool(t["lines"]) for t in flat) > 200 and sum(bool(t["vars"]) for t in flat) > 1000


def test_wide_and_traced_composites_tick_as_behavior3_1_3_0_does():
    """A Sequence or Selector wider than b3py.v2.compiled unrolls runs its loop, a traced tree
    runs every node's driver, the others the compiled code: all three as 1.3.0 ticks."""
    from b3py.v2.compiled import MAX_CHILDREN
    cases = []
    for i in range(30):
        g = Gen(7000 + i)
        seqs = [["success"], ["success"], ["success", "running"], ["success", "failure"],
                ["running", "success", "success"]]
        wide = [g.node(g.rng.choice(["Sequence", "Selector"]),
                       [g.node("Script", args={"seq": g.rng.choice(seqs)},
                               output=g.rng.choice([[], ["a"]])) if g.rng.random() < 0.8
                        else g.tree(2) for _ in range(MAX_CHILDREN + g.rng.randint(1, 5))])
                for _ in range(2)]
        cases.append({"tree": {"name": "t", "root": g.node("Sequence", [g.tree(2), *wide])},
                      "ticks": 12, "dt": 0.5, "events": {}})
    theirs = run_theirs(cases)
    for traced in (False, True):
        bad = [f"case {i}: b3py {str(o)[:300]} / 1.3.0 {str(t)[:300]}"
               for i, (c, t) in enumerate(zip(cases, theirs))
               if (o := run_ours(c, traced)) != t]
        assert not bad, f"traced={traced}: {len(bad)} of {len(cases)} differ:\n" + "\n".join(bad[:2])
    deep = [len(t["stack"]) for r in theirs for t in r["ticks"] if t["status"] == "running"]
    assert deep, "no tick ended running: the wide composites were not resumed"


def test_sequences_and_selectors_run_compiled_up_to_their_limit():
    """A Sequence or Selector runs generated code (b3py.v2.compiled) unless it has more
    children than MAX_CHILDREN; then the loop (the speed, not the meaning: both are checked
    against 1.3.0 above)."""
    from b3py.v2.compiled import MAX_CHILDREN
    g = Gen(5)
    for name in ("Sequence", "Selector"):
        for n, compiled in ((1, True), (MAX_CHILDREN, True), (MAX_CHILDREN + 1, False)):
            kids = [g.node("JustSuccess" if name == "Sequence" else "JustFailure")
                    for _ in range(n)]
            ctx = Context(log=lambda level, line: None)
            root = ctx.create({"id": "r", "name": name, "children": kids}, "t")
            tree = Tree(ctx, root, "t")
            assert tree.tick() == ("success" if name == "Sequence" else "failure")
            run = root._run
            assert bool(run) is compiled, (name, n, run)
            if compiled:
                assert run.__code__.co_filename.startswith(f"<b3py v2 compiled {name}")


DATA_VALUES = [[-3], "", " 12 ", "abc", [1, 2, 3], {"a": 1, "b": "x"}, 0, 2.5, True, False, "3",
               [], {}, "0x10", [[2]], ["a", "b"], -7, 1e21, "1e3", [None], "Infinity"]
ONE_ARG = ("abs", "ceil", "floor", "sqrt", "round", "sign")


class DataGen:
    """Random trees of the data nodes over values of every JSON type (strings that JavaScript's
    Number() reads and does not, arrays, objects, booleans, huge numbers): Let nodes set four
    variables, then data nodes each under AlwaysSuccess, then a Log of their outputs. Math's
    log and atan2 (and the trigonometric ops) are not made: V8's fdlibm and the C library differ
    in the last bit of some results."""

    def __init__(self, seed: int):
        self.rng = random.Random(seed)
        self.next = 0

    def node(self, name, children=(), args=None, input=(), output=()):
        self.next += 1
        return {"id": str(self.next), "name": name, "args": args or {}, "input": list(input),
                "output": list(output), "children": list(children)}

    def var(self) -> str:
        return self.rng.choice(["v0", "v1", "v2", "v3"])

    def data(self) -> dict:
        pick, v = self.rng.choice, self.var
        r = pick(["Math", "ForEach", "Filter", "GetField", "Index", "Concat", "Includes",
                  "IsNull", "NotNull", "Push", "SetField", "Calculate", "Now", "RandomIndex"])
        if r == "Now":
            return self.node("Now", output=["now"])
        if r == "RandomIndex":  # (over arrays of one value: the random pick cannot differ)
            return self.node("RandomIndex", input=["same"], output=["r"])
        if r == "Math":
            op = pick([*ONE_ARG, "min", "max", "sum", "average", "product", "pow"])
            n = 2 if op == "pow" else 1 if op in ONE_ARG else self.rng.randint(1, 3)
            return self.node("Math", args={"op": op}, input=[v() for _ in range(n)],
                             output=["m"])
        if r == "ForEach":
            each = self.node("Log", args={"message": "each", "level": "info"}, input=["x"])
            return self.node("ForEach", [each], input=[v()], output=["x", "i"])
        if r == "Filter":
            return self.node("Filter", [self.node("NotNull", input=["x"])], input=[v()],
                             output=["x", "f"])
        if r == "GetField":
            return self.node("GetField", args={"field": pick(["a", "b", "length", "0"])},
                             input=[v(), ""], output=["g"])
        if r == "Index":
            return self.node("Index", args={"index": pick([0, 1, 5])}, input=[v(), ""],
                             output=["ix"])
        if r == "Concat":
            return self.node("Concat", input=[v(), v()], output=["c"])
        if r == "Includes":
            return self.node("Includes", input=[v(), v()])
        if r in ("IsNull", "NotNull"):
            return self.node(r, input=[v()])
        if r == "Push":  # (the element from its own variable: no array pushed into itself)
            return self.node("Push", input=[v(), "e"])
        if r == "SetField":
            return self.node("SetField", args={"field": "a", "value": pick([1, "z"])},
                             input=[v(), "", ""])
        return self.node("Calculate", args={"value": pick(["v0 + 1", "v1 * 2", "-v2", "v3 / 2"])},
                         output=["calc"])


def data_cases(n: int, seed: int = 0) -> list[dict]:
    out = []
    for i in range(n):
        g = DataGen(seed * 100_000 + i)
        kids = [g.node("Let", args={"value": g.rng.choice(DATA_VALUES)}, input=[""],
                       output=[f"v{k}"]) for k in range(4)]
        kids.append(g.node("Let", args={"value": g.rng.choice([1, "s", True, 2.5])}, input=[""],
                           output=["e"]))
        kids.append(g.node("Let", args={"value": g.rng.choice([["x", "x"], [], {"a": 1}, 5])},
                           input=[""], output=["same"]))
        kids += [g.node("AlwaysSuccess", [g.data()]) if g.rng.random() < 0.85 else
                 g.node("Assert", [g.data()], args={"message": "assert failed"})
                 for _ in range(g.rng.randint(1, 4))]
        kids.append(g.node("Log", args={"message": "vars", "level": "info"},
                           input=["m", "g", "ix", "c", "calc", "now", "r"]))
        out.append({"tree": {"name": "t", "root": g.node("Sequence", kids)}, "ticks": 2,
                    "dt": 0.5, "events": {}})
    return out


def test_random_data_node_trees_tick_as_behavior3_1_3_0_does():
    """ForEach, Filter, Math, GetField, SetField, Index, Concat, Push, Includes, IsNull,
    NotNull, Calculate, Now, RandomIndex and Assert coerce their inputs as 1.3.0 (JavaScript)
    does."""
    cases = data_cases(1200)
    theirs = run_theirs(cases)
    bad = _compare(cases, theirs)
    assert not bad, f"{len(bad)} of {len(cases)} trees differ; first:\n" + "\n".join(bad[:3])
    lines = [x for r in theirs for t in r.get("ticks", []) for x in t["lines"]]
    assert sum("result is NaN: NaN" in x for x in lines) > 20  # the coercions are exercised
    assert sum("invalid" in x for x in lines) > 100
    assert sum(x.startswith("behavior3 -> info: each") for x in lines) > 100
    ticks = [t for r in theirs for t in r.get("ticks", [])]
    assert sum("assert failed" in x for x in lines) > 50  # Assert over failing children
    assert sum("now" in t["vars"] for t in ticks) > 50 and sum(t["vars"].get("r") == "x"
                                                                 for t in ticks) > 20


SAMPLE_RUNS = {
    # file: what it does in its first ticks (with stand-ins that succeed for the palette's own
    # game nodes), as behavior3 1.3.0 does it too
    "zhongfq-behavior3-ts@f905669/example/test-parallel.json":
        ["running"] * 4 + ["success"] + ["running"] * 4 + ["success"],
    "zhongfq-behavior3-ts@f905669/example/hero.json": ["success"] + ["running"] * 9,
    "zhandouxiaojiji-behavior3editor@9d0261f/sample/workdir/hero.json": ["running"] * 10,
    "codetypess-vscode-behavior3@c4779a0/sample/vars/subtree.json": ["success"] * 10,
    "codetypess-vscode-behavior3@c4779a0/sample/vars/declare-core.json":
        ["running", "success"] * 5,
}


def _sample_case(rel: str) -> dict:
    from b3py.v2.build import build_tree
    from b3py.v2.nodes import BUILTINS
    proj = v2.open_tree(SAMPLES / rel)
    standins = {n: d.type for n, d in proj.palette.defs.items() if n not in BUILTINS}
    return {"tree": build_tree(proj.tree, proj.palette), "ticks": 10, "dt": 0.5, "events": {},
            "standins": standins}


@pytest.mark.parametrize("rel", sorted(SAMPLE_RUNS))
def test_the_samples_tick_as_behavior3_1_3_0_does(rel):
    case = _sample_case(rel)
    theirs = run_theirs([case])
    assert theirs[0]["ok"], theirs
    assert [t["status"] for t in theirs[0]["ticks"]] == SAMPLE_RUNS[rel]
    assert not _compare([case], theirs)
    tree = v2.load(SAMPLES / rel, declared=True)  # the same through the public API
    tree.context.log = lambda level, line: None
    got = []
    for _ in range(10):
        got.append(tree.tick())
        tree.context.update(0.5)
    assert got == SAMPLE_RUNS[rel]


@pytest.mark.parametrize("rel", ["zhandouxiaojiji-behavior3editor@9d0261f/sample/vars/test-vars.json",
                                 "codetypess-vscode-behavior3@c4779a0/sample/vars/test-vars.json"])
def test_a_sample_made_for_another_runtime_fails_to_load_as_in_1_3_0(rel):
    """These files use the editor's older palette, where Listen takes an argument `builtin`
    and no child; behavior3 1.3.0's Listen needs a child, and both runtimes refuse the tree."""
    case = _sample_case(rel)
    theirs = run_theirs([case])[0]
    ours = run_ours(case)
    assert not theirs["ok"] and not ours["ok"]
    assert "Listen" in theirs["error"] and "at least 1 children are required" in theirs["error"]
    assert ours["error"] == theirs["error"]


def test_events_and_timers_as_behavior3_1_3_0_does():
    g = Gen(1)
    root = g.node("Sequence", [
        g.node("Listen", [g.node("Log", args={"message": "after"})],
               args={"event": "treeAfterTicked"}),
        g.node("Delay", [g.node("Log", args={"message": "delayed"})], args={"delay": 1}),
        g.node("Parallel", [g.node("WaitForEvent", args={"event": "go"}),
                            g.node("Wait", args={"time": 0.5})]),
        g.node("Log", args={"message": "done"})])
    cases = [{"tree": {"name": "t", "root": root}, "ticks": 8, "dt": 0.5,
              "events": {"3": ["go"]}}]
    theirs = run_theirs(cases)
    assert theirs[0]["ok"], theirs
    assert not _compare(cases, theirs)
    lines = [x for t in theirs[0]["ticks"] for x in t["lines"]]
    assert "behavior3 -> log: done " in lines and "behavior3 -> log: delayed " in lines


def test_defect_1_race_leaves_no_stale_resume_state():
    """1.3.0: when Race's winner succeeds, the losers' running nodes are dropped but keep their
    saved state; activated again they resume it ("unexpected status error") and the tree is
    interrupted. b3py drops the state with the nodes: the second activation starts fresh."""
    g = Gen(2)
    loser = g.node("Sequence", [g.node("Script", args={"seq": ["running"]}),
                                g.node("JustSuccess")])
    root = g.node("Repeat", [g.node("Race", [g.node("Script", args={"seq": ["success"]}),
                                             loser])], args={"count": 3})
    # the winner answers second time round: tick 1 both run, then the winner succeeds
    root["children"][0]["children"][0]["args"]["seq"] = ["running", "success"]
    case = {"tree": {"name": "t", "root": root}, "ticks": 6, "dt": 0.5, "events": {}}
    theirs = run_theirs([case])[0]
    ours = run_ours(case)
    assert "interrupted" in [t["status"] for t in theirs["ticks"]], theirs
    assert "interrupted" not in [t["status"] for t in ours["ticks"]], ours


def test_defect_2_watchdog_with_a_running_condition_ends_the_tick():
    g = Gen(3)
    root = g.node("Watchdog", [g.node("Script", args={"seq": ["running"]}),
                               g.node("JustSuccess"), g.node("JustFailure")])
    lines: list[str] = []
    ctx = Context({"Script": Script}, log=lambda lv, line: lines.append(line))
    tree = Tree(ctx, ctx.create(root, "t"), "t")
    assert [tree.tick() for _ in range(3)] == ["failure"] * 3  # error reaches the tree as failure
    assert len(tree.stack) == 0  # the condition does not stay on the stack
    assert lines.count("t->Watchdog#4: unexpected status error: running") == 3


def test_expressions_evaluate_as_behavior3_1_3_0_does():
    rng = random.Random(3)
    atoms = ["a", "b", "c", "0", "1", "2", "3.5", "true", "false", "'s'", "t", "o.x", "o.y",
             "t[0]", "t[1]", "o.t[1]", "u[0].x", "o.n"]
    ops = ["+", "-", "*", "/", "%", ">", ">=", "<", "<=", "==", "!=", "&&", "||", "&", "|",
           "<<", ">>", ">>>", "?", ":", "!", "(", ")"]
    cases = []
    for _ in range(2000):
        toks = [rng.choice(atoms) if i % 2 == 0 else rng.choice(ops)
                for i in range(rng.randint(1, 7))]
        env = {"a": rng.choice([0, 1, 2, -3, 2.5]), "b": rng.choice([0, 1, 7, True, "x"]),
               "c": rng.choice([4, 0.5, -1]), "t": [1, 2],
               "o": {"x": 3, "y": "a", "t": [5, 6], "n": None}, "u": [{"x": 9}]}
        cases.append([" ".join(toks), env])
    theirs = run_v2_oracle("run_eval.mjs", cases, timeout=120)
    diff = []
    for (e, env), t in zip(cases, theirs):
        try:
            v, ok = Evaluator(e).evaluate(env), True
            if isinstance(v, float) and v != v:
                v = "NaN"
            elif v in (float("inf"), float("-inf")):
                v = "Infinity" if v > 0 else "-Infinity"
        except (ExprError, EvalError):
            v, ok = None, False
        same = ok == t["ok"] and (not ok or (v == t["value"] and isinstance(v, bool) ==
                                             isinstance(t["value"], bool)))
        if not same:
            diff.append((e, env, ok, v, t))
    assert not diff, diff[:5]
    assert sum(t["ok"] for t in theirs) > 500


def test_load_and_tick_a_sample_from_the_command_line():
    from b3py.cli.main import cli
    from click.testing import CliRunner
    f = SAMPLES / "zhongfq-behavior3-ts@f905669/example/test-parallel.json"
    r = CliRunner().invoke(cli, ["tick", str(f), "--ticks", "5", "--dt", "0.5"])
    assert r.exit_code == 0, r.output
    assert "tick 5: success" in r.output and "behavior3 -> info: wait 2s complete!!!" in r.output


def test_tick_options_a_v2_tree_has_no_use_for_are_refused_by_name(tmp_path):
    # a classic tree's options (a trace, a target, a clock...) given with a v2 tree are an
    # error naming them, not silently ignored
    from b3py.cli.main import cli
    from click.testing import CliRunner
    f = SAMPLES / "zhongfq-behavior3-ts@f905669/example/test-parallel.json"
    (tmp_path / "w.json").write_text("{}")
    # (issue 20: --trace applies to v2 trees now, and is no longer refused)
    r = CliRunner().invoke(cli, ["tick", str(f), "--clock-step", "5",
                                 "--target", str(tmp_path / "w.json")])
    assert r.exit_code == 2, r.output
    assert "is a Behavior3 v2 tree: --target, --clock-step do not apply" in r.output
    assert "--dt" in r.output and "Traceback" not in r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.json"]  # nothing written
    r = CliRunner().invoke(cli, ["tick", str(f), "--compat", "behavior3js"])
    assert r.exit_code == 2 and "--compat does not apply" in r.output, r.output
    r = CliRunner().invoke(cli, ["tick", str(f), "--seed", "3", "--dt", "1"])  # its own options
    assert r.exit_code == 0 and "tick 1: running" in r.output, r.output


@pytest.mark.parametrize("rel", ["zhongfq-behavior3-ts@f905669/example/hero.json"])
def test_a_tree_with_game_nodes_needs_their_classes(rel):
    from b3py.errors import LoadError
    with pytest.raises(LoadError) as e:
        v2.load(SAMPLES / rel)
    assert "no class for node 'FindEnemy'" in str(e.value) and "/root/children/" in str(e.value)


def test_the_worked_example_in_docs_v2(tmp_path):
    """docs/v2.md's MoveToTarget runs as the text says: it moves, yields, arrives, writes the
    arrival time; `limit` from the input slot when it names a variable."""
    import re as _re
    text = (HERE.parent / "docs" / "v2.md").read_text()
    code = _re.search(r"```python\n(from b3py import v2\nfrom b3py.v2.runtime import NO_DEFAULT.*?)"
                      r"\ntree = v2.load", text, _re.S).group(1)
    ns: dict = {}
    exec(compile(code, "docs/v2.md", "exec"), ns)  # the documentation's own code
    cls = ns["MoveToTarget"]
    ctx = Context({"MoveToTarget": cls})
    cfg = {"id": "1", "name": "MoveToTarget", "args": {"speed": 1.0}, "input": ["goal", ""],
           "output": ["arrived"], "children": []}
    tree = Tree(ctx, ctx.create(cfg, "walk"), "walk")
    tree.blackboard.set("goal", 3.0)
    got = []
    for _ in range(4):
        got.append(tree.tick())
        ctx.update(1.0)
    assert got == ["running", "running", "success", "success"]  # there already
    # arrived at t=2; tick 4 (t=3) finds it there and succeeds again, writing its time
    assert tree.blackboard.get("arrived") == 3.0 and tree.blackboard.get("pos") == 3.0
    assert cls.descriptor()["input"] == ["target", "limit?"]


def test_v2_classes_go_in_the_same_registry(tmp_path, monkeypatch):
    from b3py.cli.main import cli
    from click.testing import CliRunner

    import b3py

    class Hello(V2Node):
        name, children = "Hello", 0
        palette = {"desc": "says hello", "args": [{"name": "who", "type": "string"}]}

        def on_tick(self, tree, status):
            self.context.log("log", f"hello {self.args['who']}")
            return "success"

    reg = b3py.Registry([Hello])
    assert reg.v2_classes() == {"Hello": Hello} and "Hello" not in reg  # not a classic node
    f = tmp_path / "t.json"
    f.write_text(json.dumps({"name": "t", "root": {"id": 1, "name": "Sequence", "children": [
        {"id": 2, "name": "Hello", "args": {"who": "you"}}]}}))
    (tmp_path / "node-config.b3-setting").write_text(json.dumps([Hello.descriptor(),
                                                                  {"name": "Sequence",
                                                                   "type": "Composite"}]))
    lines = []
    tree = v2.load(f, nodes=reg)
    tree.context.log = lambda lv, line: lines.append(line)
    assert tree.tick() == "success" and lines == ["hello you"]
    (tmp_path / "mynodes.py").write_text("from b3py.v2.runtime import V2Node\n"
                                         "class Hello(V2Node):\n    name, children = 'Hello', 0\n"
                                         "    palette = {'desc': 'says hello'}\n"
                                         "    def on_tick(self, tree, status):\n"
                                         "        return 'success'\nNODES = [Hello]\n")
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(cli, ["nodes", "--format", "v2", "--nodes", "mynodes:NODES"])
    assert r.exit_code == 0, r.output
    assert {"name": "Hello", "type": "Action", "children": 0, "desc": "says hello"} in \
        json.loads(r.output)
    r = CliRunner().invoke(cli, ["tick", str(f), "--nodes", "mynodes:NODES", "--ticks", "1"])
    assert r.exit_code == 0 and "tick 1: success" in r.output, r.output


def _timed_cases() -> list[dict]:
    """Timeout, Wait and Delay with limits the context's steps land on exactly."""
    out = []
    g = Gen(99)
    for limit in (0.5, 1.0, 1.5, 2.0):
        for dt in (0.25, 0.5, 1.0):
            for inner in (limit - dt, limit, limit + dt, 10.0):
                if inner < 0:
                    continue
                wait = g.node("Wait", args={"time": inner})
                timeout = g.node("Timeout", [wait], args={"time": limit})
                log = g.node("Log", args={"message": "after", "level": "info"})
                out.append({"tree": {"name": "t", "root": g.node("Sequence", [timeout, log])},
                            "ticks": 10, "dt": dt, "events": {}})
            delayed = g.node("Log", args={"message": "fired", "level": "info"})
            root = g.node("Sequence", [g.node("Delay", [delayed], args={"delay": limit}),
                                       g.node("Wait", args={"time": limit})])
            out.append({"tree": {"name": "t", "root": root}, "ticks": 10, "dt": dt,
                        "events": {}})
    return out


def test_time_nodes_at_their_exact_boundary_as_behavior3_1_3_0_does():
    """A Timeout expiring, a Wait ending and a Delay firing on the very step their time is
    reached, compared tick for tick with 1.3.0 until the first time the tree is not running
    (after an expired Timeout, 1.3.0 keeps the dropped child's stale state: b3py's defect 1)."""
    cases = _timed_cases()
    theirs = run_theirs(cases)
    bad = []
    for i, (c, t) in enumerate(zip(cases, theirs)):
        o = run_ours(c)
        assert o["ok"] and t["ok"], (o, t)
        for k, (a, b) in enumerate(zip(o["ticks"], t["ticks"])):
            if a != b:
                bad.append(f"case {i}, tick {k + 1}: b3py {a} / 1.3.0 {b}")
                break
            if b["status"] != "running":
                break
    assert not bad, "\n".join(bad[:3])
    finished = [next(k for k, x in enumerate(r["ticks"]) if x["status"] != "running")
                for r in theirs if any(x["status"] != "running" for x in r["ticks"])]
    assert len(finished) > 30 and len(set(finished)) > 3  # the limits fall on several ticks


def test_agents_of_one_loaded_tree_tick_as_trees_loaded_one_by_one():
    """Tree.agent(): many NPCs from one load, each exactly as if loaded on its own."""
    rel = "zhongfq-behavior3-ts@f905669/example/test-parallel.json"
    lines: list = []
    base = v2.load(SAMPLES / rel)
    base.context.log = lambda level, line: lines.append(line)
    agents = [base.agent() for _ in range(3)]
    assert len({id(a.blackboard) for a in agents}) == 3 and all(a.root is base.root for a in agents)
    alone = [v2.load(SAMPLES / rel) for _ in range(3)]
    for t in alone:
        t.context.log = lambda level, line: None
    for k in range(12):
        for i, (a, b) in enumerate(zip(agents, alone)):
            if k < i:  # agents start on different ticks: their progress stays their own
                continue
            assert a.tick() == b.tick(), (k, i)
            assert [n.id for n in a.stack.nodes] == [n.id for n in b.stack.nodes], (k, i)
            assert a.blackboard.user_values() == b.blackboard.user_values(), (k, i)
        base.context.update(0.5)
        for t in alone:
            t.context.update(0.5)
