"""The expression language of Behavior3 v2 ``expr`` arguments: tokenizer, infix → postfix, and
the dry run the editors' ``checkExpr`` setting performs (operand counts, ``.`` on names).

A port of ``ExpressionEvaluator`` from npm ``behavior3`` 1.3.0, quirks included, so that what
b3py calls valid is what the editors call valid: ``^`` and ``~`` are listed as operators but no
expression using them parses; numbers are decimal (``1``, ``2.5``); strings are quoted with
``'`` or ``"`` and have no escapes. Nothing here calls Python ``eval``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

NUMBER_REGEX = re.compile(r"^(\d+\.\d+|\d+)")
WORD_REGEX = re.compile(r"^(\w+)", re.ASCII)
_OP_START = re.compile(r"^[-+*%/()<>=?&|:^.!\[\]]")
_UNARY_AFTER = re.compile(r"^[-+*%<>=!&~^?:(|\[]+$")

# token kinds
NUMBER, STRING, BOOLEAN, NEGATION, POSITIVE, DOT, NOT, BNOT = range(8)
(GT, GE, EQ, NEQ, LT, LE, ADD, SUB, MUL, DIV, MOD, QUESTION, COLON, AND, OR, BAND, BOR, BXOR,
 SHL, SHR, SHRU, SQUARE_BRACKET, PARENTHESIS) = range(8, 31)

_BINARY = {"%": (MOD, 13), "*": (MUL, 13), "/": (DIV, 13), "+": (ADD, 12), "-": (SUB, 12),
           "<<": (SHL, 11), ">>": (SHR, 11), ">>>": (SHRU, 11), ">": (GT, 10), ">=": (GE, 10),
           "<": (LT, 10), "<=": (LE, 10), "==": (EQ, 9), "!=": (NEQ, 9), "&": (BAND, 8),
           "|": (BOR, 6), "&&": (AND, 5), "||": (OR, 4), ":": (COLON, 2), "?": (QUESTION, 1.9)}


class ExprError(ValueError):
    """An expression that does not parse (the message says where)."""


@dataclass(frozen=True)
class Token:
    type: int
    precedence: float
    value: Any


#: deepest nesting of ``(`` and ``[`` an expression may use (the editors' evaluator has no
#: bound; b3py's is far above any hand-written expression and keeps the work per token small)
MAX_NESTING = 256
_NUMBER_AT = re.compile(r"\d+\.\d+|\d+")
_WORD_AT = re.compile(r"\w+", re.ASCII)
_OP_AT = re.compile(r"<<|>>>|>>|>=|<=|==|!=|>|<|&&|&|\|\||[-+*%!?/:.|^()\[\]]")
_SPACE_AT = re.compile(r"\s*")


def tokenize(expr: str) -> list[str]:
    """The tokens of ``expr``, as 1.3.0 splits it (in one pass over the string: linear in its
    length); ExprError for what does not tokenize or nests deeper than ``MAX_NESTING``."""
    tokens: list[str] = []
    n = len(expr)
    i = 0  # (leading blanks do not tokenize, as in 1.3.0)
    depth = 0
    while i < n:
        ch = expr[i]
        if ch in "'\"":
            end = expr.find(ch, i + 1)
            if end < 0:
                raise ExprError(f"invalid expression: {_clip(expr[i:])} in {_clip(expr)} "
                                "(unclosed quote)")
            tok = expr[i:end + 1]
        else:
            m = None
            if ch.isdigit() and ch.isascii():
                m = _NUMBER_AT.match(expr, i)
            elif WORD_REGEX.match(ch):
                m = _WORD_AT.match(expr, i)
            elif _OP_START.match(ch):
                m = _OP_AT.match(expr, i)
            if not m:
                raise ExprError(f"invalid expression: {_clip(expr[i:])} in {_clip(expr)}")
            tok = m.group(0)
            if tok in ("(", "["):
                depth += 1
                if depth > MAX_NESTING:
                    raise ExprError(f"the expression nests parentheses and brackets deeper than "
                                    f"{MAX_NESTING} levels (at character {i + 1} of {n:,}); b3py "
                                    "evaluates at most that")
            elif tok in (")", "]"):
                depth -= 1
        tokens.append(tok)
        i = _SPACE_AT.match(expr, i + len(tok)).end()
    return tokens


def _clip(text: str, most: int = 80) -> str:
    """``repr`` of a piece of an expression, at most ``most`` characters of it."""
    return repr(text if len(text) <= most else text[:most] + "…")


def make_token(symbol: str, last: str | None) -> Token:
    if symbol in ("-", "+") and (last is None or _UNARY_AFTER.match(last)):
        return Token(NEGATION if symbol == "-" else POSITIVE, 15, symbol + "N")
    if len(symbol) >= 2 and symbol[0] == symbol[-1] and symbol[0] in "'\"":
        return Token(STRING, 0, symbol)
    if NUMBER_REGEX.match(symbol):
        return Token(NUMBER, 0, float(NUMBER_REGEX.match(symbol).group(1)))
    if symbol in ("true", "false"):
        return Token(BOOLEAN, 0, symbol == "true")
    if WORD_REGEX.match(symbol):
        return Token(STRING, 0, symbol)
    if symbol == ".":
        return Token(DOT, 18, symbol)
    if symbol in "()":
        return Token(PARENTHESIS, 0, symbol)
    if symbol in "[]":
        return Token(SQUARE_BRACKET, 18, symbol)
    if symbol == "!":
        return Token(NOT, 15, symbol)
    if symbol in _BINARY:
        kind, prec = _BINARY[symbol]
        return Token(kind, prec, symbol)
    raise ExprError(f"unsupported token: {symbol}")


def to_postfix(infix: list[str]) -> list[Token]:
    out: list[Token] = []
    ops: list[Token] = []
    for i, sym in enumerate(infix):
        tok = make_token(sym, infix[i - 1] if i else None)
        if tok.type in (NUMBER, BOOLEAN, STRING):
            out.append(tok)
        elif tok.value in ("(", "["):
            ops.append(tok)
        elif tok.value in (")", "]"):
            while ops and ops[-1].value not in ("(", "["):
                out.append(ops.pop())
            if not ops:
                raise ExprError(f"unmatched {tok.value!r}")
            last = ops[-1]
            if tok.value == ")" and last.value != "(":
                raise ExprError("unmatched parentheses: '('")
            if tok.value == "]" and last.value != "[":
                raise ExprError("unmatched parentheses: '['")
            if tok.value == "]":
                out.append(ops.pop())
            else:
                ops.pop()
        else:
            while ops and tok.precedence <= ops[-1].precedence:
                out.append(ops.pop())
            ops.append(tok)
    while ops:
        out.append(ops.pop())
    return out


def compile_expr(expr: str) -> list[Token]:
    """The postfix form of ``expr``; ExprError when it does not parse."""
    return to_postfix(tokenize(expr))


def dry_run(expr: str) -> str | None:
    """Why ``expr`` is not a valid expression, or None when it is (the editors' checkExpr)."""
    try:
        postfix = compile_expr(expr)
    except ExprError as e:
        return str(e)
    stack: list[Token] = []
    for tok in postfix:
        t = tok.type
        if t in (NUMBER, BOOLEAN, STRING):
            stack.append(tok)
        elif t == QUESTION:
            if len(stack) < 3:
                return f"not enough operands for the ternary operator {tok.value!r}"
            stack.pop()
            stack.pop()
        elif t in (POSITIVE, NEGATION, NOT, BNOT):
            if not stack:
                return f"not enough operands for the unary operator {tok.value[0]!r}"
        else:
            if len(stack) < 2:
                return f"not enough operands for the binary operator {tok.value!r}"
            b = stack.pop()
            a = stack.pop()
            stack.append(a)
            if t == DOT and (a.type != STRING or b.type != STRING):
                return f"invalid operands for '.': {a.value!r} and {b.value!r}"
            if t == COLON:
                stack.append(b)
    if len(stack) != 1:
        return "invalid number of operands remaining: " + ", ".join(str(x.value) for x in stack)
    return None


def variables(expr: str) -> list[str]:
    """The variable names an expression reads, as the editors find them (a lexical split)."""
    from b3py.v2.palette import valid_variable_name
    out = []
    for part in re.split(r"[^a-zA-Z0-9_.]", expr):
        name = part.split(".")[0]
        if valid_variable_name(name):
            out.append(name)
    return out


# ---- evaluation (JavaScript's semantics for the operators the language has) -----------------
class EvalError(ValueError):
    """An expression that cannot be evaluated against the blackboard (as 1.3.0 throws)."""


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _truthy(v: Any) -> bool:
    if v is None or v is False:
        return False
    if _is_num(v):
        return v != 0 and v == v
    if isinstance(v, str):
        return v != ""
    return True


def _int32(v: Any) -> int:
    import math
    if isinstance(v, bool):
        v = int(v)
    if v is None or not _is_num(v) or not math.isfinite(v):
        return 0
    n = int(v) & 0xFFFFFFFF
    return n - (1 << 32) if n & 0x80000000 else n


def _strict_eq(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool) and a == b
    if _is_num(a) and _is_num(b):
        return a == b
    if type(a) is not type(b):
        return False
    if isinstance(a, (str,)) or a is None:
        return a == b
    return a is b


def double(v: Any) -> float:
    """A number as an IEEE double (an integer too large for one is ±Infinity, as in JavaScript)."""
    try:
        return float(v)
    except OverflowError:
        return float("inf") if v > 0 else float("-inf")


def js_number_of_double(r: float) -> Any:
    """A double as b3py keeps numbers: integral values below 2^53 as ``int`` (so a count stays
    an index), others (fractions, ±Infinity, NaN, huge values) as ``float``."""
    return int(r) if r.is_integer() and -2 ** 53 < r < 2 ** 53 else r


class _Undefined:
    """JavaScript's undefined, where it differs from null (a missing field, an index past the end)."""

    def __repr__(self) -> str:
        return "undefined"


UNDEFINED = _Undefined()


def _n(v: Any) -> Any:
    """JavaScript's number coercion of what a numeric read lets through: booleans and null."""
    if isinstance(v, bool):
        return int(v)
    if v is None:
        return 0
    return v


class Evaluator:
    """A compiled expression; ``evaluate(values)`` reads variables from ``values``."""

    def __init__(self, expression: str):
        self.expr = expression
        self.postfix = compile_expr(expression)
        why = dry_run(expression)
        if why:
            raise ExprError(f"invalid expression: {expression} ({why})")

    def _value(self, tok: Any, args: dict, number: bool = True) -> Any:
        if _is_num(tok) or isinstance(tok, bool) or tok is None:
            return tok
        if tok is UNDEFINED:
            raise EvalError("token 'undefined' type not support!")
        if isinstance(tok, str) and len(tok) >= 2 and tok[0] in "'\"" and tok[-1] == tok[0]:
            if number:
                raise EvalError(f"value indexed by '{tok}' is not a number'")
            return tok[1:-1]
        if isinstance(tok, str):
            if tok not in args:
                raise EvalError(f"value indexed by '{tok}' is not found")
            v = args[tok]
            if number and not _is_num(v):
                raise EvalError(f"value indexed by '{tok}' is not a number'")
            return v
        raise EvalError(f"token '{tok}' type not support!")

    def _object(self, tok: Any, args: dict) -> Any:
        if isinstance(tok, str):
            obj = args.get(tok)
            if isinstance(obj, (dict, list)):
                return obj
            raise EvalError(f"value indexed by '{tok}' is not a object")
        return tok

    def evaluate(self, args: dict) -> Any:
        import math
        stack: list[Any] = []
        val = self._value
        for tok in self.postfix:
            t = tok.type
            if t in (NUMBER, BOOLEAN):
                v = tok.value
                stack.append(int(v) if t == NUMBER and float(v).is_integer() else v)
            elif t == STRING:
                stack.append(tok.value)
            elif t == QUESTION:
                cond, yes, no = stack.pop(), stack.pop(), stack.pop()
                stack.append(yes if _truthy(val(cond, args, False)) else no)
            elif t == POSITIVE:
                stack.append(val(stack.pop(), args, False))
            elif t == NEGATION:
                v = val(stack.pop(), args, False)
                stack.append(js_number_of_double(-double(v)) if _is_num(v) else
                             js_number_of_double(-_to_number(v)))
            elif t == NOT:
                stack.append(not _truthy(val(stack.pop(), args, False)))
            else:
                b = stack.pop()
                a = stack.pop()
                if t == DOT:  # as 1.3.0: the field's value is read as a number or a name
                    obj = self._object(a, args)
                    stack.append(val(_index(obj, b), args))
                    continue
                if t == SQUARE_BRACKET:
                    obj = self._object(a, args)
                    stack.append(self._object(_index(obj, val(b, args)), args))
                    continue
                if t == EQ:
                    stack.append(_strict_eq(val(a, args, False), val(b, args, False)))
                    continue
                if t == NEQ:
                    stack.append(not _strict_eq(val(a, args, False), val(b, args, False)))
                    continue
                if t == COLON:
                    stack.append(val(a, args))
                    stack.append(val(b, args))
                    continue
                if t == AND:  # JavaScript's && and ||: the right side only when needed
                    x = val(a, args)
                    stack.append(val(b, args) if _truthy(x) else x)
                    continue
                if t == OR:
                    x = val(a, args)
                    stack.append(x if _truthy(x) else val(b, args))
                    continue
                x, y = _n(val(a, args)), _n(val(b, args))
                if t == GT:
                    stack.append(x > y)
                elif t == GE:
                    stack.append(x >= y)
                elif t == LT:
                    stack.append(x < y)
                elif t == LE:
                    stack.append(x <= y)
                elif t == ADD:  # IEEE doubles, as JavaScript: overflow is Infinity
                    stack.append(js_number_of_double(double(x) + double(y)))
                elif t == SUB:
                    stack.append(js_number_of_double(double(x) - double(y)))
                elif t == MUL:
                    stack.append(js_number_of_double(double(x) * double(y)))
                elif t == DIV:
                    x, y = double(x), double(y)
                    if y == 0:
                        stack.append(math.nan if x == 0 or x != x else math.copysign(math.inf, x)
                                     * (math.copysign(1, y)))
                    else:
                        stack.append(js_number_of_double(x / y))
                elif t == MOD:
                    x, y = double(x), double(y)
                    stack.append(math.nan if y == 0 or math.isinf(x) else
                                 js_number_of_double(math.fmod(x, y)))
                elif t == SHL:
                    stack.append(_int32(_int32(x) << (_int32(y) & 31)))
                elif t == SHR:
                    stack.append(_int32(x) >> (_int32(y) & 31))
                elif t == SHRU:
                    stack.append((_int32(x) & 0xFFFFFFFF) >> (_int32(y) & 31))
                elif t == BAND:
                    stack.append(_int32(_int32(x) & _int32(y)))
                elif t == BOR:
                    stack.append(_int32(_int32(x) | _int32(y)))
                else:
                    raise EvalError(f"unsupported operator: {tok.value}")
        out = stack.pop() if stack else None
        return None if out is UNDEFINED else out


_JS_DECIMAL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
_JS_SPACE = " \t\n\v\f\r\u00a0\u1680\u2000\u2001\u2002\u2003\u2004\u2005\u2006\u2007" \
    "\u2008\u2009\u200a\u2028\u2029\u202f\u205f\u3000\ufeff"


def js_number(v: Any) -> Any:
    """JavaScript's ``Number(v)``: null (None) and "" are 0, booleans 0 and 1, strings parsed as
    JavaScript parses them ("0x1f", "Infinity", " 12 "; "abc" and "1_0" are NaN), ``[x]`` is
    ``Number(String(x))``, ``[]`` 0, other arrays and objects NaN. Integral results as ``int``."""
    import math
    if v is None:
        return 0
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, int):
        return v
    if isinstance(v, float):
        return v
    if isinstance(v, list):
        if not v:
            return 0
        if len(v) == 1 and not isinstance(v[0], (dict, list)):
            return js_number("" if v[0] is None else _js_str(v[0]))
        if len(v) == 1 and isinstance(v[0], list):
            return js_number(v[0])
        return math.nan
    if isinstance(v, str):
        t = v.strip(_JS_SPACE)
        if not t:
            return 0
        if t in ("Infinity", "+Infinity"):
            return math.inf
        if t == "-Infinity":
            return -math.inf
        low = t[:2].lower()
        if low in ("0x", "0o", "0b") and len(t) > 2:
            try:
                return int(t[2:], {"0x": 16, "0o": 8, "0b": 2}[low])
            except ValueError:
                return math.nan
        if not _JS_DECIMAL.fullmatch(t):
            return math.nan
        f = double(float(t))
        return js_number_of_double(f)
    return math.nan


