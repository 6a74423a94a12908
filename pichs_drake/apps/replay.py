"""`pichs replay`: a recorded run's LCM traffic fed back, at its recorded times, into the hardware
station's estimator; the estimated poses are sampled at 10 Hz into a Meshcat animation. The loop's
timing figures (e-stop latency, longest gap between commands, planning time) come from the log's
event times by the function `pichs hardware` uses on its own traffic (`lcm_io.loop_figures`)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from pichs_drake.errors import InputError
from pichs_drake.scene.model import Obstacle, Robot, Scene, Vehicle, Workspace
from pichs_drake.viz.pose_display import save_animation_html
from pichs_drake.world import lcm_io
from pichs_drake.world.lcm_station import make_hardware_station


def read_log(path: str):
    """Every event of an LCM EventLog as (time [s], channel, data); raises InputError if missing or unreadable."""
    import lcm as lcm_py

    if not Path(path).is_file():
        raise InputError(f"{path}: no such log file")
    try:
        return [(ev.timestamp * 1e-6, ev.channel, ev.data) for ev in lcm_py.EventLog(str(path), "r")]
    except Exception as e:
        raise InputError(f"{path}: not an LCM event log ({e})") from None


def _scene_from_frames(events) -> Scene:
    """Without a scenario: every tracked body as a 0.2 m disk (robots: names starting with r)."""
    names: dict[str, tuple] = {}
    for _, ch, data in events:
        if ch == lcm_io.POSE_CHANNEL:
            m = lcm_io.SafePoseFrame.decode(data)
            for b in m.bodies:
                names.setdefault(b.name, (b.x, b.y, b.theta))
    if not names:
        raise InputError("the log has no pose frames")
    xy = np.array([p[:2] for p in names.values()])
    X, Y = float(max(1.0, xy[:, 0].max() + 1.0)), float(max(1.0, xy[:, 1].max() + 1.0))
    robots = tuple(Robot(n, 0.18, p) for n, p in names.items() if n.startswith("r"))
    obstacles = tuple(Obstacle(n, "cylinder", p, radius=0.2) for n, p in names.items() if not n.startswith("r"))
    return Scene("replay", Workspace((X, Y)), Vehicle(0.5, (0.3, 0.3), (X - 0.3, Y - 0.3)), robots, obstacles)


def replay_log(path: str, scene: Scene | None = None, html: str | None = None, sample_s: float = 0.1) -> dict:
    """Replay a log's pose frames into a hardware station's estimator at their recorded times; a
    summary dict: frames, commands, zero_commands, duration_s, malformed, bodies, final_poses, and
    the timing figures estop_latency_s, max_command_gap_s, planning_wall_s (`lcm_io.loop_figures`).

    Without `scene`, bodies are guessed from the frames; `html` saves a Meshcat animation (every sample_s [s])."""
    events = sorted(read_log(path), key=lambda e: e[0])
    scene = scene or _scene_from_frames(events)
    lcm = DrakeLcm("memq://")
    st = make_hardware_station(scene, lcm)
    ctx = st.diagram.CreateDefaultContext()
    sim = Simulator(st.diagram, ctx)
    sim.Initialize()
    t0 = events[0][0] if events else 0.0
    samples, frames, commands, zero = [], 0, 0, 0
    next_sample = 0.0
    for t, ch, data in events:
        while next_sample <= t - t0:
            sim.AdvanceTo(next_sample)
            samples.append((next_sample, st.scene_at(ctx).poses()))
            next_sample += sample_s
        if ch == lcm_io.POSE_CHANNEL:
            frames += 1
            lcm.Publish(ch, data)
        elif ch == lcm_io.CMD_CHANNEL:
            commands += 1
            zero += lcm_io.zero_command(lcm_io.SafeCommand.decode(data))
    sim.AdvanceTo(max(next_sample, (events[-1][0] - t0) if events else 0.0) + 0.05)
    rep = {"frames": frames, "commands": commands, "zero_commands": zero,
           "duration_s": (events[-1][0] - t0) if events else 0.0,
           "malformed": st.estimator.counters(ctx)["malformed"],
           "bodies": [o.name for o in scene.obstacles] + [r.name for r in scene.robots],
           "final_poses": {k: list(map(float, v)) for k, v in st.scene_at(ctx).poses().items()}}
    rep.update(lcm_io.loop_figures(events))
    if html:
        save_animation_html(scene, samples, html)
    return rep
