"""What reaches the console of a `pichs` command: errors as exactly one line, JSON as one line,
and library warnings and log records routed to a debug log instead of stderr."""
from __future__ import annotations

import json
import logging
import os
import sys
import traceback


class _NoDeformableHalfSpaceNotice(logging.Filter):
    """Drops Drake's notice that rigid half spaces do not take part in deformable contact: this
    world has no deformable bodies, and the notice was printed once per process, on every command."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "half spaces are not currently supported for deformable contact" not in record.getMessage()


def install_log_filters() -> None:
    """Drop the library notices that say nothing about this project's worlds (once per process)."""
    drake_log = logging.getLogger("drake")
    if not any(isinstance(f, _NoDeformableHalfSpaceNotice) for f in drake_log.filters):
        drake_log.addFilter(_NoDeformableHalfSpaceNotice())


class DebugLog(logging.Handler):
    """Where library warnings and log records go in the command line instead of stderr: nowhere by
    default, appended to the file $PICHS_LOG when set, and stderr with PICHS_DEBUG=1. Numpy,
    shapely, matplotlib and Drake warnings are for debugging, not for the user's one line."""

    def __init__(self):
        super().__init__(level=logging.DEBUG)
        self.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s: %(message)s"))

    def emit(self, record: logging.LogRecord) -> None:
        try:
            if os.environ.get("PICHS_DEBUG"):
                print(self.format(record), file=sys.stderr)
            elif os.environ.get("PICHS_LOG"):
                with open(os.environ["PICHS_LOG"], "a", encoding="utf-8") as fh:
                    fh.write(self.format(record) + "\n")
        except Exception:  # a log that cannot be written must not end the command
            pass


def route_library_output() -> None:
    """Send Python warnings, library log records (numpy, shapely, matplotlib, Drake, dask) and
    exceptions ignored in destructors to the DebugLog, not to stderr (idempotent)."""
    install_log_filters()
    logging.captureWarnings(True)
    root = logging.getLogger()
    if not any(isinstance(h, DebugLog) for h in root.handlers):
        root.addHandler(DebugLog())
    sys.unraisablehook = _log_unraisable


def _log_unraisable(u) -> None:
    """An exception raised where nobody can catch it (a destructor): logged at debug level."""
    logging.getLogger("pichs").debug("ignored in %r: %s: %s", u.object, getattr(u.exc_type, "__name__", u.exc_type),
                                     u.exc_value)


def one_line(text: str) -> str:
    """`text` on one line: line breaks and other control characters shown escaped, so an error is
    always exactly one line on stderr (a file name or a value may contain a newline)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def internal_error(e: BaseException) -> int:
    """Report a bug in one line (the traceback with PICHS_DEBUG=1); exit status 1."""
    if os.environ.get("PICHS_DEBUG"):
        traceback.print_exc()
    else:
        print(one_line(f"internal error: {type(e).__name__}: {e} (set PICHS_DEBUG=1 for the traceback)"),
              file=sys.stderr)
    return 1


def print_json(obj) -> None:
    """Print `obj` as one line of JSON on stdout."""
    print(json.dumps(obj, indent=None, separators=(", ", ": ")))
