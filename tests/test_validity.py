"""The fast validity check (b3py/validity.py) gives jsonschema's answer, or none.

It decides alone only that a document is valid; a wrong "valid" would let a bad file through
without its error, so every answer here is compared with jsonschema's own, on every shipped
file against every schema and on thousands of near-valid mutations of them.
"""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import DATA, ROOT, json_paths

from b3py import schemas, validity

SCHEMAS = sorted(schemas._all())


def jsonschema_says(doc, name):
    try:
        return schemas.validator(name).is_valid(doc)
    except RecursionError:  # (qtable-deep-state.json: b3py checks Q-table states by hand)
        return None


def fast_says(doc, name):
    pred = schemas._predicate(schemas._uri(name))
    assert pred is not None, f"{name} does not compile for the fast check"
    return validity.answer(pred, doc)


def _documents(tmp: Path) -> dict[str, object]:
    docs: dict[str, object] = {}
    for p in sorted([*ROOT.glob("trees/*"), *ROOT.glob("examples/*"), *DATA.rglob("*")]):
        if p.name == "yaml-bomb-overrides.yaml":  # aliases: a walk of it is exponential
            continue
        if p.suffix == ".json":
            try:
                docs[str(p.relative_to(ROOT))] = json.loads(p.read_text(encoding="utf-8"))
            except (ValueError, UnicodeDecodeError):
                pass
        elif p.suffix in (".yaml", ".yml"):
            try:
                docs[str(p.relative_to(ROOT))] = yaml.safe_load(p.read_text(encoding="utf-8"))
            except (yaml.YAMLError, UnicodeDecodeError, RecursionError):
                pass
    # the formats b3py writes: a report, Q-tables and a trace of small runs
    from b3py.cli.main import cli
    from click.testing import CliRunner
    out = tmp / "run"
    r = CliRunner().invoke(cli, ["trials", "--scenario", "fire-2", "--trials", "2",
                                 "--iterations", "30", "--baseline", "random", "--no-plot",
                                 "--out", str(out)])
    assert r.exit_code == 0, r.output
    docs["report.json"] = json.loads((out / "report.json").read_text())
    for q in sorted((out / "qtables").glob("*.json")):
        docs[f"qtables/{q.name}"] = json.loads(q.read_text())
    r = CliRunner().invoke(cli, ["tick", str(DATA / "behavior3-samples" /
                                             "editor-0.3.0_tree_all-builtin-nodes.json"),
                                 "--ticks", "3", "--trace", str(tmp / "t.jsonl")])
    assert r.exit_code == 0, r.output
    for i, line in enumerate((tmp / "t.jsonl").read_text().splitlines()):
        docs[f"trace line {i}"] = json.loads(line)
    return docs


@pytest.fixture(scope="module")
def documents(tmp_path_factory):
    return _documents(tmp_path_factory.mktemp("docs"))


def test_every_shipped_schema_compiles_for_the_fast_check():
    for name in SCHEMAS:
        assert schemas._predicate(schemas._uri(name)) is not None, name


def test_every_document_against_every_schema(documents):
    valid_pairs = 0
    for label, doc in documents.items():
        for name in SCHEMAS:
            want = jsonschema_says(doc, name)
            if want is None:
                continue
            got = fast_says(doc, name)
            assert got is None or got == want, (label, name, got, want)
            valid_pairs += want
    assert valid_pairs >= 25  # the corpus holds valid files of most formats
    assert {n for n in SCHEMAS for d in documents.values() if jsonschema_says(d, n)} >= {
        "editor-tree-0.3.schema.json", "editor-project-0.3.schema.json", "report.schema.json",
        "qtable.schema.json", "trace.schema.json", "experiment.schema.json", "sweep.schema.json",
        "behavior3-v2-tree-2.1.schema.json", "behavior3-v2-palette.schema.json"}


TRICKY = [True, False, 0, 1, -1, 1.0, 2.5, -0.5, 1e308, math.nan, math.inf, "", "x", "A",
          "Sequence", "composite", "node", "target.x", None, [], {}, [1, 1], ["a", "a"], [1],
          ["a"], [True], {"x": 1}, {"name": "x"}, [1, 1.0], {"from": 1, "to": 0}]


