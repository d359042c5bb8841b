"""The v2 data nodes: variables, arrays, objects and numbers (``Let``, ``Calculate``, ``Concat``,
``GetField``, ``SetField``, ``Index``, ``Push``, ``Now``, ``RandomIndex``, ``Math``, ``IsNull``,
``NotNull``, ``Includes``, and the array decorators ``ForEach`` and ``Filter``): where
JavaScript's coercions decide what a node does, so each follows 1.3.0's (checked against it on
random trees over values of every JSON type, ``tests/test_v2_runtime.py``)."""

from __future__ import annotations

import math
from typing import Any

from b3py.v2.runtime import (
    ERROR,
    FAILURE,
    NO_DEFAULT,
    RUNNING,
    SUCCESS,
    Tree,
    V2Node,
    _js_str,
)

MAX_SAFE_INTEGER = 2 ** 53 - 1


class Filter(V2Node):
    name, type, children = "Filter", "Decorator", 1

    def on_tick(self, tree: Tree, status: str) -> str:
        arr = self.input[0] if self.input else None
        if not isinstance(arr, list):
            return ERROR
        if not arr:
            return FAILURE
        last = tree.resume(self)
        if isinstance(last, list):
            i, new = last
            if status == RUNNING:
                self.throw("unexpected status error")
            elif status == SUCCESS:
                new.append(arr[i])
        else:
            new = []
        i = 0  # 1.3.0 restarts its scan after a running child (docs/v2.md)
        while i < len(arr):
            if tree.charge(self, self.kids[0].cost):
                return RUNNING  # (the budget is spent: the tree is interrupted)
            tree.blackboard.set(self.out_names[0] if self.out_names else "", arr[i])
            status = self.kids[0].tick(tree)
            if status == RUNNING:
                if isinstance(last, list):
                    last[0], last[1] = i, new
                else:
                    last = [i, new]
                return tree.yield_(self, last)
            if status == SUCCESS:
                new.append(arr[i])
            i += 1
        self.output += [None, new]
        return FAILURE if not new else SUCCESS


class ForEach(V2Node):
    name, type, children = "ForEach", "Decorator", 1

    def on_tick(self, tree: Tree, status: str) -> str:
        arr = self.input[0] if self.input else None
        names = self.out_names + ["", ""]
        var, idx = names[0], names[1]
        i = self._resumed_index(tree, status)
        if isinstance(i, str):
            return i
        if arr is None:
            raise TypeError(f"Cannot read properties of {_js_str(arr)} (reading 'length')")
        if not isinstance(arr, (list, str)):  # (JavaScript: no length, `i < undefined`: done)
            arr = []
        bb = tree.blackboard

        def each(k: int) -> None:  # (a string: its characters, as JavaScript indexes it)
            bb.set(var, arr[k])
            if idx:
                bb.set(idx, k)
        return self._iterate(tree, i, len(arr), each)


class Let(V2Node):
    name, children = "Let", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        self.output.append(self.one_of(0, self.args.get("value"), None))
        return SUCCESS


class Calculate(V2Node):
    name, children = "Calculate", 0

    def __init__(self, *a: Any):
        super().__init__(*a)
        v = self.args.get("value")
        if not isinstance(v, str) or not v:
            self.throw("args.value is not a expr string")
        self.expr = self.context.compile(v)

    def on_tick(self, tree: Tree, status: str) -> str:
        self.output.append(self.expr.evaluate(tree.blackboard.values))
        return SUCCESS


class Concat(V2Node):
    name, children = "Concat", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        a, b = (self.input + [None, None])[:2]
        if not isinstance(a, list) or not isinstance(b, list):
            self.error(f"invalid array: {_js_str(a)} or {_js_str(b)}")
            return ERROR
        self.output.append(a + b)
        return SUCCESS


