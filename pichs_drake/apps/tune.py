"""`pichs tune`: the push controller's step response in EvalSim, as a controls engineer reads it.

One EvalSim rollout of `pichs evalsim` (the same gap, mode, robots, rules and controller set),
logged at every check of the push (every `chunk_s`, 50 ms): the obstacle's pose and velocity,
its reference (the start pose moved at the commanded twist from `reference_delay_s` on: a step
of the reference twist, a ramp of the reference pose), each robot's commanded and achieved
velocity, its contact force on the obstacle split along the face's normal and along the face
(against the friction cone mu_contact f_n, the controller's model cone cone_fraction mu_contact,
and max_force), and its slip along the face from the planned contact point.

The numbers, from that log (`step_metrics`; a test recomputes them from the JSON's trace):

* settling time [s]: from the step (the reference's start) to the first sample after which the
  position error stays within `band_m` until the push ends (0 if it never leaves the band;
  None if it is outside at the end);
* steady-state error [m, deg]: the mean position and heading error over the push's last
  `window_s` (the samples with t >= t_end - window_s, after the step);
* overshoot [%]: how far the obstacle's speed along the commanded direction (its turn rate for
  a pure rotation) peaks above the commanded value, in per cent of it (0 if it never does).

`tune` returns the report (a JSON-ready dict); `sweep` runs it for each value of one parameter;
`write_tune` / `write_sweep` write tune.json + tune.png, or sweep.json + sweep.png (the figures side
by side with a table of the numbers) + sweep.md (the table).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from pichs_drake.apps.controllers import ControllerSet
from pichs_drake.apps.evalsim import evalsim_candidate
from pichs_drake.evalsim.rules import contact_offset, reference_delay_s
from pichs_drake.files import atomic_write
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene

BAND_M = 0.02  # [m] default settling band of the position error
WINDOW_S = 1.0  # [s] default steady-state window: the push's last second
TUNE_NAMES = ("tune.json", "tune.png")
SWEEP_NAMES = ("sweep.json", "sweep.png", "sweep.md")
METRICS = ("settling_time_s", "overshoot_pct", "steady_state_error_m", "steady_state_heading_error_deg",
           "max_position_error_m", "max_heading_error_deg", "max_slip_m", "max_force_fraction", "max_cone_fraction")


class _Log:
    """The rollout's push sampled at every check (EvalSim.rollout's `on_check`)."""

    def __init__(self, scene: Scene, obstacle: str, contacts: dict):
        self.scene, self.obstacle, self.contacts = scene, obstacle, contacts
        self.rows: list[dict] = []

    def __call__(self, live) -> None:
        rig, ctx = live.rig, live.ctx
        st, ctrl, ref = rig.station, rig.controller, rig.reference
        poses = live.poses()
        x = np.array(poses[self.obstacle], float)
        pc = st.plant_context(ctx)
        r = ref.get_output_port(0).Eval(ref.GetMyContextFromRoot(ctx))
        cmd = ctrl.GetOutputPort("robot_cmd_W").Eval(ctrl.GetMyContextFromRoot(ctx)).reshape(-1, 3)
        vel = st.pose_outputs.get_output_port(2).Eval(st.pose_outputs.GetMyContextFromRoot(ctx)).reshape(-1, 3)
        names = [q.name for q in rig.scene.robots]
        forces = _contact_forces(st, ctx, self.obstacle, names)
        R = geo.rot2(x[2])
        robots = {}
        for name, (p_B, n_B) in self.contacts.items():
            i = names.index(name)
            n_W, t_W = R @ n_B, R @ np.array([-n_B[1], n_B[0]])
            F = forces[name]
            _, slip = contact_offset(x, poses[name], p_B, n_B, self.scene.robot(name).radius)
            robots[name] = {"command": cmd[i, :2].tolist(), "velocity": vel[i, :2].tolist(),
                            "force_normal_N": float(F @ n_W), "force_tangent_N": float(F @ t_W), "slip_m": slip}
        self.rows.append({"t": ctx.get_time(), "pose": x.tolist(),
                          "velocity": st.plant.GetVelocities(pc, st.obstacle_models[self.obstacle]).tolist(),
                          "reference": r.tolist(), "robots": robots})


def _contact_forces(st, ctx, obstacle: str, robots: list[str]) -> dict[str, np.ndarray]:
    """Each robot's contact force on `obstacle` now (world frame, x and y [N]), from the plant's
    point contacts between the robot's body and the obstacle's."""
    plant = st.plant
    res = st.diagram.GetOutputPort("contact_results").Eval(st.diagram.GetMyContextFromRoot(ctx))
    ob = set(plant.GetBodyIndices(st.obstacle_models[obstacle]))
    body_of = {b: n for n in robots for b in plant.GetBodyIndices(st.robot_models[n])}
    out = {n: np.zeros(2) for n in robots}
    for k in range(res.num_point_pair_contacts()):
        info = res.point_pair_contact_info(k)
        a, b = info.bodyA_index(), info.bodyB_index()
        f = np.asarray(info.contact_force())[:2]  # on B
        if b in ob and a in body_of:
            out[body_of[a]] += f
        elif a in ob and b in body_of:
            out[body_of[b]] -= f
    return out


def step_metrics(t_s, position_error_m, heading_error_deg, speed_along, commanded: float, t_step_s: float,
                 band_m: float = BAND_M, window_s: float = WINDOW_S) -> dict:
    """Settling time, steady-state errors and overshoot of a logged push (module docstring):
    `t_s` sample times [s], the errors at them, `speed_along` the obstacle's speed along the
    commanded direction (or turn rate) [m/s or rad/s], `commanded` its commanded value, `t_step_s`
    the reference's start [s]."""
    t, e, h, v = (np.asarray(a, float) for a in (t_s, position_error_m, heading_error_deg, speed_along))
    after = t >= t_step_s - 1e-9
    if not after.any():
        return {"settling_time_s": None, "overshoot_pct": 0.0, "steady_state_error_m": None,
                "steady_state_heading_error_deg": None}
    ta, ea = t[after], e[after]
    outside = np.nonzero(ea > band_m)[0]
    if not len(outside):
        settling = 0.0
    elif outside[-1] == len(ea) - 1:
        settling = None
    else:
        settling = float(ta[outside[-1] + 1] - t_step_s)
    last = after & (t >= t[-1] - window_s - 1e-9)
    over = float(max(0.0, v[after].max() - commanded) / abs(commanded) * 100.0) if commanded else 0.0
    return {"settling_time_s": settling, "overshoot_pct": over, "steady_state_error_m": float(e[last].mean()),
            "steady_state_heading_error_deg": float(h[last].mean())}


