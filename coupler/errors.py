"""Errors a user can act on. The CLI prints them as one paragraph and exits with 2.

EngineError lives with the adapters (they raise it); it is re-exported here.
"""
from adapters.engine_error import EngineError

__all__ = ["UserError", "CaseError", "EngineError", "StabilityError", "MeshError"]


class UserError(Exception):
    """Base of every error caused by input or environment, not by a bug."""

    exit_code = 2


class CaseError(UserError):
    """A case file is wrong: names the file, the key, the value and what is allowed."""

    def __init__(self, path, key, value, allowed, why=""):
        self.path, self.key, self.value, self.allowed = str(path), key, value, allowed
        what = f"has {why}" if why else f"= {value!r} is not allowed"
        super().__init__(f"{self.path}: key '{key}' {what}. Allowed: {allowed}.")


class StabilityError(UserError):
    """The coupled run left its safe range (lost particles, diverging iteration)."""


class MeshError(UserError):
    """A mesh LIGGGHTS would silently alter (degenerate, duplicate, outside the box)."""
