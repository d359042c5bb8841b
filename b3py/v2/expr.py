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

OP_REGEX = re.compile(r"^(<<|>>>|>>|>=|<=|==|!=|>|<|&&|&|\|\||[-+*%!?/:.|^()\[\]])")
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


def tokenize(expr: str) -> list[str]:
    source = expr
    tokens: list[str] = []
    while expr:
        ch = expr[0]
        if ch in "'\"":
            end = 1
            while end < len(expr) and expr[end] != ch:
                end += 1
            if end >= len(expr):
                raise ExprError(f"invalid expression: {expr!r} in {source!r} (unclosed quote)")
            tokens.append(expr[:end + 1])
            expr = expr[end + 1:].lstrip()
            continue
        m = None
        if ch.isdigit() and ch.isascii():
            m = NUMBER_REGEX.match(expr)
        elif WORD_REGEX.match(ch):
            m = WORD_REGEX.match(expr)
        elif _OP_START.match(ch):
            m = OP_REGEX.match(expr)
        if not m:
            raise ExprError(f"invalid expression: {expr!r} in {source!r}")
        tokens.append(m.group(1))
        expr = expr[len(m.group(1)):].lstrip()
    return tokens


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
    from .palette import valid_variable_name
    out = []
    for part in re.split(r"[^a-zA-Z0-9_.]", expr):
        name = part.split(".")[0]
        if valid_variable_name(name):
            out.append(name)
    return out
