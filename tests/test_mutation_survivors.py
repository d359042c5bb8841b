"""Tests written from the mutation run (tools/mutation.py, issue 26): each asserts a behaviour
that a planted one-line defect left unchanged before, in a module where one wrong line changes
what a tree means."""

from __future__ import annotations

import pytest
from helpers import FakeClock

import b3py

LEAVES = ["Succeeder", "Failer", "Runner", "Error", "Wait"]


@pytest.mark.parametrize("name", LEAVES)
def test_a_declaration_that_names_a_built_in_leaf_is_a_warning_not_an_error(name):
    """A custom_nodes entry declaring a built-in leaf as a composite: the built-in runs, and
    the file is told so with a warning (a class of the user's own would be an error)."""
    data = {"root": "a", "nodes": {"a": {"id": "a", "name": name, "properties": {}}},
            "custom_nodes": [{"name": name, "category": "composite"}]}
    errors, warnings, _ = b3py.validate(data)
    assert errors == []
    assert [w.group for w in warnings] == ["shadowed declaration"]
    assert f"{name!r} is b3py's built-in action" in warnings[0].message


def test_wait_defaults_to_zero_milliseconds():
    clock = FakeClock(100)
    tree = b3py.load({"root": "w", "nodes": {"w": {"id": "w", "name": "Wait"}}}, clock=clock)
    bb = b3py.Blackboard()
    assert tree.tick(None, bb) == b3py.RUNNING  # no time has passed: 0 ms not yet over
    clock.now += 1
    assert tree.tick(None, bb) == b3py.SUCCESS  # more than 0 ms: done


def test_wait_refuses_a_negative_time():
    with pytest.raises(b3py.LoadError, match=r"Wait\.milliseconds: must be ≥ 0, got -5"):
        b3py.load({"root": "w", "nodes": {"w": {"id": "w", "name": "Wait",
                                                "properties": {"milliseconds": -5}}}})
    b3py.load({"root": "w", "nodes": {"w": {"id": "w", "name": "Wait",
                                            "properties": {"milliseconds": 0}}}})