def _to_number(v: Any) -> float:
    """``Number(v)`` as a float (the unary minus of an expression)."""
    return float(js_number(v)) if v is not None else float("nan")


def _index(obj: Any, key: Any) -> Any:
    """``obj[key]`` as JavaScript reads it: UNDEFINED when absent; reading from null or
    undefined is an error."""
    if obj is None or obj is UNDEFINED:
        raise EvalError(f"cannot read properties of {obj!r} (reading {key!r})")
    if isinstance(obj, dict):
        k = key if isinstance(key, str) else _js_key(key)
        return obj[k] if k in obj else UNDEFINED
    if isinstance(obj, (list, str)):
        if _is_num(key) and float(key).is_integer() and 0 <= key < len(obj):
            return obj[int(key)]
        if key == "length":
            return len(obj)
        if isinstance(key, str) and key.isdigit() and int(key) < len(obj):
            return obj[int(key)]
    return UNDEFINED


def _js_key(k: Any) -> str:
    if isinstance(k, bool):
        return "true" if k else "false"
    if _is_num(k) and float(k).is_integer():
        return str(int(k))
    return str(k)


# ---- values as JavaScript prints them ----------------------------------------------------
def _js_str(v: Any) -> str:
    """A value as JavaScript's String() shows it (numbers without a trailing .0)."""
    if v is None:
        return "undefined"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if v != v:
            return "NaN"
        if v in (float("inf"), float("-inf")):
            return "Infinity" if v > 0 else "-Infinity"
        return _js_float(v)
    if isinstance(v, int) and abs(v) >= 2 ** 53:  # (JavaScript has doubles only)
        return _js_float(float(v))
    if isinstance(v, list):
        return ",".join("" if x is None else _js_str(x) for x in v)
    if isinstance(v, dict):
        return "[object Object]"
    return str(v)


