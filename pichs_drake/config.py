"""Loading dataclass configs (controllers/*.yaml) with typed errors instead of tracebacks.

Every field of a config dataclass has a default; a YAML file sets some of them (`load_config`), or
all of them (`complete`: a controller set, `apps/controllers.py`). A file's top level fills one
dataclass and its nested mappings (sections) fill others (`read_sections`). Unknown keys, missing
ones where all are required and values of the wrong type are refused with one line naming the
file and the key (InputFileError). Fields that hold a dataclass are no settings of the file: the
caller fills them from their own file. (Drake's yaml_load_typed does not resolve postponed
annotations such as `list[float]`, hence this loader.) Files are read by `files.load_yaml`, with
the limits of every YAML file the tools read.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Iterable, TypeVar

from pichs_drake.errors import InputFileError, brief
from pichs_drake.files import kind, load_yaml, yaml_number

T = TypeVar("T")

REPO_ROOT = Path(__file__).resolve().parent.parent
MODELS_DIR = REPO_ROOT / "models"
# The shipped controller set: the package's copy (in a checkout, pichs_drake/controllers is a link
# to the repository's controllers/, so this is that folder).
CONTROLLERS_DIR = (Path(__file__).resolve().parent / "controllers").resolve()
SCENARIOS_DIR = MODELS_DIR / "scenarios"


def _coerce(value: Any, default: Any) -> Any:
    """`value` (as loaded from YAML) as the type of `default`; raises ValueError saying what is wrong."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f"expected true or false, got {kind(value)}")
        return value
    if isinstance(default, (int, float)):
        v = yaml_number(value)
        if isinstance(default, int) and not isinstance(default, bool):
            if v != int(v):
                raise ValueError(f"expected an integer, got {brief(value)}")
            return int(v)
        return v
    if isinstance(default, (list, tuple)):
        if not isinstance(value, list) or len(value) != len(default):
            raise ValueError(f"expected a list of {len(default)} values, got {kind(value)}")
        out = []
        for i, (v, d) in enumerate(zip(value, default)):
            try:
                out.append(_coerce(v, d))
            except ValueError as e:
                raise ValueError(f"[{i}]: {e}") from None
        return type(default)(out)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ValueError(f"expected a string, got {kind(value)}")
        return value
    return value


def settings(schema: type) -> list[str]:
    """The names a config file sets for the dataclass `schema`: its fields, except those holding
    a dataclass (a nested config, filled from its own file or section by the caller)."""
    base = schema()
    return [f.name for f in dataclasses.fields(base) if not dataclasses.is_dataclass(getattr(base, f.name))]


def coerce_setting(schema: type, name: str, value: Any, source: str, key: str | None = None) -> Any:
    """`value` as setting `name` of `schema` takes it (the type of its default); raises
    InputFileError(source, key or name, why) otherwise."""
    try:
        return _coerce(value, getattr(schema(), name))
    except ValueError as e:
        raise InputFileError(source, key or name, str(e)) from None


def fill_config(schema: type[T], data: Any, source: str, prefix: str = "", skip: Iterable[str] = (),
                complete: bool = False, later: Iterable[str] = ()) -> T:
    """The dataclass `schema` with the settings in the mapping `data` (defaults for the others;
    with `complete`, a missing setting is an error, but for those in `later`: settings added after
    such files were first written, which take their defaults). Keys in `skip` belong to someone
    else (the sections of a file). Unknown keys and values of the wrong type raise InputFileError
    naming `source` and the key (`prefix` + name: a section's keys are `section.name`)."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputFileError(source, prefix.rstrip(".") or "(file)", f"expected a mapping of settings, got {kind(data)}")
    names = settings(schema)
    unknown = sorted((k for k in data if k not in names and k not in set(skip)), key=str)
    if unknown:
        key = unknown[0] if isinstance(unknown[0], str) else brief(unknown[0])
        raise InputFileError(source, f"{prefix}{key[:80]}", f"unknown setting (known: {', '.join(names)})")
    if complete:
        missing = [n for n in names if n not in data and n not in set(later)]
        if missing:
            raise InputFileError(source, prefix + missing[0], "missing (every setting is written in the file)")
    values = {k: coerce_setting(schema, k, v, source, prefix + k) for k, v in data.items() if k in names}
    return dataclasses.replace(schema(), **values)  # type: ignore[type-var]


def read_sections(data: Any, layout: dict[str | None, type], source: str, complete: bool = False,
                  later: dict[str | None, Iterable[str]] | None = None) -> dict:
    """A config file's parsed YAML `data` as the dataclasses of `layout`: its top level fills
    layout[None], each nested mapping `name:` fills layout[name] (a section); `later[section]`:
    the settings a complete file may lack (fill_config). Returns {None or section name:
    dataclass}; raises InputFileError (see fill_config)."""
    later = later or {}
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputFileError(source, "(file)", f"expected a mapping of settings, got {kind(data)}")
    sections = [k for k in layout if k is not None]
    out = {}
    for name, schema in layout.items():
        if name is None:
            out[None] = fill_config(schema, data, source, skip=sections, complete=complete, later=later.get(None, ()))
            continue
        if name not in data and complete:
            raise InputFileError(source, name, f"missing section (the settings of {schema.__name__})")
        out[name] = fill_config(schema, data.get(name), source, prefix=f"{name}.", complete=complete,
                                later=later.get(name, ()))
    return out


def load_config(schema: type[T], path: str | Path | None) -> T:
    """Load `path` into the dataclass `schema` (defaults for missing fields); None gives the defaults."""
    if path is None:
        return schema()
    return read_sections(load_yaml(path, "config file"), {None: schema}, str(path))[None]
