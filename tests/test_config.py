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


def test_sections_fill_their_own_dataclasses_and_a_complete_file_names_what_is_missing(tmp_path):
    from pichs_drake.config import read_sections

    layout = {None: ModeConfig, "world": StationConfig}
    c = read_sections({"spacing_m": 0.2, "world": {"time_step_s": 0.002}}, layout, "f.yaml")
    assert c[None].spacing_m == 0.2 and c["world"].time_step_s == 0.002 and c[None].standoff_m == ModeConfig().standoff_m
    with pytest.raises(InputError, match=r"^f.yaml: world.time_step: unknown setting"):
        read_sections({"world": {"time_step": 1.0}}, layout, "f.yaml")
    with pytest.raises(InputError, match=r"^f.yaml: world: expected a mapping"):
        read_sections({"world": 3}, layout, "f.yaml")
    with pytest.raises(InputError, match=r"^f.yaml: residual_weights: missing"):
        read_sections({"world": {}}, layout, "f.yaml", complete=True)
