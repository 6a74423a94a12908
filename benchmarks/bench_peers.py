"""Benchmark: the same pushes as bench_rollout.py in PyBullet and MuJoCo (../shared/tools/peer_rollout.py).

    python benchmarks/bench_peers.py --peer-python PEER_VENV/bin/python [--seeds 0-9] [--dense]
        [--peer-tool ../shared/tools/peer_rollout.py] [--json FILE]

For every candidate of bench_rollout.py (the same fixed set) the Drake rollout runs as the search
runs it (CPU time of the rollout thread, mimalloc if preloaded), and is recorded: its push phase's
simulated time T, its settling time, the obstacles its diagram simulated (the near set, grown by
any handover) and the robots' pre-contact poses (the ends of their transits). The peer tool then
pushes the same obstacle along the same twist for T, settles for the same time, from the same robot
poses, with only those obstacles (`--keep`, `--robot-start`, 10 ms steps, one rollout each, its
stepping loop timed). The peer venv needs pybullet, mujoco, numpy and pyyaml (the tool's README).

What differs, so the comparison is of cost, not of outcome: the peers' robots follow the twist with
a contact-keeping term (the tool's Presser, 20 Hz); Drake's run the push MPC (a QP every 50 ms),
the stop rules every check and the transit planning, all inside the timed rollout. Prints the
medians and the per-candidate ratios Drake / peer.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_rollout as br  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def num(v) -> str:
    """A number for the peer tool's command line, in fixed point (argparse takes "-1e-17" for an option)."""
    return f"{float(v):.9f}"


def record_drake():
    """Patch the rollout to record, per rollout, (push phase s, settle s, simulated obstacle names)."""
    from pichs_drake.evalsim import rollout as R

    rec: list[dict] = []
    push_phase, advance, enter = R.push_phase, R._Live.advance, R._Live._enter

    def pp(live, monitor, cfg, on_check=None):
        out = push_phase(live, monitor, cfg, on_check)
        rec[-1]["push_s"] = out[0]
        return out

    def adv(self, t, t_end, chunk_s, check=None):
        r = advance(self, t, t_end, chunk_s, check)
        if not self.pushing:
            rec[-1]["settle_s"] = r - t
        return r

    def ent(self, rig, snap=None, on_context=None):
        enter(self, rig, snap, on_context)
        rec[-1]["simulated"] = sorted(o.name for o in rig.scene.obstacles)

    R.push_phase, R._Live.advance, R._Live._enter = pp, adv, ent
    return rec


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--peer-python", required=True, help="the python of a venv with pybullet and mujoco")
    ap.add_argument("--peer-tool", default=str(ROOT.parent / "shared" / "tools" / "peer_rollout.py"))
    ap.add_argument("--seeds", default="0-9", help="nominal seeds, e.g. 0-9 or 0,3,5")
    ap.add_argument("--dense", action="store_true")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    from pichs_drake.scene.format import save_scene
    from pichs_drake.search.pichs import Pichs

    rec = record_drake()
    rows = []
    tmp = Path(tempfile.mkdtemp(prefix="bench_peers_"))
    for suite, scene, cands in br.candidates(br.parse_seeds(a.seeds), a.dense):
        planner = Pichs(scene)
        path = tmp / f"{scene.name}.yaml"
        save_scene(scene, path)
        if cands:
            rec.append({})
            br.roll(planner, scene, cands[0])  # warm-up
        for c in cands:
            rec.append({})
            t0 = time.thread_time()
            res = br.roll(planner, scene, c)
            cpu_ms = 1e3 * (time.thread_time() - t0)
            r = rec[-1]
            if not res.simulated or "push_s" not in r:
                continue
            name, it = c[0], c[2]
            starts = [arg for k, pts in res.transit.items() for arg in ("--robot-start", k, num(pts[-1][0]), num(pts[-1][1]))]
            cmd = [a.peer_python, a.peer_tool, str(path), "--obstacle", name, "--twist",
                   *(num(v) for v in it.twist_W), "--duration", num(r["push_s"]),
                   "--settle", num(r.get("settle_s", 0.0)), "--dt", "0.01", "--repeat", "1", "--json",
                   "--keep", *r["simulated"], *starts]
            out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
            peer = json.loads(out.strip().splitlines()[-1])["results"]
            rows.append({"suite": suite, "scene": scene.name, "obstacle": name, "intent": it.label,
                         "drake_cpu_ms": cpu_ms, "push_s": r["push_s"], "settle_s": r.get("settle_s", 0.0),
                         "simulated": len(r["simulated"]),
                         **{f"{k.split('@')[0]}_ms": v["loop_ms"] for k, v in peer.items()},
                         **{f"{k.split('@')[0]}_moved_m": v["distance_m"] for k, v in peer.items()}})
        print(f"{scene.name}: {sum(x['scene'] == scene.name for x in rows)} rollouts", file=sys.stderr, flush=True)
    print("| suite | rollouts | Drake rollout (CPU) ms | PyBullet ms | MuJoCo ms | Drake / PyBullet (median per push) "
          "| Drake / MuJoCo (median per push) |")
    print("|---|---|---|---|---|---|---|")
    for suite in dict.fromkeys(x["suite"] for x in rows):
        rs = [x for x in rows if x["suite"] == suite]
        med = lambda k: statistics.median(x[k] for x in rs)  # noqa: E731
        ratio = lambda k: statistics.median(x["drake_cpu_ms"] / x[k] for x in rs)  # noqa: E731
        print(f"| {suite} | {len(rs)} | {med('drake_cpu_ms'):.0f} | {med('pybullet_ms'):.0f} | {med('mujoco_ms'):.0f} "
              f"| {ratio('pybullet_ms'):.2f} | {ratio('mujoco_ms'):.2f} |")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
