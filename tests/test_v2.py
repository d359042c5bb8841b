"""Behavior3 v2 files: every sample reads, checks and builds; subtrees and overrides resolve as the
VS Code editor resolves them; every problem of a file in one pass with its pointer; the
expression checker agrees with npm behavior3 1.3.0's own."""

from __future__ import annotations

import json
import random
import sys
from pathlib import Path

import pytest
from b3py.cli.main import cli
from click.testing import CliRunner
from helpers import run_v2_oracle

import b3py
from b3py import v2
from b3py.v2 import expr
from b3py.v2.build import build_tree, dumps

HERE = Path(__file__).resolve().parent
V2 = HERE / "data" / "behavior3-v2-samples"
EDITOR = V2 / "zhandouxiaojiji-behavior3editor@9d0261f" / "sample"
VSCODE = V2 / "codetypess-vscode-behavior3@c4779a0" / "sample"
RUNTIME = V2 / "zhongfq-behavior3-ts@f905669" / "example"

GENERATIONS = {
    "zhandouxiaojiji-behavior3editor@9d0261f/sample/workdir/hero.json": "1.8",
    "zhandouxiaojiji-behavior3editor@9d0261f/sample/vars/test-vars.json": "1.8",
    "zhandouxiaojiji-behavior3editor@9d0261f/sample/vars/test-subtree.json": "1.8.5-2.0",
    "zhandouxiaojiji-behavior3editor@9d0261f/sample/vars/declare-core.json": "1.8",
    "zhandouxiaojiji-behavior3editor@9d0261f/sample/vars/declare-vars.json": "1.8",
    "codetypess-vscode-behavior3@c4779a0/sample/vars/test-vars.json": "1.8.5-2.0",
    "codetypess-vscode-behavior3@c4779a0/sample/vars/test-subtree.json": "1.8.5-2.0",
    "codetypess-vscode-behavior3@c4779a0/sample/vars/subtree.json": "1.8.5-2.0",
    "codetypess-vscode-behavior3@c4779a0/sample/vars/declare-core.json": "1.8",
    "codetypess-vscode-behavior3@c4779a0/sample/vars/declare-vars.json": "1.8",
    "zhongfq-behavior3-ts@f905669/example/hero.json": "pre-1.8",
    "zhongfq-behavior3-ts@f905669/example/test-parallel.json": "pre-1.8",
}


def node_by(root, name: str, **args):
    for n in root.walk():
        if n.name == name and all((n.data.get("args") or {}).get(k) == v for k, v in args.items()):
            return n
    raise AssertionError(f"no {name} {args} in\n" + "\n".join(n.name for n in root.walk()))


def write(p: Path, data) -> Path:
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(data, ensure_ascii=False, indent=2))
    return p


@pytest.mark.parametrize("rel", sorted(GENERATIONS))
def test_every_sample_reads_checks_and_builds_clean(rel):
    proj = v2.open_tree(V2 / rel)
    assert proj.palette is not None, "the palette beside the workspace was not found"
    assert proj.tree.main.generation == GENERATIONS[rel]
    assert proj.problems == [], "\n".join(map(str, proj.problems))
    out = build_tree(proj.tree, proj.palette)
    ids = [n["id"] for n in _walk(out["root"])]
    prefix = proj.tree.main.data.get("prefix") or ""
    assert ids == [f"{prefix}{i}" for i in range(1, len(ids) + 1)]  # depth-first from 1
    text = dumps(out)
    assert "$" not in "".join(k for n in _walk(out["root"]) for k in n)
    assert json.loads(text) == out and not text.endswith("\n")


def _walk(n):
    yield n
    for c in n.get("children", []):
        yield from _walk(c)


def test_overrides_apply_innermost_first_and_the_outer_patch_wins():
    """The spec's example: test-vars.json patches Rc5aDruW5M (a MoveToPos in subtree.json),
    which test-subtree.json also patches; the outer {x: 6, y: 8} wins over {x: 4, y: 5}."""
    inner = v2.open_tree(VSCODE / "vars" / "test-subtree.json").tree.root
    assert node_by(inner, "MoveToPos").data["args"] == {"x": 4, "y": 5}
    root = v2.open_tree(VSCODE / "vars" / "test-vars.json").tree.root
    move = node_by(root, "MoveToPos")
    assert move.data["args"] == {"x": 6, "y": 8}
    assert move.file.endswith("vars/subtree.json")  # the node is still the subtree's
    assert move.arg_src["x"][1] == "/$override/Rc5aDruW5M/args/x"  # the value is the patch's
    assert node_by(root, "Log").data["args"]["message"] == "helloxxxx"
    clear = [n for n in root.walk() if n.name == "Clear"]
    assert ["target"] in [c.data.get("output") for c in clear]


