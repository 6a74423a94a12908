"""Config files: defaults, overrides, and one-line errors."""
import pytest

from pichs_drake.config import load_config
from pichs_drake.errors import InputError
from pichs_drake.modes.solve import ModeConfig
from pichs_drake.world.station import StationConfig


def test_overrides_and_errors(tmp_path):
    f = tmp_path / "m.yaml"
    f.write_text("spacing_m: 0.05\nresidual_weights: [1, 1, 2]\nneighbour_count: 3\n")
    c = load_config(ModeConfig, f)
    assert c.spacing_m == 0.05 and c.residual_weights == [1.0, 1.0, 2.0] and c.neighbour_count == 3
    assert c.standoff_m == ModeConfig().standoff_m
    for text, word in (("spacing: 1\n", "unknown"), ("spacing_m: fast\n", "number"),
                       ("residual_weights: [1, 2]\n", "list"), ("neighbour_count: 2.5\n", "integer"),
                       ("- 1\n", "mapping"), ("a: [\n", "YAML")):
        f.write_text(text)
        with pytest.raises(InputError, match=word):
            load_config(ModeConfig, f)
    with pytest.raises(InputError, match="no such"):
        load_config(StationConfig, tmp_path / "none.yaml")
    assert load_config(StationConfig, None) == StationConfig()


@pytest.mark.parametrize("schema,name", [("pichs_drake.search.pichs:SearchConfig", "search.yaml"),
                                         ("pichs_drake.execution.supervisor:ExecConfig", "execution.yaml")])
def test_shipped_config_files_equal_the_defaults(schema, name):
    import importlib

    from pichs_drake.config import CONTROLLERS_DIR

    mod, cls = schema.split(":")
    c = getattr(importlib.import_module(mod), cls)
    assert load_config(c, CONTROLLERS_DIR / name) == c()
