"""`pichs replay`: a recorded run's LCM traffic fed back, at its recorded times, into the hardware
station's estimator; the estimated poses are sampled at 10 Hz into a Meshcat animation. The loop's
timing figures (e-stop latency, longest gap between commands, planning time) come from the log's
event times by the function `pichs hardware` uses on its own traffic (`lcm_io.loop_figures`).

A pause in the log longer than MAX_GAP_S (a paused recorder, a corrupt timestamp 10^13 us
ahead) is replayed as MAX_GAP_S: nothing happens on the bus meanwhile, and stepping the station
through it would take forever."""
from __future__ import annotations

import math

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from pichs_drake.errors import InputError
from pichs_drake.files import check_input
from pichs_drake.scene.format import MAX_ROOM_M
from pichs_drake.scene.model import Obstacle, Robot, Scene, Vehicle, Workspace
from pichs_drake.viz.pose_display import save_animation_html
from pichs_drake.world import lcm_io
from pichs_drake.world.lcm_station import HardwareConfig, make_hardware_station


def read_log(path: str):
    """Every event of an LCM EventLog as (time [s], channel, data); raises InputError if missing,
    not a regular file, larger than MAX_LOG_BYTES or unreadable."""
    import lcm as lcm_py

    check_input(path, "LCM event log", MAX_LOG_BYTES)
    try:
        return [(ev.timestamp * 1e-6, ev.channel, ev.data) for ev in lcm_py.EventLog(str(path), "r")]
    except Exception as e:
        raise InputError(f"{path}: not an LCM event log ({e})") from None


# Largest LCM log read [bytes] (an hour at 50 Hz pose frames and 20 Hz commands is about 50 MB).
MAX_LOG_BYTES = 1 << 30
# Longest pause between two events that is replayed as it was [s]; longer ones are shortened to it.
MAX_GAP_S = 5.0


def replay_times(times: list[float], max_gap_s: float = MAX_GAP_S) -> tuple[list[float], int]:
    """Replay times (from 0) of sorted event times [s], every pause longer than `max_gap_s`
    shortened to it; and how many pauses were shortened."""
    out, shortened, t_prev, r = [], 0, None, 0.0
    for t in times:
        if t_prev is not None:
            gap = t - t_prev
            if gap > max_gap_s:
                gap, shortened = max_gap_s, shortened + 1
            r += gap
        out.append(r)
        t_prev = t
    return out, shortened


def _scene_from_frames(events) -> Scene:
    """Without a scenario: every tracked body as a 0.2 m disk (robots: names starting with r), at
    its first pose inside the largest room of the format."""
    names: dict[str, tuple] = {}
    for _, ch, data in events:
        if ch == lcm_io.POSE_CHANNEL:
            m = lcm_io.SafePoseFrame.decode(data)
            for b in m.bodies:  # a pose out of any room (NaN, 1e300) would make a room no tool can draw
                if all(math.isfinite(v) for v in (b.x, b.y, b.theta)) and 0.0 <= min(b.x, b.y) \
                        and max(b.x, b.y) <= MAX_ROOM_M - 1.0:
                    names.setdefault(b.name, (b.x, b.y, b.theta))
    if not names:
        raise InputError("the log has no pose frames")
    xy = np.array([p[:2] for p in names.values()])
    X, Y = float(max(1.0, xy[:, 0].max() + 1.0)), float(max(1.0, xy[:, 1].max() + 1.0))
    robots = tuple(Robot(n, 0.18, p) for n, p in names.items() if n.startswith("r"))
    obstacles = tuple(Obstacle(n, "cylinder", p, radius=0.2) for n, p in names.items() if not n.startswith("r"))
    return Scene("replay", Workspace((X, Y)), Vehicle(0.5, (0.3, 0.3), (X - 0.3, Y - 0.3)), robots, obstacles)


def replay_log(path: str, scene: Scene | None = None, html: str | None = None, sample_s: float = 0.1,
               hardware: HardwareConfig | None = None) -> dict:
    """Replay a log's pose frames into a hardware station's estimator at their recorded times; a
    summary dict: frames, commands, zero_commands, duration_s, malformed, bodies, final_poses, and
    the timing figures estop_latency_s, max_command_gap_s, planning_wall_s (`lcm_io.loop_figures`).

    Without `scene`, bodies are guessed from the frames; `html` saves a Meshcat animation (every
    sample_s [s]); `hardware`: the estimator's limits (a controller set's hardware section)."""
    events = sorted(read_log(path), key=lambda e: e[0])
    scene = scene or _scene_from_frames(events)
    lcm = DrakeLcm("memq://")
    st = make_hardware_station(scene, lcm, hardware)
    ctx = st.diagram.CreateDefaultContext()
    sim = Simulator(st.diagram, ctx)
    sim.Initialize()
    times, shortened = replay_times([e[0] for e in events])
    samples, frames, commands, zero = [], 0, 0, 0
    next_sample = 0.0
    for t, (_, ch, data) in zip(times, events):
        while next_sample <= t:
            sim.AdvanceTo(next_sample)
            samples.append((next_sample, st.scene_at(ctx).poses()))
            next_sample += sample_s
        if ch == lcm_io.POSE_CHANNEL:
            frames += 1
            lcm.Publish(ch, data)
        elif ch == lcm_io.CMD_CHANNEL:
            commands += 1
            zero += lcm_io.zero_command(lcm_io.SafeCommand.decode(data))
    sim.AdvanceTo(max(next_sample, times[-1] if times else 0.0) + 0.05)
    rep = {"frames": frames, "commands": commands, "zero_commands": zero,
           "duration_s": (events[-1][0] - events[0][0]) if events else 0.0, "gaps_shortened": shortened,
           "malformed": st.estimator.counters(ctx)["malformed"],
           "bodies": [o.name for o in scene.obstacles] + [r.name for r in scene.robots],
           "final_poses": {k: list(map(float, v)) for k, v in st.scene_at(ctx).poses().items()}}
    rep.update(lcm_io.loop_figures(events))
    if html:
        save_animation_html(scene, samples, html)
    return rep
