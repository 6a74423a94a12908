"""Every notebook runs top to bottom in a fresh kernel, with short settings passed as parameters
(a cell inserted after the one tagged `parameters`), and is committed without outputs."""
import nbformat
import pytest
from conftest import ROOT
from nbclient import NotebookClient

SHORT = {
    "01_wccg.ipynb": "scenes = ['nominal.yaml', 'hardware_5x6.yaml']",
    "02_pushing_modes.ipynb": "n_intents = 8",
    "03_pichs_search.ipynb": "scene_file = 'tests/scenes/one_box.yaml'\nexecute = True\ntime_limit_s = 30.0",
    "04_push_controller_tuning.ipynb": "sweep_values = [1.0, 100.0]",
    "05_hardware_loop.ipynb": "drop = 0.2\nlatency_s = 0.1\nblackout = (4.0, 1.0)",
}


@pytest.mark.parametrize("name", sorted(SHORT))
def test_notebook_runs(name, tmp_path):
    nb = nbformat.read(ROOT / "notebooks" / name, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit notebooks without outputs"
    k = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
    nb.cells.insert(k + 1, nbformat.v4.new_code_cell(SHORT[name]))
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(ROOT / "notebooks")}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    checks = {"01_wccg.ipynb": "connected = False", "02_pushing_modes.ipynb": "hits 1",
              "03_pichs_search.ipynb": "success vehicle reached goal: True",
              "04_push_controller_tuning.ipynb": "pichs plan used the tuned set: True",
              "05_hardware_loop.ipynb": "'status': 'success'"}
    assert checks[name] in text, text[-2000:]
    if name == "04_push_controller_tuning.ipynb":  # the sweep picked the stiffer position gain (it settles)
        assert "q_position = 100.0" in text.split("saved ")[1].splitlines()[0], text
