"""The arithmetic one right-hand side evaluates, counted in the source
(``bikesim bench --ops``)."""

from __future__ import annotations

import ast
import collections
import inspect
import pathlib

from bikesim.physics import core


ARITHMETIC = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)


def operation_counts(source: str, names) -> dict:
    """Arithmetic operations (+ - * / ** and unary minus, each one) and
    function calls in each named function of Python source, counted on its
    syntax tree: every line is run once, so for straight-line generated code
    this is the work of one call. {name: (operations, Counter of calls)}."""
    found = {}
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef) and node.name in names:
            ops, calls = 0, collections.Counter()
            for sub in ast.walk(node):
                if isinstance(sub, ast.BinOp) and isinstance(sub.op, ARITHMETIC):
                    ops += 1
                elif isinstance(sub, ast.UnaryOp) and isinstance(sub.op, ast.USub):
                    ops += 1
                elif isinstance(sub, ast.Call):
                    calls[ast.unparse(sub.func)] += 1
            found[node.name] = (ops, calls)
    return found


def rhs_operations() -> list:
    """What one RHS evaluates: the generated reduced equations and the
    scalar code around them (core.rhs_of_trig, all four mode branches
    counted, so a bound), and for comparison the full path the outputs
    take. Rows (what, operations)."""
    import bikesim._data.generated_eom.whipple as whipple
    generated = operation_counts(pathlib.Path(whipple.__file__).read_text(),
                                 ("reduced", "eom", "constraint_jacobian"))
    scalar = operation_counts(inspect.getsource(core), ("rhs_of_trig",))["rhs_of_trig"][0]
    return [("reduced equations (generated)", generated["reduced"][0]),
            ("free accelerations, state derivative (core.rhs_of_trig)", scalar),
            ("one RHS in all", generated["reduced"][0] + scalar),
            ("the outputs' path: mass matrix and forcing (generated eom)", generated["eom"][0]),
            ("the outputs' path: constraint Jacobian (generated)",
             generated["constraint_jacobian"][0])]