def _js_float(v: float) -> str:
    """A finite double as JavaScript's Number.prototype.toString writes it: the shortest digits
    that read back the same (as Python's repr), in plain notation from 1e-7 to 1e21, else as
    ``d.ddde+n``."""
    if v == 0:
        return "0"
    sign = "-" if v < 0 else ""
    mant, _, exp = repr(abs(v)).partition("e")
    whole, _, frac = mant.partition(".")
    digits = (whole + frac).lstrip("0")
    lead = len(whole.lstrip("0")) if whole.strip("0") else -(len(frac) - len(frac.lstrip("0")))
    n = lead + (int(exp) if exp else 0)  # the decimal point's place after the first digit
    digits = digits.rstrip("0") or "0"
    k = len(digits)
    if k <= n <= 21:
        return sign + digits + "0" * (n - k)
    if 0 < n <= 21:
        return sign + digits[:n] + "." + digits[n:]
    if -6 < n <= 0:
        return sign + "0." + "0" * -n + digits
    e = n - 1
    return sign + digits[0] + ("." + digits[1:] if k > 1 else "") + ("e+" if e > 0 else "e-") \
        + str(abs(e))


def _js_numbers(v: Any) -> Any:
    """Integral floats as integers, as JavaScript prints them."""
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e21:
        return int(v)
    if isinstance(v, dict):
        return {k: _js_numbers(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_js_numbers(x) for x in v]
    return v
