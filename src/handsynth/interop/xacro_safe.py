"""xacro without code (issue 39 items 1, 15, 22): a maker's xacro compiled in a child process
whose ``${...}`` and ``$(eval ...)`` expressions are arithmetic on numbers and the file's own
properties, and nothing else.

xacro evaluates ``${...}`` with Python's ``eval`` behind a blacklist of ``__`` names, and
``$(eval ...)`` with the full builtins; both can be escaped (``python.vars``, ``type.mro``,
``catch_warnings()._module.sys`` reach ``os.system`` without a ``__`` name). Here xacro's two
evaluators are replaced by :func:`evaluate`, which walks the expression's syntax tree and
accepts only:

- numbers, booleans and short strings (:data:`MAX_STRING` characters);
- the names of the file's properties and arguments whose values are numbers or strings;
- ``+ - * / // % **`` on numbers (``+`` also on two strings), unary ``- + not``, comparisons,
  ``and``/``or``, ``a if c else b``;
- the functions of :data:`FUNCTIONS` (``sin``, ``radians``, ``sqrt``, ...; also as
  ``math.NAME``) on numbers, and ``math.pi``/``pi``, ``math.e``, ``math.tau``.

Anything else (an attribute, a subscript, a comprehension, a call of anything not listed, a
string repeated) is refused by name. The child also runs under an address-space limit
(:data:`MEMORY_LIMIT`), a wall-clock limit (:data:`TIME_LIMIT`) and an output cap (the parent's
``MAX_URDF_BYTES``), so a macro that expands without end is an error, not the machine's memory.

This file imports only the standard library at module level: it runs as a script
(``python xacro_safe.py``, JSON on standard input) so the child loads xacro and nothing of
handsynth.
"""

from __future__ import annotations

import ast
import json
import math
import operator
import re
import sys
from collections.abc import Callable, Mapping
from typing import Any

MAX_STRING = 4096
"""The longest string an expression may make (characters); a link name is a few dozen."""
MAX_INT = 10**30
"""The largest integer an expression may make; past it the number is refused (a hand's numbers
are lengths in metres and angles)."""
MAX_NODES = 400
"""The most syntax-tree nodes one expression may have."""
MEMORY_LIMIT = 2 * 1024**3
"""The child's address-space limit (bytes): xacro's document of a hand takes a few MB."""
TIME_LIMIT = 60.0
"""The child's wall-clock limit (seconds)."""

FUNCTIONS: dict[str, Callable[..., Any]] = {
    **{
        n: getattr(math, n)
        for n in (
            "sin",
            "cos",
            "tan",
            "asin",
            "acos",
            "atan",
            "atan2",
            "sinh",
            "cosh",
            "tanh",
            "sqrt",
            "exp",
            "log",
            "log10",
            "hypot",
            "radians",
            "degrees",
            "fabs",
            "floor",
            "ceil",
            "copysign",
            "fmod",
        )
    },  # fmt: skip
    "abs": abs,
    "min": min,
    "max": max,
    "round": round,
    "float": float,
    "int": int,
}
"""The functions an expression may call: on numbers, with numbers out."""
CONSTANTS = {"pi": math.pi, "e": math.e, "tau": math.tau}
"""``math.NAME`` constants (xacro also exposes them as bare names)."""

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod, ast.Pow: operator.pow}  # fmt: skip
_COMPARE = {ast.Eq: operator.eq, ast.NotEq: operator.ne, ast.Lt: operator.lt, ast.LtE: operator.le,
            ast.Gt: operator.gt, ast.GtE: operator.ge}  # fmt: skip


class UnsafeExpressionError(ValueError):
    """An expression that is not arithmetic on numbers and the file's properties."""


def _short(text: str, n: int = 48) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def _is_number(v: object) -> bool:
    return isinstance(v, bool | int | float)


def _check(v: object, expr: str) -> object:
    """``v`` if it is a value an expression may hold: a number within :data:`MAX_INT`, a string
    within :data:`MAX_STRING`."""
    if isinstance(v, bool | float):
        return v
    if isinstance(v, int):
        if abs(v) > MAX_INT:
            raise UnsafeExpressionError(f"expression {expr!r} makes an integer over {MAX_INT:.0e}")
        return v
    if isinstance(v, str):
        if len(v) > MAX_STRING:
            raise UnsafeExpressionError(f"expression {expr!r} makes a string over {MAX_STRING} characters")
        return v
    raise UnsafeExpressionError(f"expression {expr!r} makes a {type(v).__name__}, not a number or a string")


