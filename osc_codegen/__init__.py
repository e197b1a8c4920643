"""osc-codegen: dependency-free C for operational-space dynamics, by the O(n) recursions
of Kreutz-Delgado, Jain and Rodriguez (IJRR 1992)."""

__version__ = "0.1.0"


def load(folder, compiler=None):
    """Compile (or reuse the cached build of) a generated folder; see :mod:`osc_codegen.binding`."""
    from .binding import load as _load

    return _load(folder, compiler)
