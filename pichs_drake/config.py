"""Loading dataclass configs (controllers/*.yaml) with typed errors instead of tracebacks."""
from __future__ import annotations

from pathlib import Path
from typing import TypeVar

from pichs_drake.errors import InputError

T = TypeVar("T")

REPO_ROOT = Path(__file__).resolve().parent.parent
MODELS_DIR = REPO_ROOT / "models"
CONTROLLERS_DIR = REPO_ROOT / "controllers"
SCENARIOS_DIR = MODELS_DIR / "scenarios"


def load_config(schema: type[T], path: str | Path | None) -> T:
    """Load `path` into the dataclass `schema` (defaults for missing fields); None gives the defaults."""
    if path is None:
        return schema()
    from pydrake.common.yaml import yaml_load_typed

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such config file")
    try:
        return yaml_load_typed(schema=schema, filename=str(p), defaults=schema())
    except RuntimeError as e:
        raise InputError(f"{path}: {e}") from None