class GetField(V2Node):
    name, children = "GetField", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        obj = self.input[0] if self.input else None
        if not isinstance(obj, (dict, list)):
            self.error(f"invalid object: {_js_str(obj)}")
            return ERROR
        field = self.one_of(1, self.args.get("field"), NO_DEFAULT)
        if not isinstance(field, (str, int, float)) or isinstance(field, bool):
            self.error(f"invalid field: {_js_str(field)}")
            return ERROR
        from b3py.v2.expr import UNDEFINED, _index
        value = _index(obj, field)
        if value is not UNDEFINED and value is not None:
            self.output.append(value)
            return SUCCESS
        return FAILURE


class SetField(V2Node):
    name, children = "SetField", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        obj = self.input[0] if self.input else None
        if not isinstance(obj, (dict, list)):  # (JavaScript: typeof "object", not null)
            self.error(f"invalid object: {_js_str(obj)}")
            return ERROR
        field = self.one_of(1, self.args.get("field"), NO_DEFAULT)
        value = self.one_of(2, self.args.get("value"), None)
        if not isinstance(field, (str, int, float)) or isinstance(field, bool):
            self.error(f"invalid field: {_js_str(field)}")
            return ERROR
        key = field if isinstance(field, str) else _js_str(field)
        if isinstance(obj, list):  # an array: an index sets an element; another name sets a
            if not (key.isdigit() and (key == "0" or key[0] != "0")):  # property JSON never
                return SUCCESS  # shows, and b3py keeps none
            i = int(key)
            if value is None:  # (delete arr[i]: a hole, read back as undefined)
                if i < len(obj):
                    obj[i] = None
            else:
                obj.extend([None] * (i + 1 - len(obj)))
                obj[i] = value
            return SUCCESS
        if value is None:
            obj.pop(key, None)
        else:
            obj[key] = value
        return SUCCESS


class Index(V2Node):
    name, children = "Index", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        arr = self.input[0] if self.input else None
        if not isinstance(arr, list):
            self.error(f"invalid array: {_js_str(arr)}")
            return ERROR
        index = self.one_of(1, self.args.get("index"), NO_DEFAULT)
        ok = isinstance(index, (int, float)) and not isinstance(index, bool)
        value = arr[int(index)] if ok and float(index).is_integer() and 0 <= index < len(arr) \
            else None
        if value is not None:
            self.output.append(value)
            return SUCCESS
        if not ok or (isinstance(index, float) and math.isnan(index)):
            self.error(f"invalid index: {_js_str(index)}")
            return ERROR
        return FAILURE


class Push(V2Node):
    name, children = "Push", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        arr, element = (self.input + [None, None])[:2]
        if not isinstance(arr, list):
            self.error(f"arr is not an array: {_js_str(arr)}")
            return ERROR
        arr.append(element)
        return SUCCESS


class Now(V2Node):
    name, children = "Now", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        self.output.append(tree.context.time)
        return SUCCESS


class RandomIndex(V2Node):
    name, children = "RandomIndex", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        arr = self.input[0] if self.input else None
        if not isinstance(arr, list):
            return ERROR
        if not arr:
            return FAILURE
        idx = int(tree.context.rng.integers(len(arr)))  # the context's seeded generator
        value = arr[idx]
        if value is None:
            return FAILURE
        self.output += [value, idx]
        return SUCCESS


