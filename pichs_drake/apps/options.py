"""Values of command-line options, checked by one rule for every command.

Every numeric option is parsed by `number(...)` (an argparse `type`), which refuses what is not a
finite number (or integer) inside the option's range, so `--time-limit nan`, `--latency inf` and
`--seed -1` are the same one-line error, exit 2, in every command, before any work. `in_range` is
the rule itself, also used by library code that takes the same values from Python (the stand-in's
Faults). LCM URLs and `--blackout T:D` are checked here too.
"""
from __future__ import annotations

import argparse
import math
import re

from pichs_drake.errors import InputError

MAX_TIME_S = 86_400.0  # [s] time limits, durations, blackout times: at most a day
MAX_SEED = 2**32 - 1  # seeds are 0 .. 2^32 - 1 (numpy's SeedSequence takes any, the JSON reports keep them exact)
MAX_TEXT = 64  # characters of a numeric option's text (a 10 000-digit integer is no option)
# The stand-in's faults [unit]: (lower, upper) bounds, both included unless noted at the use.
NOISE_M = (0.0, 1.0)  # [m] pose noise sigma
LATENCY_S = (0.0, 10.0)  # [s]
DROP = (0.0, 1.0)  # [-] probability of a lost frame, upper bound excluded
RATE_HZ = (1.0, 1000.0)  # [Hz] motion-capture frame rate
# Largest |component| of a --twist [m/s, m/s, rad/s].
MAX_TWIST = 100.0


def in_range(value, name: str, lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
             hi_open: bool = False, integer: bool = False):
    """`value` if it is a finite number (an int when `integer`) inside the bounds (open where said);
    raises InputError naming `name` ("--seed") and the allowed range otherwise."""
    ok = isinstance(value, int) if integer else isinstance(value, (int, float))
    ok = ok and not isinstance(value, bool) and (isinstance(value, int) or math.isfinite(value))
    if ok and lo is not None:
        ok = value > lo if lo_open else value >= lo
    if ok and hi is not None:
        ok = value < hi if hi_open else value <= hi
    if not ok:
        raise InputError(f"{name}: must be {describe(lo, hi, lo_open, hi_open, integer)}, got {value!r}")
    return value


def describe(lo, hi, lo_open: bool = False, hi_open: bool = False, integer: bool = False) -> str:
    """The allowed values in words and interval notation: 'a number in (0, 86400]'."""
    what = "an integer" if integer else "a finite number"
    if lo is None and hi is None:
        return what
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"

    def fmt(v, inf: str) -> str:
        return inf if v is None else str(int(v)) if integer else f"{v:g}"

    return f"{what} in {left}{fmt(lo, '-inf')}, {fmt(hi, 'inf')}{right}"


def number(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False, hi_open: bool = False,
           integer: bool = False):
    """An argparse `type` for a numeric option: the text as a float (an int when `integer`),
    checked by `in_range`; a bad value is argparse's one-line error (exit 2)."""
    def parse(text: str):
        value = parse_text(text, integer)
        try:
            return in_range(value, "", lo, hi, lo_open=lo_open, hi_open=hi_open, integer=integer)
        except InputError:
            raise argparse.ArgumentTypeError(
                f"must be {describe(lo, hi, lo_open, hi_open, integer)}, got {text[:MAX_TEXT]!r}") from None

    parse.__name__ = "integer" if integer else "number"
    return parse


def parse_text(text: str, integer: bool = False):
    """The number written in `text` (int or float); argparse.ArgumentTypeError if it is none."""
    what = "an integer" if integer else "a number"
    if len(text) > MAX_TEXT:
        raise argparse.ArgumentTypeError(f"expected {what}, got {len(text)} characters")
    try:
        return int(text) if integer else float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


def blackout(text: str) -> tuple[float, float]:
    """`--blackout T:D`: no pose frames from T for D seconds, T in [0, MAX_TIME_S], D in (0, MAX_TIME_S]."""
    parts = text.split(":")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected T:D in seconds, got {text[:MAX_TEXT]!r}")
    t = number(0.0, MAX_TIME_S)(parts[0])
    d = number(0.0, MAX_TIME_S, lo_open=True)(parts[1])
    return (t, d)


_UDPM = re.compile(r"udpm://(?:(?P<host>[^:?/]*)(?::(?P<port>[^?]*))?)?(?:\?(?P<query>.*))?\Z")
_UDPM_PARAMS = {"ttl": (0, 255), "recv_buf_size": (1, 2**31 - 1)}


def lcm_url(text: str) -> str:
    """An LCM URL: `memq://...` (one process) or `udpm://GROUP:PORT?ttl=N` with a multicast group
    (224.0.0.0 to 239.255.255.255), a port 1..65535 and parameters ttl (0..255) and recv_buf_size;
    liblcm itself only prints a complaint and runs deaf, so it is refused here (exit 2)."""
    if text.startswith("memq://"):
        return text
    m = _UDPM.match(text)
    if not m:
        raise argparse.ArgumentTypeError(f"expected memq://... or udpm://GROUP:PORT?ttl=N, got {text[:MAX_TEXT]!r}")
    host, port, query = m.group("host"), m.group("port"), m.group("query")
    if host:
        octets = host.split(".")
        if len(octets) != 4 or not all(o.isdigit() and len(o) <= 3 and int(o) <= 255 for o in octets) \
                or not 224 <= int(octets[0]) <= 239:
            raise argparse.ArgumentTypeError(f"{host[:MAX_TEXT]!r} is not a multicast IPv4 group "
                                             "(224.0.0.0 to 239.255.255.255)")
    if port is not None and not (port.isdigit() and len(port) <= 5 and 1 <= int(port) <= 65535):
        raise argparse.ArgumentTypeError(f"port {port[:MAX_TEXT]!r} is not 1 to 65535")
    for item in filter(None, (query or "").split("&")):
        key, _, value = item.partition("=")
        if key not in _UDPM_PARAMS:
            raise argparse.ArgumentTypeError(f"unknown udpm parameter {key[:MAX_TEXT]!r} "
                                             f"(known: {', '.join(_UDPM_PARAMS)})")
        lo, hi = _UDPM_PARAMS[key]
        if not (value.isdigit() and len(value) <= 10 and lo <= int(value) <= hi):
            raise argparse.ArgumentTypeError(f"{key} must be an integer in [{lo}, {hi}], got {value[:MAX_TEXT]!r}")
    return text
