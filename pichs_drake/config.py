"""Loading dataclass configs (controllers/*.yaml) with typed errors instead of tracebacks.

Every field of a config dataclass has a default; a YAML file overrides some of them. Unknown keys
and values of the wrong type are refused with one line naming the file and the key. (Drake's
yaml_load_typed does not resolve postponed annotations such as `list[float]`, hence this loader.)
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, TypeVar

import yaml

from pichs_drake.errors import InputError

T = TypeVar("T")

REPO_ROOT = Path(__file__).resolve().parent.parent
MODELS_DIR = REPO_ROOT / "models"
CONTROLLERS_DIR = REPO_ROOT / "controllers"
SCENARIOS_DIR = MODELS_DIR / "scenarios"


def _coerce(value: Any, default: Any, where: str) -> Any:
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise InputError(f"{where}: expected true or false, got {value!r}")
        return value
    if isinstance(default, (int, float)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"{where}: expected a finite number, got {value!r}")
        if isinstance(default, int) and not isinstance(default, bool):
            if float(value) != int(value):
                raise InputError(f"{where}: expected an integer, got {value!r}")
            return int(value)
        return float(value)
    if isinstance(default, (list, tuple)):
        if not isinstance(value, list) or len(value) != len(default):
            raise InputError(f"{where}: expected a list of {len(default)} values, got {value!r}")
        return type(default)(_coerce(v, d, f"{where}[{i}]") for i, (v, d) in enumerate(zip(value, default)))
    if isinstance(default, str):
        if not isinstance(value, str):
            raise InputError(f"{where}: expected a string, got {value!r}")
        return value
    return value


def controller_file(name: str, given: str | Path | None = None) -> str | None:
    """The config file to load for `name` (e.g. "search.yaml"): `given` if set, else the
    repository's controllers/ copy if there is one, else None (the code's defaults)."""
    if given is not None:
        return str(given)
    default = CONTROLLERS_DIR / name
    return str(default) if default.is_file() else None


def load_config(schema: type[T], path: str | Path | None) -> T:
    """Load `path` into the dataclass `schema` (defaults for missing fields); None gives the defaults."""
    base = schema()
    if path is None:
        return base
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such config file")
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as e:
        raise InputError(f"{path}: not valid YAML ({str(e).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a mapping of settings")
    fields = {f.name for f in dataclasses.fields(base)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - fields)
    if unknown:
        raise InputError(f"{path}: {unknown[0]}: unknown setting (known: {', '.join(sorted(fields))})")
    values = {k: _coerce(v, getattr(base, k), f"{path}: {k}") for k, v in data.items()}
    return dataclasses.replace(base, **values)  # type: ignore[type-var]


def save_config(cfg, path: str | Path, header: str = "") -> Path:
    """Write a dataclass config as YAML (one `name: value` per field, loadable by load_config)."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for f in dataclasses.fields(cfg):
        lines.append(yaml.safe_dump({f.name: getattr(cfg, f.name)}, default_flow_style=True).strip().strip("{}"))
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return out
