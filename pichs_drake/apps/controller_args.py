"""The controller set a `pichs` command runs with (`--controllers DIR`), loaded once per command.
Apart from apps/options.py, which apps/controllers.py itself uses for its ranges."""
from __future__ import annotations


def controllers(args):
    """The controller set of a command: `--controllers DIR` (default: the shipped set), loaded and
    checked once (a bad set: InputFileError naming the file and the key, exit 2)."""
    if getattr(args, "controller_set", None) is None:
        from pichs_drake.apps.controllers import ControllerSet

        args.controller_set = ControllerSet.load(getattr(args, "controllers", None))
    return args.controller_set
