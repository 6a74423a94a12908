"""Typed exceptions of the project. The command line turns each into one line and an exit status."""
from __future__ import annotations


class PichsError(Exception):
    """Base class of every error the project raises on purpose."""

    exit_code = 2


class ScenarioError(PichsError):
    """A scenario file is not valid: names the file and the offending field."""

    def __init__(self, source: str, field: str, message: str):
        self.source = source
        self.field = field
        self.message = message
        super().__init__(f"{source}: {field}: {message}")


class InputError(PichsError):
    """A command-line argument or other user input is not acceptable."""


class UnknownObstacleError(InputError):
    """A name given on the command line is not an obstacle of the scene."""


class NoFrontierGapError(PichsError):
    """An obstacle borders no frontier gap of the current scene."""


class UnreachableError(PichsError):
    """A robot cannot reach a requested pose without collision."""

    exit_code = 3


class InfeasibleModeError(PichsError):
    """No pushing mode exists for the requested intent (no usable contact)."""

    exit_code = 3