def evaluate(expr: str, lookup: Callable[[str], object]) -> object:
    """The value of ``expr``, arithmetic on numbers and ``lookup``'s names (the file's
    properties), or :class:`UnsafeExpressionError` naming what is not allowed.

    Parameters
    ----------
    expr : str
        The text inside ``${...}`` (or after ``$(eval``).
    lookup : callable
        A name's value (raises ``KeyError`` for an undefined one).
    """
    text = expr.strip()
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise UnsafeExpressionError(f"expression {text!r} is not valid: {exc.msg}") from None
    if sum(1 for _ in ast.walk(tree)) > MAX_NODES:
        raise UnsafeExpressionError(f"expression {text[:60]!r}... has over {MAX_NODES} terms")

    def refuse(node: ast.AST, what: str | None = None) -> UnsafeExpressionError:
        part = what or _short(ast.get_source_segment(text, node) or type(node).__name__)
        return UnsafeExpressionError(f"expression {_short(text)!r}: {part!r} is not allowed (handsynth evaluates "
                                "arithmetic on numbers and the file's properties only)")  # fmt: skip

    def function(node: ast.expr) -> Callable[..., Any]:
        if isinstance(node, ast.Name) and node.id in FUNCTIONS:
            return FUNCTIONS[node.id]
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "math" \
                and node.attr in FUNCTIONS and hasattr(math, node.attr):  # fmt: skip
            return FUNCTIONS[node.attr]
        raise refuse(node)

    def ev(node: ast.AST) -> object:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant):
            if node.value is None or not isinstance(node.value, bool | int | float | str):
                raise refuse(node)
            return _check(node.value, text)
        if isinstance(node, ast.Name):
            if node.id in FUNCTIONS:
                raise refuse(node, f"{node.id} without a call")
            try:
                v = lookup(node.id)
            except KeyError:
                raise UnsafeExpressionError(f"expression {text!r}: {node.id!r} is not a property of the file") from None
            if not (_is_number(v) or isinstance(v, str)):
                raise refuse(node, f"{node.id} (a {type(v).__name__})")
            return _check(v, text)
        if isinstance(node, ast.Attribute):
            if isinstance(node.value, ast.Name) and node.value.id == "math" and node.attr in CONSTANTS:
                return CONSTANTS[node.attr]
            raise refuse(node)
        if isinstance(node, ast.UnaryOp):
            v = ev(node.operand)
            if isinstance(node.op, ast.Not):
                return not v
            if not _is_number(v) or not isinstance(node.op, ast.USub | ast.UAdd):
                raise refuse(node)
            return -v if isinstance(node.op, ast.USub) else +v  # type: ignore[operator]
        if isinstance(node, ast.BinOp):
            a, b = ev(node.left), ev(node.right)
            op = _BINARY.get(type(node.op))
            if op is None:
                raise refuse(node)
            if isinstance(a, str) or isinstance(b, str):
                if not (isinstance(node.op, ast.Add) and isinstance(a, str) and isinstance(b, str)):
                    raise refuse(node, "an operation on a string other than joining two")
                return _check(a + b, text)
            if isinstance(node.op, ast.Pow) and not (isinstance(a, int) and isinstance(b, int) and 0 <= b <= 64):
                a, b = float(a), float(b)  # type: ignore[arg-type]
            try:
                return _check(op(a, b), text)
            except (ArithmeticError, ValueError) as exc:
                raise UnsafeExpressionError(f"expression {text!r}: {exc}") from None
        if isinstance(node, ast.BoolOp):
            vals = [ev(v) for v in node.values]
            out = vals[0]
            for v in vals[1:]:
                out = (out and v) if isinstance(node.op, ast.And) else (out or v)
            return out
        if isinstance(node, ast.Compare):
            left = ev(node.left)
            for op_node, right_node in zip(node.ops, node.comparators, strict=True):
                right = ev(right_node)
                op = _COMPARE.get(type(op_node))
                if op is None or (isinstance(left, str) != isinstance(right, str)
                                  and not isinstance(op_node, ast.Eq | ast.NotEq)):  # fmt: skip
                    raise refuse(node)
                if not op(left, right):
                    return False
                left = right
            return True
        if isinstance(node, ast.IfExp):
            return ev(node.body) if ev(node.test) else ev(node.orelse)
        if isinstance(node, ast.Call):
            f = function(node.func)
            if node.keywords:
                raise refuse(node, "a keyword argument")
            args = [ev(a) for a in node.args]
            if not all(_is_number(a) for a in args):
                raise refuse(node, "a function of something other than numbers")
            try:
                return _check(f(*args), text)
            except (ArithmeticError, ValueError, TypeError) as exc:
                raise UnsafeExpressionError(f"expression {text!r}: {exc}") from None
        raise refuse(node)

    return ev(tree)


