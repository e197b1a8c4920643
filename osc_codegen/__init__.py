"""osc-codegen: dependency-free C for operational-space dynamics, by the O(n) recursions
of Kreutz-Delgado, Jain and Rodriguez (IJRR 1992)."""

__version__ = "0.1.0"
