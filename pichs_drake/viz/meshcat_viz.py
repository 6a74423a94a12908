"""Meshcat: a headless server, the scene-graph visualiser, recordings saved as self-contained HTML.

Nothing starts at import time; callers create the Meshcat instance they need.
"""
from __future__ import annotations

from pathlib import Path

from pydrake.geometry import Meshcat, MeshcatParams

from pichs_drake.files import atomic_write


def start_meshcat(port: int | None = None) -> Meshcat:
    """A Meshcat server on localhost (a free port unless one is given); it runs headless."""
    params = MeshcatParams()
    params.host = "localhost"
    if port is not None:
        params.port = port
    return Meshcat(params)


def set_top_camera(meshcat: Meshcat, size: tuple[float, float]) -> None:
    """Look down on the room from above and a little to the side."""
    X, Y = size
    meshcat.SetCameraPose([0.5 * X, -0.6 * Y, 1.2 * max(X, Y)], [0.5 * X, 0.5 * Y, 0.0])


def save_recording_html(meshcat: Meshcat, visualizer, path: str | Path) -> Path:
    """Publish the visualiser's recording and write Meshcat's self-contained HTML page to `path`."""
    visualizer.StopRecording()
    visualizer.PublishRecording()
    return write_html(meshcat, path)


def write_html(meshcat: Meshcat, path: str | Path) -> Path:
    """Write Meshcat's self-contained HTML page (scene and animation) to `path`, atomically."""
    return atomic_write(path, meshcat.StaticHtml())


class Recording:
    """A Meshcat recording of one simulation saved as a self-contained HTML page, or nothing when
    `path` is None: `meshcat` (None then) goes to the world builder, `start(visualizer)` before
    simulating, `save()` after."""

    def __init__(self, path: str | Path | None, room_size: tuple[float, float]):
        self.path = path
        self.meshcat = start_meshcat() if path else None
        self._visualizer = None
        if self.meshcat is not None:
            set_top_camera(self.meshcat, room_size)

    def start(self, visualizer) -> None:
        """Start recording what `visualizer` (the world's MeshcatVisualizer) draws."""
        if self.meshcat is not None:
            self._visualizer = visualizer
            visualizer.StartRecording(False)

    def save(self) -> Path | None:
        """Write the recording to `path` (nothing without a path); returns the file written."""
        if self._visualizer is None:
            return None
        return save_recording_html(self.meshcat, self._visualizer, self.path)
