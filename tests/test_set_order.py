"""No loop of the project's code runs in a set's order.

A set of strings iterates in the order of the strings' hashes, which Python seeds per process (PYTHONHASHSEED): a sum
over such a loop takes another order in the next process, and its last bits change. Two such loops made the
least-squares covariance and calibrate's coefficient file differ between processes (fixed in
``surrogate.identification.propagation._error_blocks`` and ``surrogate.calibration.index_fit``). This test reads the
source: a ``for`` loop, a comprehension, or a ``list``/``tuple``/``sum``/``dict.fromkeys``/``join``/numpy array over a
set expression (``set(...)``, ``frozenset(...)``, a set literal or comprehension, or ``&``, ``|``, ``-``, ``^`` of
them) is refused; ``sorted(set(...))`` and membership tests are fine.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mmg", "surrogate", "uq", "reports", "benchmarks")
ORDERED_FROM = {"list", "tuple", "sum", "fromkeys", "join", "array", "asarray", "fromiter", "concatenate", "stack",
                "enumerate", "zip", "map", "next", "iter", "min", "max"}
"""Calls whose result follows their argument's iteration order (min and max: which of equal keys comes first)."""


def _is_set(node: ast.AST) -> bool:
    if isinstance(node, (ast.Set, ast.SetComp)):
        return True
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("set", "frozenset"):
        return True
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.BitAnd, ast.BitOr, ast.Sub, ast.BitXor)):
        return _is_set(node.left) or _is_set(node.right)
    return False


def set_order_loops(source: str, name: str = "<source>") -> list[str]:
    """``name:line`` of every loop, comprehension or order-keeping call over a set expression in ``source``."""
    found = []
    for node in ast.walk(ast.parse(source, name)):
        if isinstance(node, (ast.For, ast.AsyncFor, ast.comprehension)) and _is_set(node.iter):
            found.append(f"{name}:{getattr(node, 'lineno', node.iter.lineno)}")
        elif isinstance(node, ast.Call) and node.args and _is_set(node.args[0]):
            func = node.func
            called = func.id if isinstance(func, ast.Name) else func.attr if isinstance(func, ast.Attribute) else ""
            if called in ORDERED_FROM:
                found.append(f"{name}:{node.lineno}")
    return found


@pytest.mark.parametrize("snippet", [
    "for ch in set(a) & set(b):\n    c += a[ch] * b[ch]\n",  # the covariance's error blocks before the fix
    "disc = {k: table[k] for k in set(kinds)}\n",  # the index fit's per-kind table before the fix
    "for t in set(tags) - set(scaling):\n    apply(t)\n",  # the benchmark's variant tags before the fix
    "total = sum({x, y, z})\n",
    "names = ', '.join(set(names) - {'r'})\n",
    "order = list(frozenset(keys))\n",
])
def test_the_check_finds_a_loop_in_a_sets_order(snippet):
    assert set_order_loops(snippet) == ["<source>:1"]


@pytest.mark.parametrize("snippet", [
    "for k in sorted(set(kinds)):\n    pass\n",
    "ok = 'r' in set(names)\n",
    "for k in dict.fromkeys(kinds):\n    pass\n",
    "n = len(set(kinds))\n",
    "missing = set(a) - set(b)\n",
])
def test_an_ordered_loop_or_a_membership_test_passes(snippet):
    assert set_order_loops(snippet) == []


def test_no_loop_of_the_packages_runs_in_a_sets_order():
    found = [hit for package in PACKAGES for path in sorted((ROOT / package).rglob("*.py"))
             for hit in set_order_loops(path.read_text(), str(path.relative_to(ROOT)))]
    assert not found, ("loops over a set, whose order changes from one process to the next (sort it, or keep the "
                       "order of the list it came from): " + ", ".join(found))