def _mutate(doc, rng):
    doc = copy.deepcopy(doc)
    paths = list(json_paths(doc))
    path = paths[int(rng.integers(len(paths)))]
    if not path:
        return TRICKY[int(rng.integers(len(TRICKY)))]
    parent = doc
    for p in path[:-1]:
        parent = parent[p]
    last = path[-1]
    op = rng.integers(4)
    if op == 0 and isinstance(parent, dict):
        del parent[last]
    elif op == 1 and isinstance(parent, dict):
        parent[str(rng.choice(["extra", "name", "id", "children", "child", "properties",
                               "display", "version", "$id", "uuid"]))] = \
            copy.deepcopy(TRICKY[int(rng.integers(len(TRICKY)))])
    else:
        parent[last] = copy.deepcopy(TRICKY[int(rng.integers(len(TRICKY)))])
    return doc


def test_near_valid_mutations_get_jsonschemas_answer(documents):
    rng = np.random.default_rng(12)
    compared = invalid = 0
    for label, doc in documents.items():
        names = [n for n in SCHEMAS if jsonschema_says(doc, n)]
        if not names or len(json.dumps(doc)) > 40_000:  # (the subtree chains: 0.3-0.8 MB)
            continue
        for _ in range(15 if label.startswith(("trace", "tests/data/hostile")) else 50):
            m = _mutate(doc, rng)
            for name in names:
                want = jsonschema_says(m, name)
                if want is None:
                    continue
                got = fast_says(m, name)
                assert got is None or got == want, (label, name, m)
                compared += 1
                invalid += not want
    assert compared > 2000 and invalid > 500  # both answers were exercised


@pytest.mark.parametrize(("schema", "doc", "want"), [
    ({"enum": [1]}, True, False),          # true is not 1
    ({"const": False}, 0, False),
    ({"const": 1}, 1.0, True),             # but 1 is 1.0
    ({"type": "integer"}, 1.0, True),       # 2020-12: an integral float is an integer
    ({"type": "integer"}, True, False),
    ({"type": "number"}, False, False),
    ({"minimum": 0}, math.nan, True),       # jsonschema's comparison lets NaN pass
    ({"minimum": 0}, "a", True),            # numeric keywords ignore other types
    ({"items": {"type": "string"}, "prefixItems": [{"type": "integer"}]}, [1, "a"], True),
    ({"items": False, "prefixItems": [{"type": "integer"}]}, [1, 2], False),
    ({"oneOf": [{"type": "integer"}, {"type": "number"}]}, 1, False),  # both match
    ({"patternProperties": {"^a": {"type": "string"}}, "additionalProperties": False},
     {"ab": 1}, False),
    ({"uniqueItems": True}, [[1], [1]], None),  # no answer: jsonschema's own rule decides
])
def test_keyword_semantics(schema, doc, want):
    pred = validity.Compiler({}).compile(schema, "urn:t")
    assert validity.answer(pred, doc) == want
    if want is not None:
        from jsonschema import Draft202012Validator
        assert Draft202012Validator(schema).is_valid(doc) == want


def test_values_json_never_makes_get_no_answer():
    pred = schemas._predicate(schemas._uri("report.schema.json"))
    class S(str):
        pass
    for odd in (np.float64(1.0), np.int64(1), S("x"), (1, 2)):
        assert validity.answer(validity.Compiler({}).compile({"minimum": 0}, "u"), odd) is None \
            or type(odd) is tuple
        assert validity.answer(pred, {"format": odd}) in (None, False)


def test_a_document_too_deep_for_the_fast_check_gets_no_answer():
    schema = {"$id": "urn:t", "$ref": "#/$defs/n",
              "$defs": {"n": {"type": "object", "properties": {"c": {"$ref": "#/$defs/n"}}}}}
    deep: object = {}
    for _ in range(5000):
        deep = {"c": deep}
    pred = validity.Compiler({"urn:t": schema}).ref("urn:t")
    assert validity.answer(pred, {"c": {"c": {}}}) is True
    assert validity.answer(pred, {"c": {"c": 1}}) is False
    assert validity.answer(pred, deep) is None  # RecursionError: jsonschema is asked


def test_a_valid_file_is_checked_without_importing_jsonschema():
    code = ("import sys, b3py; b3py.load('trees/fire-scenario-2.json', "
            "b3py.Registry(__import__('b3py.scenarios', fromlist=['x']).make('fire-2').nodes()));"
            "assert 'jsonschema' not in sys.modules, 'imported'; "
            "from b3py import schemas; "
            "p = list(schemas.check({'version': '0.3.0', 'root': 1}, 'editor-tree-0.3.schema.json',"
            " 'f')); assert p and 'jsonschema' in sys.modules; print('ok')")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.stdout.strip() == "ok", r.stderr