class MathNode(V2Node):
    name = "Math"  # (1.3.0 declares no arity for it: no warning for children)
    # as JavaScript's Math: ±Infinity passes through ceil/floor/round, log(0) is -Infinity,
    # an overflowing pow is Infinity (NaN comes from what Python refuses: sqrt(-1), log(-1))
    ONE = {"abs": abs, "ceil": lambda x: math.ceil(x) if math.isfinite(x) else x,
           "floor": lambda x: math.floor(x) if math.isfinite(x) else x,
           "sin": math.sin, "cos": math.cos, "tan": math.tan, "sqrt": math.sqrt,
           "log": lambda x: -math.inf if x == 0 else (math.inf if x == math.inf else math.log(x)),
           "round": lambda x: math.floor(x + 0.5) if math.isfinite(x) else x,
           "sign": lambda x: (x > 0) - (x < 0) if x == x else x}
    TWO = {"pow": lambda x, y: _pow(x, y), "atan2": math.atan2}
    OPS = {*ONE, *TWO, "min", "max", "random", "randInt", "randFloat", "sum", "average",
           "product"}

    def __init__(self, *a: Any):
        super().__init__(*a)
        if self.args.get("op") not in self.OPS:
            raise ValueError(f"unknown op: {self.args.get('op')}")

    def on_tick(self, tree: Tree, status: str) -> str:
        from b3py.v2.expr import js_number
        op = self.args["op"]
        given = [js_number(v) for v in self.input if v is not None]  # (JavaScript's Number)
        values: list[float] = []
        if self.args.get("value1") is not None:
            values.append(self.args["value1"])
        elif given:
            values.append(given[0])
        if self.args.get("value2") is not None:
            values.append(self.args["value2"])
        elif len(given) > 1:
            values.append(given[1])
        values += given[2:]
        rng = tree.context.rng
        if not values and op not in ("random", "randInt", "randFloat"):
            self.error("at least one parameter is required")
            return FAILURE
        try:
            if op in self.ONE:
                if len(values) != 1:
                    self.error(f"{op} operation requires exactly one parameter")
                    return FAILURE
                result = self.ONE[op](values[0])
            elif op in self.TWO:
                if len(values) != 2:
                    self.error(f"{op} operation requires exactly two parameters")
                    return FAILURE
                result = self.TWO[op](values[0], values[1])
            elif op in ("min", "max"):  # (JavaScript: any NaN makes the result NaN)
                result = math.nan if any(v != v for v in values) else \
                    (min(values) if op == "min" else max(values))
            elif op == "sum":
                result = sum(values)
            elif op == "average":
                result = sum(values) / len(values)
            elif op == "product":
                result = math.prod(values)
            elif op == "random":
                result = float(rng.random())
            elif op == "randInt":
                lo, hi = math.ceil(values[0]), math.floor(values[1])
                if lo > hi:
                    self.error("minimum value cannot be greater than maximum value")
                    return FAILURE
                result = int(rng.integers(lo, hi + 1))
            else:
                if values[0] > values[1]:
                    self.error("minimum value cannot be greater than maximum value")
                    return FAILURE
                result = float(rng.random()) * (values[1] - values[0]) + values[0]
        except (ValueError, OverflowError):
            result = math.nan
        if isinstance(result, float) and math.isnan(result):
            self.error(f"result is NaN: {_js_str(result)}")
            return ERROR
        from b3py.v2.expr import double, js_number_of_double
        self.output.append(js_number_of_double(double(result)))  # (a double, as in JavaScript)
        return SUCCESS


def _pow(x: float, y: float) -> float:
    """JavaScript's Math.pow (where it differs from C's: a NaN exponent, and ±1 to an infinite
    power, are NaN)."""
    if y != y or (abs(x) == 1 and math.isinf(y)):
        return math.nan
    try:
        return math.pow(x, y)
    except OverflowError:  # JavaScript: ±Infinity
        return -math.inf if x < 0 and float(y).is_integer() and int(y) % 2 else math.inf
    except ValueError:
        return math.nan


class IsNull(V2Node):
    name, type, children = "IsNull", "Condition", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        return SUCCESS if (self.input[0] if self.input else None) is None else FAILURE


class NotNull(V2Node):
    name, type, children = "NotNull", "Condition", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        return FAILURE if (self.input[0] if self.input else None) is None else SUCCESS


class Includes(V2Node):
    name, type, children = "Includes", "Condition", 0

    def on_tick(self, tree: Tree, status: str) -> str:
        arr, el = (self.input + [None, None])[:2]
        if not isinstance(arr, list):
            self.error(f"invalid array: {_js_str(arr)}")
            return ERROR
        if el is None:
            return FAILURE
        from b3py.v2.expr import _strict_eq
        return SUCCESS if any(_strict_eq(x, el) for x in arr) else FAILURE
