"""Operation counts of CasADi graphs: the measure by which the generator chooses between
equivalent forms of an expression (recursions.cheapest_columns), and the figure reported for
every generated function (docs/operation-counts.md). They do not drift with the machine.
"""

from __future__ import annotations

import casadi as ca


def expression_operations(expression: ca.SX) -> int:
    """The arithmetic operations of an expression, counted as count_operations counts a
    function's."""
    return count_operations(ca.Function("count", ca.symvar(expression), [expression], {"cse": True}))


def count_operations(function: ca.Function) -> int:
    """Arithmetic operations: CasADi instructions other than inputs, outputs and constants."""
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}
    return sum(1 for k in range(function.n_instructions()) if function.instruction_id(k) not in skip)