def tune(scene: Scene, obstacle: str, twist_W, controllers: ControllerSet | None = None, band_m: float = BAND_M,
         window_s: float = WINDOW_S) -> dict:
    """Run `pichs evalsim`'s rollout for (obstacle, twist_W) with `controllers` (default: the shipped
    set), logged; returns the report (a JSON-ready dict: see the module docstring and docs/control.md)."""
    cs = controllers or ControllerSet.load()
    twist = np.asarray(twist_W, float)
    logs: list[_Log] = []

    def on_check(live) -> None:
        if not logs:
            logs.append(_Log(scene, obstacle, live.contacts))
        logs[0](live)

    res = evalsim_candidate(scene, obstacle, twist, controllers=cs, on_check=on_check)
    t0 = reference_delay_s(cs.evalsim)
    rows = logs[0].rows if logs else []
    t = np.array([r["t"] for r in rows])
    P = np.array([r["pose"] for r in rows]).reshape(-1, 3)
    Ref = np.array([r["reference"] for r in rows]).reshape(-1, 6)
    V = np.array([r["velocity"] for r in rows]).reshape(-1, 3)
    pos_err = np.hypot(*(P[:, :2] - Ref[:, :2]).T) if len(rows) else np.zeros(0)
    head_err = np.degrees(np.abs([geo.wrap_angle(a) for a in P[:, 2] - Ref[:, 2]])) if len(rows) else np.zeros(0)
    along, commanded = _along(V, twist)
    m = step_metrics(t, pos_err, head_err, along, commanded, t0, band_m, window_s) if len(rows) else \
        step_metrics([0.0], [0.0], [0.0], [0.0], commanded, 1.0, band_m, window_s)
    robots = list(logs[0].contacts) if logs else []
    per = {n: {k: [r["robots"][n][k] for r in rows] for k in ("command", "velocity", "force_normal_N",
                                                           "force_tangent_N", "slip_m")} for n in robots}
    mu = scene.physics.mu_contact
    fmax = {n: scene.robot(n).max_force for n in robots}
    m.update({
        "max_position_error_m": float(pos_err.max(initial=0.0)), "max_heading_error_deg": float(head_err.max(initial=0.0)),
        "max_slip_m": max((float(np.abs(per[n]["slip_m"]).max(initial=0.0)) for n in robots), default=0.0),
        "max_force_fraction": max((float(np.hypot(per[n]["force_normal_N"], per[n]["force_tangent_N"]).max(initial=0.0))
                                   / fmax[n] for n in robots), default=0.0),
        "max_cone_fraction": max((_cone_fraction(per[n], mu) for n in robots), default=0.0)})
    return {"scene": scene.name, "obstacle": obstacle, "twist_world": twist.tolist(),
            "controllers": cs.provenance(), "evalsim": res.to_json(), "metrics": m,
            "settings": {"band_m": band_m, "window_s": window_s, "reference_start_s": t0,
                         "push_end_s": float(t[-1]) if len(t) else 0.0, "sample_s": cs.evalsim.chunk_s,
                         "along": "speed along the commanded direction [m/s]" if np.hypot(*twist[:2]) > 1e-9
                         else "turn rate [rad/s]", "commanded": commanded},
            "limits": {"mu_contact": mu, "cone_fraction": cs.mpc.cone_fraction, "max_force_N": fmax,
                       "slip_deadband_m": cs.mpc.slip_deadband_m},
            "trace": {"t_s": t.tolist(), "obstacle_pose": P.tolist(), "obstacle_velocity": V.tolist(),
                      "reference": Ref.tolist(), "position_error_m": pos_err.tolist(),
                      "heading_error_deg": head_err.tolist(), "speed_along": along.tolist(), "robots": per}}


