"""Typed exceptions of the project. The command line turns each into one line and an exit status."""
from __future__ import annotations


class PichsError(Exception):
    """Base class of every error the project raises on purpose."""

    exit_code = 2


class InputError(PichsError):
    """A command-line argument or other user input is not acceptable."""


class InputFileError(InputError):
    """An input file cannot be used: names the file and where in it (a field, "line L, column C",
    or "(file)" for the file as a whole)."""

    def __init__(self, source: str, field: str, message: str):
        self.source = source
        self.field = field
        self.message = message
        super().__init__(f"{source}: {field}: {message}")


class ScenarioError(InputFileError):
    """A scenario file is not valid: names the file and the offending field."""


class OutputError(InputError):
    """An output file cannot be written where the user asked (checked before the work where possible)."""


def brief(value, limit: int = 40) -> str:
    """A short repr of `value` for messages, at most about `limit` characters, built without ever
    formatting the whole value (a YAML alias bomb or a 1 MB string must not be repr'd first)."""
    return _cut(_brief(value, limit, 3), limit)


def _cut(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: max(limit - 3, 1)] + "..."


def _brief(value, limit: int, depth: int) -> str:
    """repr of `value` with strings cut and containers shown by their first few items (to `depth`)."""
    if isinstance(value, str):
        return repr(value[: limit + 1])
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 128:
        return f"<an integer of about {int(value.bit_length() * 0.30103)} digits>"
    if isinstance(value, (list, tuple, dict)):
        if depth == 0:
            return "[...]" if not isinstance(value, dict) else "{...}"
        items = list(value.items())[:4] if isinstance(value, dict) else list(value[:4])
        parts = []
        for it in items:
            if isinstance(value, dict):
                parts.append(f"{_brief(it[0], limit, depth - 1)}: {_brief(it[1], limit, depth - 1)}")
            else:
                parts.append(_brief(it, limit, depth - 1))
            if sum(map(len, parts)) > limit:
                break
        more = ", ..." if len(parts) < len(value) else ""
        o, c = ("{", "}") if isinstance(value, dict) else ("(", ")") if isinstance(value, tuple) else ("[", "]")
        return o + ", ".join(parts) + more + c
    return _cut(repr(value), limit)


class UnknownObstacleError(InputError):
    """A name given on the command line is not an obstacle of the scene."""


class NoFrontierGapError(PichsError):
    """An obstacle borders no frontier gap of the current scene."""


class UnreachableError(PichsError):
    """A robot cannot reach a requested pose without collision."""

    exit_code = 3


class ParkingError(UnreachableError):
    """An idle robot cannot get clear of the vehicle's swept corridor (no free spot off it that a
    collision-free path reaches): the vehicle must not be sent."""


class InfeasibleModeError(PichsError):
    """No pushing mode exists for the requested intent (no usable contact)."""

    exit_code = 3