def _install(xacro, substitution_args) -> None:
    """xacro's ``safe_eval`` and ``$(eval ...)`` replaced by :func:`evaluate`."""

    def safe_eval(expr: str, symbols: Mapping, locals=None) -> object:  # noqa: ARG001 - xacro's signature
        return evaluate(expr, lambda name: symbols[name])

    def eval_arg(s: str, context: dict) -> str:
        args = context.get("arg", {})
        return str(evaluate(s, lambda name: substitution_args.convert_value(args[name], "auto")))

    xacro.safe_eval = safe_eval
    substitution_args._eval = eval_arg


_CLASS = re.compile(r"<class '[\w.]+'>:\s*")


def clean_message(text: str) -> str:
    """xacro's error text on one line: no Python class names, no repeated halves."""
    msg = " ".join(_CLASS.sub("", text).split())
    if msg.startswith("expression "):  # ours names the expression already: not xacro's suffix too
        msg = re.sub(r"\s*when evaluating expression '.*$", "", msg)
    words = msg.split(" ")
    for k in range(len(words) // 2, 0, -1):  # "A B A B" -> "A B"
        if words[:k] == words[k : 2 * k] and 2 * k == len(words):
            return " ".join(words[:k])
    for k in range(len(words) // 2, 0, -1):  # "A B A B tail" -> "A B tail"
        if words[:k] == words[k : 2 * k]:
            return " ".join(words[:k] + words[2 * k :])
    return msg


def _limit_resources() -> None:
    try:
        import resource
    except ImportError:  # pragma: no cover - not on POSIX: the time limit still holds
        return
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def _compile(request: dict) -> bytes:
    """The child's work: the file compiled with the safe evaluators installed."""
    import xacro
    from xacro import substitution_args
    from xacrodoc import XacroDoc, packages

    _install(xacro, substitution_args)
    packages.reset()
    if request["package_dirs"]:
        packages.look_in(request["package_dirs"])
    doc = XacroDoc.from_file(request["path"], subargs=request["args"], resolve_packages=False, walk_up=False)
    return doc.to_urdf_string().encode()


def main() -> int:
    """The child process: a JSON request on standard input; the URDF on standard output, or
    ``{"error", "kind"}`` on standard error and exit status 3."""
    request = json.loads(sys.stdin.read())
    _limit_resources()
    try:
        out = _compile(request)
    except MemoryError:
        kind, msg = "memory", f"it needs more than {MEMORY_LIMIT / 1024**3:.0f} GiB"
    except RecursionError:
        kind, msg = "memory", "its macros nest without end"
    except Exception as exc:  # xacro's own errors, ours, a package not found: one line each
        kind = "package" if type(getattr(exc, "exc", None)).__name__ == "PackageNotFoundError" \
            or type(exc).__name__ == "PackageNotFoundError" else "xacro"  # fmt: skip
        msg = clean_message(str(exc)) or type(exc).__name__
    else:
        if len(out) > request["max_bytes"]:
            kind, msg = "size", f"its URDF is {len(out):,} bytes, over {request['max_bytes']:,}"
        else:
            sys.stdout.buffer.write(out)
            return 0
    sys.stderr.write(json.dumps({"kind": kind, "error": msg}))
    return 3


if __name__ == "__main__":
    sys.exit(main())
