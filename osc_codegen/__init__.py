"""osc-codegen: dependency-free C for operational-space dynamics, by the O(n) recursions
of Kreutz-Delgado, Jain and Rodriguez (IJRR 1992).

``osc_codegen.load(DIR)`` compiles and loads a generated folder (binding.py); it needs
numpy and a C compiler only. Every refusal of the package is an :class:`OscCodegenError`.
"""

from .binding import Robot, load
from .errors import CompileError, FolderError, ModelError, OscCodegenError, OscError, OutputError, UsageError

__version__ = "0.1.0"

__all__ = ["load", "Robot", "OscCodegenError", "ModelError", "UsageError", "OutputError", "FolderError",
           "CompileError", "OscError", "__version__"]
