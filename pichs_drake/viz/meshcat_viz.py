"""Meshcat: a headless server, the scene-graph visualiser, recordings saved as self-contained HTML.

Nothing starts at import time; callers create the Meshcat instance they need.
"""
from __future__ import annotations

from pathlib import Path

from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams, Role


def start_meshcat(port: int | None = None) -> Meshcat:
    """A Meshcat server on localhost (a free port unless one is given); it runs headless."""
    params = MeshcatParams()
    params.host = "localhost"
    if port is not None:
        params.port = port
    return Meshcat(params)


def add_visualizer(builder, scene_graph, meshcat: Meshcat, publish_period_s: float = 1.0 / 30.0):
    """Draw the illustration geometry of `scene_graph` in `meshcat`."""
    p = MeshcatVisualizerParams()
    p.role = Role.kIllustration
    p.publish_period = publish_period_s
    return MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, p)


def set_top_camera(meshcat: Meshcat, size: tuple[float, float]) -> None:
    """Look down on the room from above and a little to the side."""
    X, Y = size
    meshcat.SetCameraPose([0.5 * X, -0.6 * Y, 1.2 * max(X, Y)], [0.5 * X, 0.5 * Y, 0.0])


def save_recording_html(meshcat: Meshcat, visualizer, path: str | Path) -> Path:
    """Publish the visualiser's recording and write Meshcat's self-contained HTML page to `path`."""
    visualizer.StopRecording()
    visualizer.PublishRecording()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(meshcat.StaticHtml(), encoding="utf-8")
    return out