def _along(V: np.ndarray, twist: np.ndarray) -> tuple[np.ndarray, float]:
    """The obstacle's speed along the commanded direction (its turn rate for a pure rotation),
    per sample, and the commanded value."""
    speed = float(np.hypot(*twist[:2]))
    if speed > 1e-9:
        return V[:, :2] @ (twist[:2] / speed) if len(V) else np.zeros(0), speed
    return V[:, 2] * math.copysign(1.0, twist[2]) if len(V) else np.zeros(0), abs(float(twist[2]))


def _cone_fraction(r: dict, mu: float) -> float:
    """The largest |f_t| / (mu f_n) of one robot while it pushes (f_n > 1 N): above 1, outside the
    friction cone (sliding)."""
    fn, ft = np.asarray(r["force_normal_N"]), np.asarray(r["force_tangent_N"])
    on = fn > 1.0
    return float((np.abs(ft[on]) / (mu * fn[on])).max()) if on.any() else 0.0


def sweep(scene: Scene, obstacle: str, twist_W, key: str, values: list, controllers: ControllerSet | None = None,
          band_m: float = BAND_M, window_s: float = WINDOW_S) -> list[dict]:
    """`tune` once for each value of the parameter `key` (qualified, or its key when unique); each
    report also has "value"."""
    cs = controllers or ControllerSet.load()
    out = []
    for v in values:
        rep = tune(scene, obstacle, twist_W, cs.with_values([(key, v)]), band_m, window_s)
        out.append({"key": key, "value": v, **rep})
    return out


def summary_line(rep: dict) -> str:
    """One line of a report's numbers."""
    m = rep["metrics"]

    def f(x, unit, k=1.0, d=2):
        return "-" if x is None else f"{k * x:.{d}f} {unit}"

    return (f"settling {f(m['settling_time_s'], 's')}, overshoot {f(m['overshoot_pct'], '%', d=1)}, steady-state "
            f"{f(m['steady_state_error_m'], 'cm', 100.0)} / {f(m['steady_state_heading_error_deg'], 'deg')}, max "
            f"{f(m['max_position_error_m'], 'cm', 100.0)}, slip {f(m['max_slip_m'], 'cm', 100.0)}, force "
            f"{f(m['max_force_fraction'], '% of max_force', 100.0, 0)}, cone {f(m['max_cone_fraction'], '', d=2)}")


def sweep_table(reports: list[dict]) -> str:
    """The numbers of a sweep as a markdown table, one row per value."""
    key = reports[0]["key"] if reports else "value"
    head = f"| {key} | success | time s | " + " | ".join(METRICS) + " |"
    rows = [head, "|" + "---|" * (len(METRICS) + 3)]
    for r in reports:
        cells = [_cell(r["metrics"][k]) for k in METRICS]
        rows.append(f"| {r['value']} | {r['evalsim']['success']} | {r['evalsim']['time_s']:.2f} | " + " | ".join(cells)
                    + " |")
    return "\n".join(rows) + "\n"


def _cell(x) -> str:
    """A number of the table: "-" for None, 0 for what is 0 to 1e-6 (a straight push's heading)."""
    return "-" if x is None else "0" if abs(x) < 1e-6 else f"{x:.4g}"


def write_tune(rep: dict, out: str | Path) -> list[Path]:
    """tune.json and tune.png in `out`; returns the files written."""
    from pichs_drake.viz.tune_plot import save_tune_png

    d = Path(out)
    return [atomic_write(d / "tune.json", json.dumps(rep, indent=1)), save_tune_png([rep], d / "tune.png")]


def write_sweep(reports: list[dict], out: str | Path) -> list[Path]:
    """sweep.json, sweep.png (side by side, with the table) and sweep.md in `out`; returns the files."""
    from pichs_drake.viz.tune_plot import save_tune_png

    d = Path(out)
    table = sweep_table(reports)
    cells = [[_cell(r["metrics"][k]) for r in reports] for k in METRICS]
    grid = (["success", "time_s"] + list(METRICS),
            [[str(r["evalsim"]["success"]) for r in reports], [f"{r['evalsim']['time_s']:.2f}" for r in reports]] + cells)
    return [atomic_write(d / "sweep.json", json.dumps(reports, indent=1)),
            save_tune_png(reports, d / "sweep.png", table=grid), atomic_write(d / "sweep.md", table)]
