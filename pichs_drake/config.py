"""Loading dataclass configs (controllers/*.yaml) with typed errors instead of tracebacks.

Every field of a config dataclass has a default; a YAML file overrides some of them. Unknown keys
and values of the wrong type are refused with one line naming the file and the key. (Drake's
yaml_load_typed does not resolve postponed annotations such as `list[float]`, hence this loader.)
The file is read by `files.load_yaml`, with the limits of every YAML file the tools read.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, TypeVar

import yaml

from pichs_drake.errors import InputError, brief
from pichs_drake.files import atomic_write, kind, load_yaml, yaml_number

T = TypeVar("T")

REPO_ROOT = Path(__file__).resolve().parent.parent
MODELS_DIR = REPO_ROOT / "models"
CONTROLLERS_DIR = REPO_ROOT / "controllers"
SCENARIOS_DIR = MODELS_DIR / "scenarios"


def _coerce(value: Any, default: Any, where: str) -> Any:
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise InputError(f"{where}: expected true or false, got {kind(value)}")
        return value
    if isinstance(default, (int, float)):
        try:
            v = yaml_number(value)
        except ValueError as e:
            raise InputError(f"{where}: {e}") from None
        if isinstance(default, int) and not isinstance(default, bool):
            if v != int(v):
                raise InputError(f"{where}: expected an integer, got {brief(value)}")
            return int(v)
        return v
    if isinstance(default, (list, tuple)):
        if not isinstance(value, list) or len(value) != len(default):
            raise InputError(f"{where}: expected a list of {len(default)} values, got {kind(value)}")
        return type(default)(_coerce(v, d, f"{where}[{i}]") for i, (v, d) in enumerate(zip(value, default)))
    if isinstance(default, str):
        if not isinstance(value, str):
            raise InputError(f"{where}: expected a string, got {kind(value)}")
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
    data = load_yaml(path, "config file")
    if data is None:
        data = {}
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
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for f in dataclasses.fields(cfg):
        lines.append(yaml.safe_dump({f.name: getattr(cfg, f.name)}, default_flow_style=True).strip().strip("{}"))
    return atomic_write(path, "\n".join(lines) + "\n")