def test_generation_2_1_with_uuid_variables_and_overrides(tmp_path):
    """A 2.1+ work folder written from the spec: uuid ids, variables {imports, locals},
    overrides by uuid, a disabled node, $-keys and a prefix."""
    shutil_palette(tmp_path)
    write(tmp_path / "vars.json", {"version": "2.1.0", "name": "vars", "root": {
        "uuid": "v0", "id": "1", "name": "Sequence"},
        "variables": {"imports": [], "locals": [{"name": "hp", "desc": ""}]}})
    write(tmp_path / "sub" / "attack.json", {"version": "2.2.0", "name": "attack", "root": {
        "uuid": "s0", "id": "1", "name": "Sequence", "children": [
            {"uuid": "s1", "id": "2", "name": "Wait", "args": {"time": 1}},
            {"uuid": "s2", "id": "3", "name": "Log", "args": {"message": "hit"},
             "$status": 7}]}})
    main = write(tmp_path / "main.json", {
        "version": "2.2.0", "name": "renamed-on-build", "prefix": "M", "export": True,
        "variables": {"imports": ["vars.json"], "locals": [{"name": "target", "desc": ""}]},
        "overrides": {"s1": {"args": {"time": 2.5}}, "s2": {"disabled": True}},
        "root": {"uuid": "m0", "id": "1", "name": "Sequence", "children": [
            {"uuid": "m1", "id": "2", "name": "Sequence", "path": "sub/attack.json"},
            {"uuid": "m2", "id": "3", "name": "Calculate", "args": {"value": "hp * 2"},
             "output": ["target"]}]}})
    proj = v2.open_tree(main)
    assert proj.tree.main.generation == "2.1+"
    assert proj.problems == [], "\n".join(map(str, proj.problems))
    out = build_tree(proj.tree, proj.palette)
    assert out["name"] == "main" and "overrides" not in out and out["variables"]["imports"]
    # the VS Code editor's build model: these keys (written sorted); its version; no empty
    # desc; export because the file has a boolean there (issue 24 changed this assertion: the
    # editors' own build, run on the same files, decides)
    assert sorted(out) == ["custom", "export", "group", "name", "prefix", "root", "variables",
                           "version"]
    assert out["version"] == "2.2.0" and out["export"] is True
    nodes = list(_walk(out["root"]))
    assert [n["id"] for n in nodes] == ["M1", "M2", "M3", "M4", "M5"]
    assert all("uuid" not in n and "$status" not in n for n in nodes)
    wait = next(n for n in nodes if n["name"] == "Wait")
    assert wait["args"] == {"time": 2.5}
    log = next(n for n in nodes if n["name"] == "Log")
    assert log["disabled"] is True and log["args"] == {"message": "hit", "level": "log"}  # default
    assert nodes[1]["path"] == "sub/attack.json" and len(nodes[1]["children"]) == 2
    # an undeclared variable is an error once the tree declares any
    bad = json.loads(main.read_text())
    bad["root"]["children"][1]["output"] = ["mana"]
    write(main, bad)
    msgs = [str(p) for p in v2.open_tree(main).errors]
    assert any("/root/children/1/output/0: output variable 'mana' is not declared" in m
               for m in msgs), msgs


def shutil_palette(dest: Path) -> None:
    import shutil
    shutil.copy(RUNTIME / "node-config.b3-setting", dest / "node-config.b3-setting")


