"""Every refusal osc-codegen makes, under one base class.

A library user catches :class:`OscCodegenError` for "anything osc-codegen
refuses"; the command line prints its message as one line and exits 1. Each
subclass also derives from the built-in exception it stands for, so code that
catches ``ValueError`` or ``FileNotFoundError`` keeps working.

This module imports nothing of the package, so every stage can raise these.
"""

from __future__ import annotations


class OscCodegenError(Exception):
    """The base of every error osc-codegen raises on purpose; the message names the culprit."""


class ModelError(OscCodegenError, ValueError):
    """A robot description, tip, lock or option that cannot be generated."""


class UsageError(OscCodegenError, ValueError):
    """A command line or option value that does not make sense."""


class OutputError(OscCodegenError, RuntimeError):
    """The output folder cannot be written; the message names the path."""


class FolderError(OscCodegenError, FileNotFoundError):
    """A folder that is not a generated osc-codegen folder (no manifest, no source)."""


class CompileError(OscCodegenError, RuntimeError):
    """The C compiler rejected the generated C, or there is none; the message holds its output."""


class OscError(OscCodegenError, RuntimeError):
    """A generated function returned a non-zero code (a singular pose, a bad damping)."""


__all__ = ["OscCodegenError", "ModelError", "UsageError", "OutputError", "FolderError", "CompileError", "OscError"]
