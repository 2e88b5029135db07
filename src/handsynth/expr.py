"""Numbers written as the paper writes them: ``1.0472``, ``pi/3``, ``2*pi/30``, ``-pi/6``, and
as a hand's geometry is worked out: ``0.15*cos(pi/3)``, ``sqrt(3)/2``, ``radians(30)``.

Non-finite spellings (``nan``, ``inf``) parse, so that the model can reject them by name.
"""

from __future__ import annotations

import ast
import math
import operator

__all__ = ["parse_number"]

_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}
_NAMES = {"pi": math.pi}
_FUNCS = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "sqrt": math.sqrt, "radians": math.radians}
"""The functions a number may call, each of one argument."""
_ALLOWED = set("0123456789.eE+-*/() ")
MAX_LENGTH = 200
"""Longest text read as a number: a longer one is a mistake, and Python refuses integer
literals past 4,300 digits anyway."""


def parse_number(text: str | float | int) -> float:
    """Evaluate a number or a small arithmetic expression in ``pi``.

    Only numbers, ``pi``, ``+ - * /``, unary minus, parentheses and the one-argument
    functions ``sin, cos, tan, sqrt, radians`` are accepted.

    Raises
    ------
    ValueError
        If ``text`` is anything else (the message quotes it).
    """
    if isinstance(text, bool) or not isinstance(text, int | float | str):
        # A list, a table, a date, None: never a number (the message names the type).
        raise ValueError(f"{_short(text)} is not a number (got {type(text).__name__})")
    if isinstance(text, int):
        try:
            return float(text)
        except OverflowError:
            raise ValueError(f"{_short(text)} is too large for a number") from None
    if isinstance(text, float):
        return text
    if len(text) > MAX_LENGTH:
        raise ValueError(f"{_short(text)} is not a number (longer than {MAX_LENGTH} characters)")
    if "_" in text:  # float() reads "0_5" as 5 and "1_0" as 10: a slip, never meant
        raise ValueError(f"{_short(text)} is not a number (no digit separators: write 0.5, not 0_5)")
    try:
        return float(text)  # plain numbers, "nan" and "inf" included: the model rejects those
    except ValueError:
        pass
    bare = text
    for name in sorted((*_FUNCS, *_NAMES), key=len, reverse=True):
        bare = bare.replace(name, "")
    if set(bare) - _ALLOWED:  # no hex, underscores, other names or calls
        raise ValueError(f"{_short(text)} is not a number")
    try:
        tree = ast.parse(text.strip(), mode="eval")
        return float(_eval(tree.body))
    except (SyntaxError, ValueError, TypeError, ZeroDivisionError, RecursionError, OverflowError, MemoryError):
        raise ValueError(f"{_short(text)} is not a number") from None


def _short(value: object) -> str:
    """``repr(value)``, cut to a readable length for one-line messages."""
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:40]}...({len(text)} characters)"


def _eval(node: ast.AST) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float) and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id in _NAMES:
        return _NAMES[node.id]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        v = _eval(node.operand)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        return _BINOPS[type(node.op)](_eval(node.left), _eval(node.right))
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCS
            and len(node.args) == 1 and not node.keywords):  # fmt: skip
        return _FUNCS[node.func.id](_eval(node.args[0]))
    raise ValueError("not a number")
