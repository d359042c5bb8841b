"""The house (issue 21): layers as packages that import only the layers under them, no import
circle counting the imports inside functions, no file too long, and every name the package
exported before the layers still where it was (the moved modules under their old names too)."""

from __future__ import annotations

import importlib
import subprocess
import sys

from helpers import ROOT


def test_the_layers_import_downward_only_and_nothing_circles():
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "check_layers.py")],
                       capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.strip().endswith("0 breach(es)")


def test_the_checker_finds_a_circle_an_upward_import_and_a_long_file(tmp_path):
    """The checker can fail: a copy of the package with three planted breaches."""
    import shutil
    for top in ("b3py", "cli", "tools"):
        shutil.copytree(ROOT / top, tmp_path / top)
    (tmp_path / "b3py" / "core" / "status.py").write_text(
        (ROOT / "b3py" / "core" / "status.py").read_text()
        + "\n\ndef _late():\n    from b3py.core import node  # noqa: F401\n")
    (tmp_path / "b3py" / "base" / "atomic.py").write_text(
        (ROOT / "b3py" / "base" / "atomic.py").read_text()
        + "\n\ndef _up():\n    from b3py.runs import trials  # noqa: F401\n")
    (tmp_path / "b3py" / "base" / "long.py").write_text("x = 1\n" * 801)
    sys.path.insert(0, str(tmp_path / "tools"))
    try:
        import check_layers
        importlib.reload(check_layers)
        found = check_layers.breaches(tmp_path)
    finally:
        sys.path.remove(str(tmp_path / "tools"))
    text = "\n".join(found)
    assert "b3py.base.atomic imports b3py.runs.trials: a layer above its own (b3py.base)" in text
    assert "import circle: " in text and "b3py.core.node" in text and "b3py.core.status" in text
    assert "b3py/base/long.py: 801 lines, over 800" in text


# every name b3py exported before the layers, and where each lives now
PUBLIC = ["Action", "BaseNode", "BehaviorTree", "Blackboard", "Boolean", "B3Error", "Choice",
          "Composite", "Condition", "ConfigError", "Decorator", "Error", "Failer", "Int",
          "Inverter", "Json", "Limiter", "LoadError", "LoadWarning", "MaxTime", "MemPriority",
          "MemSequence", "Names", "Number", "Parallel", "Priority", "Problem", "Prop",
          "QTableError", "Registry", "RegistryError", "RepeatUntilFailure", "RepeatUntilSuccess",
          "Repeater", "Runner", "ScenarioError", "Sequence", "Status", "String", "SubTree",
          "Succeeder", "Tick", "Tracer", "TreeError", "Wait", "default_registry", "record",
          "LearningAction", "LearningComposite", "learning", "qtable", "scenarios", "load",
          "read_node_list", "save", "validate", "SUCCESS", "FAILURE", "RUNNING", "ERROR",
          "ACTION", "COMPOSITE", "CONDITION", "DECORATOR", "__version__"]
V2_PUBLIC = ["FORMAT", "Project", "is_v2", "load", "open_tree", "parse_tree", "read_palette",
             "read_tree", "resolve", "check"]
OLD_MODULES = ["errors", "atomic", "schemas", "validity", "status", "properties", "blackboard",
               "node", "tick", "tree", "compiled", "composites", "decorators", "actions",
               "analysis", "learning", "qtable", "loader", "writer", "upgrade", "registry",
               "display", "trace", "viewer", "scenarios", "scenarios.base", "scenarios.fire",
               "trials", "report", "sweep", "sweep_report", "pool", "outdir", "experiment",
               "trees", "v2.tracing"]


def test_every_public_name_and_old_module_path_still_imports():
    import b3py
    import b3py.v2
    assert sorted(b3py.__all__) == sorted(PUBLIC)
    for name in PUBLIC:
        assert getattr(b3py, name) is not None, name
    for name in V2_PUBLIC:
        assert getattr(b3py.v2, name) is not None, name
    for old in OLD_MODULES:
        mod = importlib.import_module(f"b3py.{old}")
        assert mod.__name__.startswith("b3py."), old
        # the old name is the new module itself (a monkeypatch of one is a patch of the other)
        assert importlib.import_module(mod.__name__) is mod, old
    from b3py.loader import V2TreeFile, read_source, validate  # noqa: F401
    from b3py.trees import tree_path  # noqa: F401
    from b3py.writer import EDITOR_BUILTINS  # noqa: F401
    assert b3py.learning.plain((1, 2)) == [1, 2]