def test_every_problem_in_one_pass_with_pointers(tmp_path):
    shutil_palette(tmp_path)
    write(tmp_path / "sub.json", {"name": "sub", "root": {"id": 1, "name": "Sequence",
                                                          "children": [{"id": 2, "name": "Wait",
                                                                        "args": {"time": 1}}]}})
    f = write(tmp_path / "bad.json", {"name": "bad", "$override": {}, "root": {
        "id": 1, "name": "Sequence", "children": [
            {"id": 2, "name": "Wiat", "args": {"time": 1}},
            {"id": 3, "name": "Wait", "args": {"time": "soon"}},
            {"id": 4, "name": "Wait", "args": {"time": 1}, "input": ["t"]},
            {"id": 5, "name": "Check", "args": {"value": "a > > 1"}},
            {"id": 6, "name": "IfElse", "children": [{"id": 7, "name": "JustSuccess"}]},
            {"id": 8, "name": "Log", "args": {"message": "hi", "level": "loud", "colour": 1}},
            {"id": 9, "name": "Calculate", "args": {"value": "1+1"}, "output": ["1abc"]},
            {"id": 10, "name": "Sequence", "path": "missing.json"},
            {"id": 11, "name": "Sequence", "path": "../outside.json"},
            {"id": 12, "name": "Sequence", "path": "bad.json"},
            {"id": 13, "name": "Sequence", "path": "sub.json"}]}})
    r = CliRunner().invoke(cli, ["validate", str(f)])
    assert r.exit_code == 2, r.output
    for line in (
            "bad.json:/root/children/0/name: undefined node 'Wiat'; did you mean 'Wait'?",
            "bad.json:/root/children/1/args/time: Wait.time (float?): expected a number, got \"soon\"",
            "bad.json:/root/children/2/args/time: Wait.time (float?): give either this argument "
            "or the input '等待时间', exactly one of them (both are set: input 't')",
            # (an error: b3py's Check compiles its expression when the node is made, and tick
            # refused the tree that validate passed with a warning)
            "bad.json:/root/children/3/args/value: Check.value (expr): not enough "
            "operands for the binary operator '>'",
            "bad.json:/root/children/4/children: IfElse takes 3 children, got 1",
            "bad.json:/root/children/5/args/level: Log.level (string): \"loud\" is not one of its "
            "options",
            "bad.json:/root/children/5/args/colour: warning: Log has no argument 'colour'",
            "bad.json:/root/children/6/output/0: '1abc' is not a valid variable name",
            "bad.json:/root/children/7/path: subtree file",
            "bad.json:/root/children/8/path: subtree path '../outside.json' must be a .json file "
            "inside the work folder",
            "bad.json:/root/children/9/path: subtree cycle: bad.json → bad.json"):
        assert line in r.output, r.output
    assert "Traceback" not in r.output
    assert "errors, " in r.output.splitlines()[-1]


def test_a_patched_value_is_reported_where_the_patch_is(tmp_path):
    shutil_palette(tmp_path)
    write(tmp_path / "sub.json", {"version": "2.0.0", "name": "sub", "root": {
        "$id": "r", "id": 1, "name": "Sequence", "children": [
            {"$id": "w", "id": 2, "name": "Wait", "args": {"time": 1}}]}})
    f = write(tmp_path / "main.json", {"version": "2.0.0", "name": "main",
                                        "$override": {"w": {"args": {"time": "later"}},
                                                      "gone": {"desc": "x"}},
                                        "root": {"$id": "m", "id": 1, "name": "Sequence",
                                                 "path": "sub.json"}})
    # the root itself may not be a subtree reference: give it a child that is
    data = json.loads(f.read_text())
    data["root"] = {"$id": "m", "id": 1, "name": "Sequence", "children": [
        {"$id": "s", "id": 2, "name": "Sequence", "path": "sub.json"}]}
    write(f, data)
    msgs = [str(p) for p in v2.open_tree(f).problems]
    assert any(m.endswith("main.json:/$override/w/args/time: Wait.time (float?): expected a "
                          'number, got "later"') for m in msgs), msgs
    assert any("main.json:/$override/gone: warning: this override names node 'gone'" in m
               for m in msgs), msgs


def test_classic_load_points_v2_trees_to_the_v2_runtime(tmp_path):
    f = RUNTIME / "test-parallel.json"
    with pytest.raises(b3py.LoadError) as e:
        b3py.load(f)
    assert "this is a Behavior3 v2 tree" in str(e.value) and "b3py.v2.load(path)" in str(e.value)
    tree = v2.load(f)
    assert [tree.tick() for _ in range(1)] == ["running"]


def test_show_draws_the_resolved_tree():
    r = CliRunner().invoke(cli, ["show", str(VSCODE / "vars" / "test-vars.json")])
    assert r.exit_code == 0, r.output
    assert "Behavior3 v2, 1.8.5-2.0" in r.output
    assert "MoveToPos  x=6 y=8" in r.output and "[subtree vars/subtree.json]" in r.output
    a = CliRunner().invoke(cli, ["show", "--ascii", str(VSCODE / "vars" / "test-vars.json")])
    assert a.output.isascii()


def test_build_a_workspace(tmp_path):
    out = tmp_path / "build"
    r = CliRunner().invoke(cli, ["build", str(EDITOR / "workspace.b3-workspace"), "-o", str(out)])
    assert r.exit_code == 0, r.output
    built = sorted(str(p.relative_to(out)) for p in out.rglob("*.json"))
    assert built == ["vars/declare-core.json", "vars/declare-vars.json", "vars/test-subtree.json",
                     "vars/test-vars.json", "workdir/hero.json"]
    tv = json.loads((out / "vars" / "test-vars.json").read_text())
    assert tv["name"] == "test-vars" and tv["root"]["id"] == "A1"
    sub = tv["root"]["children"][0]
    assert sub["path"] == "vars/test-subtree.json" and sub["children"][0]["name"] == "Log"
    # export: false is skipped; errors make the exit status 2 and are all listed
    tree = json.loads((EDITOR / "workdir" / "hero.json").read_text())
    work = tmp_path / "w"
    write(work / "a.json", {**tree, "export": False})
    bad = json.loads(json.dumps(tree))
    bad["root"]["children"][0]["children"][0]["name"] = "FindEnemyy"
    write(work / "b.json", bad)
    (work / "node-config.b3-setting").write_text((EDITOR / "node-config.b3-setting").read_text())
    r = CliRunner().invoke(cli, ["build", str(work), "-o", str(tmp_path / "o2")])
    assert r.exit_code == 2
    assert "skip: " in r.output and "a.json (export: false)" in r.output
    assert "b.json:/root/children/0/children/0/name: undefined node 'FindEnemyy'" in r.output
    assert not (tmp_path / "o2" / "a.json").exists() and (tmp_path / "o2" / "b.json").exists()


def test_expression_checker_agrees_with_behavior3_1_3_0():
    rng = random.Random(7)
    atoms = ["a", "b1", "_x", "hp", "0", "12", "3.5", "true", "false", "'s'", '"t"', "target"]
    ops = ["+", "-", "*", "/", "%", ">", ">=", "<", "<=", "==", "!=", "&&", "||", "&", "|",
           "<<", ">>", ">>>", "?", ":", ".", "!", "(", ")", "[", "]", "^", "~", "=", "@", "'"]
    exprs = ["a > 0 && b", "x ? 1 : 2", "target[0].x > 0 ", "a.b.c", "-a", "!(a || b)",
             "a ? b : c ? d : e", "(a", "a)", "a ^ b", "'open", "a.0", "1 +", ""]
    for _ in range(600):
        toks = [rng.choice(atoms if rng.random() < 0.55 else ops)
                for _ in range(rng.randint(1, 9))]
        exprs.append(" ".join(toks) if rng.random() < 0.5 else "".join(toks))
    exprs = [e for e in dict.fromkeys(exprs) if e.strip()]
    theirs = run_v2_oracle("run_expr.mjs", exprs, timeout=120)
    ours = [expr.dry_run(e) is None for e in exprs]
    diff = [(e, o, t) for e, o, t in zip(exprs, ours, theirs) if o != t]
    assert not diff, diff[:10]
    assert 50 < sum(ours) < len(ours) - 50  # both verdicts occur often


def test_schemas_exist_for_each_generation_the_palette_and_the_workspace():
    from b3py import schemas
    for name in ("behavior3-v2-tree-1.8.schema.json", "behavior3-v2-tree-2.0.schema.json",
                 "behavior3-v2-tree-2.1.schema.json", "behavior3-v2-palette.schema.json",
                 "behavior3-v2-workspace.schema.json"):
        assert schemas.schema(name)["$schema"].startswith("https://json-schema.org/")
    probs = list(schemas.check({"root": {"name": "Sequence", "children": [{"nme": "x"}]}},
                               "behavior3-v2-tree-1.8.schema.json", "t.json"))
    assert {p.pointer for p in probs} == {"/root/children/0"}, probs
    assert any("missing required key 'name'" in p.message for p in probs)
    assert any("'nme'" in p.message for p in probs)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__]))


def _nested(n: int) -> dict:
    node = {"id": str(n), "name": "JustSuccess"}
    for i in range(n - 1, 0, -1):
        node = {"id": str(i), "name": "Invert", "children": [node]}
    return {"name": "deep", "root": node}


def test_deep_v2_files_are_read_or_refused_without_a_traceback(tmp_path):
    """A 400-level file (each node checked on its own: the schema check does not recurse), a
    subtree chain of 2,100 files (over the 2,000 levels b3py reads), a file too deep for JSON."""
    import sys
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 5000))  # to write the fixture
    deep = tmp_path / "deep.json"
    deep.write_text(json.dumps(_nested(400)))
    r = CliRunner().invoke(cli, ["tick", str(deep)])
    assert r.exit_code == 0 and "tick 1: failure" in r.output, r.output  # 399 Inverts
    for i in range(2100):
        child = ({"id": 2, "name": "Sequence", "path": f"c{i + 1}.json"} if i < 2099 else
                 {"id": 2, "name": "JustSuccess"})
        write(tmp_path / "chain" / f"c{i}.json",
              {"name": f"c{i}", "root": {"id": 1, "name": "Sequence", "children": [child]}})
    r = CliRunner().invoke(cli, ["validate", str(tmp_path / "chain" / "c0.json")])
    assert r.exit_code == 2 and "nests deeper than 2,000 levels" in r.output, r.output[-500:]
    (tmp_path / "json.json").write_text('{"name": "x", "root": ' + "[" * 5000 + "]" * 5000 + "}")
    r = CliRunner().invoke(cli, ["validate", str(tmp_path / "json.json")])
    assert r.exit_code == 2 and "Traceback" not in r.output
