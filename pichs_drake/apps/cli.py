"""The `pichs` command. Each subcommand parses its arguments and calls one library function.

Exit status: 0 success; 2 bad input (scenario file, arguments, an output that cannot be written)
with one line on stderr; 3 a valid request the method cannot satisfy (its reason on stderr too);
1 an internal error (one line; PICHS_DEBUG=1 shows the traceback).

Before its work, every command checks its options (`apps.options`: finite numbers in range, the
same rule everywhere) and its outputs (`files.check_outputs`: writable, not a directory or device,
not one of its inputs); every file is written atomically. Library warnings and log records go to
a debug log (`console.route_library_output`), not to stderr.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from pichs_drake.apps import bench
from pichs_drake.apps.bench_report import save_plots, table_md
from pichs_drake.apps.cli_inspect import cmd_evalsim, cmd_modes, cmd_tune, cmd_wccg
from pichs_drake.apps.console import (
    internal_error,
    one_line,
    route_library_output,
)
from pichs_drake.apps.controller_args import controllers
from pichs_drake.apps.generate import generate
from pichs_drake.apps.import_map import MapOptions, import_map
from pichs_drake.apps.import_svg import SvgOptions, import_svg
from pichs_drake.apps.options import (
    DROP,
    LATENCY_S,
    MAX_SEED,
    MAX_TIME_S,
    MAX_TWIST,
    NOISE_M,
    blackout,
    lcm_url,
    number,
)
from pichs_drake.apps.teams_report import save_team_plot, team_sizes, teams_md
from pichs_drake.config import SCENARIOS_DIR
from pichs_drake.errors import (
    InputError,
    PichsError,
)
from pichs_drake.files import atomic_write, check_outputs
from pichs_drake.scene.format import MAX_SIZE_M, load_scene, save_scene

DEFAULT_SCENE = "models/scenarios/nominal.yaml"
# What `plan --figures DIR` and `demo --out DIR` write into their folders.
FIGURE_NAMES = ("ranked_gaps.png", "snapshots.png")
DEMO_NAMES = ("demo.html", "summary.json", "demo.png") + FIGURE_NAMES
MAP_COORD_M = 10_000.0  # [m] largest |coordinate| of a map-frame point given on the command line
# Option types shared by several commands (apps.options: one rule, one message, exit 2).
SEED = number(0, MAX_SEED, integer=True)
TIME_LIMIT = number(0.0, MAX_TIME_S, lo_open=True)


class _Parser(argparse.ArgumentParser):
    """argparse that raises InputError (one line, exit 2) instead of printing usage and exiting."""

    def error(self, message: str):  # type: ignore[override]
        """Raise InputError with argparse's message instead of printing usage and exiting."""
        raise InputError(f"{self.prog}: {message} (see {self.prog} --help)")


def _default_scene() -> str:

    local = Path(DEFAULT_SCENE)
    return str(local if local.is_file() else SCENARIOS_DIR / "nominal.yaml")


def cmd_validate(args) -> int:
    """`pichs validate`: load every file (a bad one raises ScenarioError) and print a one-line summary each."""

    for f in args.files:
        s = load_scene(f)
        n_mov = sum(o.movable for o in s.obstacles)
        print(f"{f}: ok ({s.name}: {len(s.obstacles)} obstacles, {n_mov} movable, {len(s.robots)} robots, "
              f"W = {s.vehicle.width:g} m)")
    return 0


def cmd_show(args) -> int:
    """`pichs show`: draw a scenario file top-down to a PNG."""
    from pichs_drake.viz.scene_plot import save_scene_png

    check_outputs(inputs=[args.file], pictures=[args.output])
    scene = load_scene(args.file)
    out = save_scene_png(scene, args.output)
    print(f"wrote {out}")
    return 0


def cmd_generate(args) -> int:
    """`pichs generate`: write a seeded random scene of a benchmark suite to a scenario file."""

    check_outputs(files=[args.output])
    scene = generate(args.suite, args.seed, args.obstacles)
    save_scene(scene, args.output)
    print(f"wrote {args.output} ({scene.name}: {len(scene.obstacles)} obstacles, W = {scene.vehicle.width:g} m)")
    return 0


def _scene_line(out, scene) -> str:
    n_mov = sum(o.movable for o in scene.obstacles)
    return (f"wrote {out} ({scene.name}: {len(scene.obstacles)} obstacles, {n_mov} movable, {len(scene.robots)} "
            f"robots, W = {scene.vehicle.width:g} m)")


def cmd_import(args) -> int:
    """`pichs import` without its source: bad input."""
    raise InputError("pichs import: a source is required: svg or map (see pichs import --help)")


def cmd_import_svg(args) -> int:
    """`pichs import svg`: a floor plan drawn as SVG to a scenario file (validated before it is written)."""
    check_outputs(inputs=[args.file], files=[args.output])
    scene = import_svg(args.file, SvgOptions(scale_m=args.scale, name=args.name, width_m=args.width))
    save_scene(scene, args.output)
    print(_scene_line(args.output, scene))
    return 0


def cmd_import_map(args) -> int:
    """`pichs import map`: a ROS map_server occupancy grid (and its extras) to a scenario file."""
    check_outputs(inputs=[args.file, args.extras], files=[args.output])
    opt = MapOptions(extras=args.extras, name=args.name, width_m=args.width,
                     start=tuple(args.start) if args.start else None, goal=tuple(args.goal) if args.goal else None,
                     robots=[tuple(r) for r in args.robot or []], robot_radius_m=args.robot_radius)
    scene = import_map(args.file, opt)
    save_scene(scene, args.output)
    print(_scene_line(args.output, scene))
    return 0


class _Progress:
    """A one-line progress display on stderr (only on a terminal): phase, expansions, sim calls,
    task (from `pichs plan`'s reports, or `pichs hardware`'s status messages)."""

    def __init__(self, quiet: bool):
        self.on = not quiet and sys.stderr.isatty()

    def __call__(self, d: dict) -> None:
        if self.on:
            print(f"\r{progress_line(d):<78}", end="", file=sys.stderr, flush=True)

    def close(self) -> None:
        """End the progress line (a newline on stderr) if the display was on."""
        if self.on:
            print(file=sys.stderr)


def progress_line(d: dict) -> str:
    """The progress line for one report: planning or replanning (expansions, simulations, seconds),
    executing push k [of n], or the phase (and reason) otherwise."""
    phase = d.get("phase")
    if phase in ("planning", "replanning"):
        return f"{phase}: {d.get('expansions', 0)} expansions, {d.get('sim_calls', 0)} simulations, " \
               f"{d.get('elapsed_s', d.get('planning_wall_s', 0.0)):.1f} s"
    if phase in (None, "executing"):
        of = f" of {d['tasks']}" if d.get("tasks") else ""
        return f"executing: push {d.get('task', '-')}{of} ({d.get('obstacle', '')}), {d.get('replans', 0)} replans"
    return f"{phase}: {d['reason']}" if d.get("reason") else str(phase)


def _summary(scene, rep: dict) -> str:
    s = (f"{scene.name}: {rep['status']} - {rep['pushes']} push(es), {rep['sim_calls']} simulations, "
         f"{rep['expansions']} expansions, {rep['replans']} replans; planning {rep['planning_time_s']:.2f} s, "
         f"execution {rep['execution_time_s']:.1f} s simulated")
    if rep.get("execution_time_s"):
        s += f"; vehicle {'reached its goal' if rep['vehicle_reached_goal'] else 'did not reach its goal'}"
        if rep.get("vehicle_touched"):
            s += f" (touched {rep.get('vehicle_touched_body') or 'an obstacle'})"
    return s


def _write_report(scene, rep: dict, json_path: str | None, written=()) -> int:
    """Write the report's JSON (if asked), name the files written, and give the exit status:
    0 for success or already_clear, 3 otherwise (with the status and reason on stderr too)."""
    if json_path:
        print(f"wrote {atomic_write(json_path, json.dumps(rep, indent=1))}")
    for f in written:
        print(f"wrote {f}")
    return _status_exit(scene, rep)


def _status_exit(scene, rep: dict) -> int:
    """0 for an OK status; 3 otherwise, with one line `error: SCENE: STATUS: REASON` on stderr."""
    if rep["status"] in ("success", "already_clear"):
        return 0
    reason = rep.get("execution_reason") or rep.get("reason") or "no reason given"
    print(one_line(f"error: {scene.name}: {rep['status']}: {reason}"), file=sys.stderr)
    return 3


def _run_with_progress(scene, opt, quiet: bool):
    """run_plan with the progress line (closed however it ends); (report, files written)."""
    from pichs_drake.apps.plan import run_plan

    prog = _Progress(quiet)
    written: list = []
    try:
        rep = run_plan(scene, opt, progress=prog, written=written)
    finally:
        prog.close()
    return rep, written


def cmd_plan(args) -> int:
    """`pichs plan`: plan (and by default execute) on a scene; exit 0 on an OK status, 3 otherwise."""
    from pichs_drake.apps.plan import RunOptions
    from pichs_drake.search.baselines import PLANNERS

    if args.method not in PLANNERS:
        raise InputError(f"unknown method {args.method!r} (choose from {', '.join(PLANNERS)})")
    check_outputs(inputs=[args.scene], files=[args.json, args.html],
                  folders=[(args.figures, FIGURE_NAMES)])
    scene = load_scene(args.scene)
    opt = RunOptions(method=args.method, presearch=False if args.no_presearch else None,
                     mode_table=False if args.no_mode_table else None, time_limit_s=args.time_limit, seed=args.seed,
                     execute=not args.no_execute, mismatch=args.mismatch, oracle=args.oracle, html=args.html,
                     figures=args.figures, controllers=controllers(args))
    rep, written = _run_with_progress(scene, opt, args.quiet)
    print(_summary(scene, rep))
    return _write_report(scene, rep, args.json, written)


def cmd_bench(args) -> int:
    """`pichs bench`: run methods on a suite's scenes; write results.csv, table.md and plots to --out."""
    from tqdm import tqdm

    methods = bench.parse_methods(args.methods)
    n = args.scenes if args.scenes is not None else bench.DEFAULT_SCENES.get(args.suite, 10)
    cs = controllers(args)
    time_limit = args.time_limit if args.time_limit is not None else cs.search.time_limit_s
    jobs = bench.jobs_for(args.suite, n, args.seed, methods, time_limit, cs)
    check_outputs(folders=[(args.out, bench.OUTPUT_NAMES)])
    ex = None if args.workers == 1 and args.executor == "process" else \
        bench.make_executor(args.executor, args.workers, args.scheduler)
    out = Path(args.out)
    journal = out / "journal.jsonl"
    if not args.resume and journal.exists():
        journal.unlink()
    done = len(bench.read_journal(journal).keys() & {j.key() for j in jobs})
    with tqdm(total=len(jobs), initial=done, desc=f"bench {args.suite}", unit="run", disable=args.quiet) as bar:
        def progress(row: dict) -> None:
            bar.set_postfix_str(f"{row['scene']} {row['method']}: {row['status']}")
            bar.update(1)

        try:
            rows = bench.run_jobs(jobs, ex, progress, journal)
        finally:
            if ex is not None:
                bench.close_executor(ex)
    bench.write_csv(rows, out / "results.csv")
    text = table_md(rows, f"{args.suite}: {n} scenes from seed {args.seed}, time limit {time_limit:g} s",
                    with_paper=args.suite == "nominal")
    atomic_write(out / "table.md", text)
    pngs = save_plots(rows, out, with_paper=args.suite == "nominal")
    if len(team_sizes(rows)) > 1:  # the robots suite: the same rooms with teams of several sizes
        text += "\n" + teams_md(rows)
        atomic_write(out / "table.md", text)
        pngs.append(save_team_plot(rows, out / "clearing_vs_team.png"))
    print(text)
    print(f"wrote {out / 'results.csv'}, {out / 'table.md'}, " + ", ".join(str(p) for p in pngs))
    return 0


def _faults(args):
    from pichs_drake.apps.standin import Faults

    return Faults(noise_m=args.noise, latency_s=args.latency, drop=args.drop, blackouts=list(args.blackout or []),
                  estops=list(args.estop_at or []), mismatch=args.mismatch, seed=args.seed).check()


def cmd_hardware(args) -> int:
    """`pichs hardware`: plan and execute over LCM (optionally with the stand-in); 0 if cleared, 3
    otherwise (estopped included)."""
    from pichs_drake.apps.hardware import run_hardware

    check_outputs(inputs=[args.scene], files=[args.json, args.log, args.html])
    scene = load_scene(args.scene)
    faults = _faults(args) if args.standin else None
    prog = _Progress(args.quiet)
    try:
        rep = run_hardware(scene, args.lcm_url, faults, log=args.log, time_limit_s=args.time_limit,
                           progress=prog, html=args.html, controllers=controllers(args))
    finally:
        prog.close()
    print(f"{scene.name}: {rep['status']} - {rep['pushes']} push(es), {rep['replans']} replans, "
          f"{rep['sim_calls']} simulations; planning {rep['planning_time_s']:.2f} s, execution "
          f"{rep['execution_time_s']:.1f} s; {rep['malformed_messages']} malformed messages ignored")
    print(timing_line(rep))
    written = [f for f in (args.log, args.html) if f and Path(f).is_file()]
    return _write_report(scene, rep, args.json, written)


def timing_line(rep: dict) -> str:
    """The loop's timing figures of a hardware report or a replayed log, and the e-stop if any."""
    def s(x):
        return "-" if x is None else f"{x:.3f} s"

    line = f"loop: longest gap between commands {s(rep.get('max_command_gap_s'))}, planning {s(rep.get('planning_wall_s'))}"
    if rep.get("estop_latency_s") is not None:
        line += f"; e-stop to zero commands {s(rep['estop_latency_s'])}"
    if rep.get("estop_at_s") is not None:
        line += f"; e-stop at {rep['estop_at_s']:.2f} s during {rep['estop_phase']} ({rep['estop_reason']})"
    return line


def cmd_sim_hardware(args) -> int:
    """`pichs sim-hardware`: run the simulated robots and motion capture on LCM in real time.

    Runs for --duration simulated seconds, or until Ctrl-C when it is 0."""
    from pydrake.lcm import DrakeLcm
    from pydrake.systems.analysis import Simulator

    from pichs_drake.apps.standin import standin_diagram

    scene = load_scene(args.scene)
    lcm = DrakeLcm(args.lcm_url)
    diagram, st = standin_diagram(scene, lcm, _faults(args), controllers(args).execution.time_step_s)
    ctx = diagram.CreateDefaultContext()
    st.set_poses(ctx, scene.poses())
    sim = Simulator(diagram, ctx)
    sim.set_target_realtime_rate(1.0)
    sim.Initialize()
    print(f"stand-in for {scene.name} on {args.lcm_url}: poses on PICHS_POSE, commands from PICHS_CMD"
          + (f" for {args.duration:g} s" if args.duration else " (Ctrl-C to stop)"), flush=True)
    try:
        sim.AdvanceTo(args.duration if args.duration else 1e9)
    except KeyboardInterrupt:
        pass
    return 0


def cmd_replay(args) -> int:
    """`pichs replay`: feed a recorded LCM log into the estimator, print a summary, optionally save Meshcat HTML."""
    from pichs_drake.apps.replay import MAX_GAP_S, replay_log

    check_outputs(inputs=[args.log, args.scene], files=[args.html, args.json])
    scene = load_scene(args.scene) if args.scene else None
    rep = replay_log(args.log, scene, html=args.html, hardware=controllers(args).hardware)
    print(f"{args.log}: {rep['frames']} pose frames over {rep['duration_s']:.1f} s, {rep['commands']} commands "
          f"({rep['zero_commands']} zero), {rep['malformed']} malformed; bodies: {', '.join(rep['bodies'])}"
          + (f"; {rep['gaps_shortened']} pauses longer than {MAX_GAP_S:g} s shortened" if rep["gaps_shortened"]
             else ""))
    print(timing_line(rep))
    if args.json:
        print(f"wrote {atomic_write(args.json, json.dumps(rep, indent=1))}")
    if args.html:
        print(f"wrote {args.html}")
    return 0


def cmd_demo(args) -> int:
    """`pichs demo`: plan, execute and drive the vehicle on a scene, writing recording, figures, summary to --out."""
    from pichs_drake.apps.plan import RunOptions

    scene_file = args.scene or _default_scene()
    check_outputs(inputs=[scene_file], folders=[(args.out, DEMO_NAMES)])
    scene = load_scene(scene_file)
    out = Path(args.out)
    opt = RunOptions(html=None if args.no_html else str(out / "demo.html"), figures=str(out),
                     controllers=controllers(args))
    rep, written = _run_with_progress(scene, opt, args.quiet)
    if out / "snapshots.png" in written:
        written.append(atomic_write(out / "demo.png", (out / "snapshots.png").read_bytes()))
    written.append(atomic_write(out / "summary.json", json.dumps(rep, indent=1)))
    print(_summary(scene, rep))
    for f in sorted(written):
        print(f"wrote {f}")
    return _status_exit(scene, rep)


def _push_parser(add, name: str, help_text: str):
    """A subcommand (made by `add(name, help=...)`) taking SCENE --obstacle NAME --twist VX VY W [--json]."""
    q = add(name, help=help_text)
    q.add_argument("scene", metavar="SCENE")
    q.add_argument("--obstacle", required=True, metavar="NAME")
    q.add_argument("--twist", required=True, nargs=3, type=number(-MAX_TWIST, MAX_TWIST), metavar=("VX", "VY", "W"),
                   help="intended twist of the obstacle, world frame [m/s, m/s, rad/s]")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    return q


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of `pichs` and all its subcommands (errors raise InputError)."""
    p = _Parser(prog="pichs", description="Physics-informed corridor search for collaborative path clearing.")
    common = _Parser(add_help=False)  # what every command takes
    common.add_argument("--controllers", default=None, metavar="DIR",
                        help="the controller set: a directory of modes.yaml, transit.yaml, push_mpc.yaml, search.yaml, "
                             "execution.yaml (default: the shipped controllers/)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    def add(name: str, **kw):
        return sub.add_parser(name, parents=[common], **kw)

    v = add("validate", help="check scenario files (exit 0 if valid, 2 with one line if not)")
    v.add_argument("files", nargs="+", metavar="FILE")
    v.set_defaults(func=cmd_validate)

    s = add("show", help="draw a scene top-down to a PNG")
    s.add_argument("file", metavar="FILE")
    s.add_argument("-o", "--output", default="scene.png", help="PNG file (default scene.png)")
    s.set_defaults(func=cmd_show)

    g = add("generate", help="write a seeded random scene of a benchmark suite")
    g.add_argument("--suite", required=True, help="nominal | dense30 | density8x8 | hardware")
    g.add_argument("--seed", type=SEED, required=True, help=f"0 to {MAX_SEED}")
    g.add_argument("--obstacles", type=number(1, 1000, integer=True), default=None,
                   help="number of obstacles (default: the suite's; each suite has its range)")
    g.add_argument("-o", "--output", required=True, metavar="FILE")
    g.set_defaults(func=cmd_generate)

    d = add("demo", help="the whole pipeline on the nominal scene: plan, execute in Drake, drive the "
                                    "vehicle; writes the recording, figures and summary to out/")
    d.add_argument("scene", nargs="?", default=None, help=f"scenario file (default {DEFAULT_SCENE})")
    d.add_argument("--out", default="out", help="output directory (default out/)")
    d.add_argument("--no-html", action="store_true", help="skip the Meshcat recording")
    d.add_argument("--quiet", action="store_true", help="no progress display")
    d.set_defaults(func=cmd_demo)

    pl = add("plan", help="plan with PICHS, execute the plan in the Drake world and drive the vehicle")
    pl.add_argument("scene", metavar="SCENE")
    pl.add_argument("--method", default="pichs", help="planner (default pichs)")
    pl.add_argument("--no-presearch", action="store_true", help="ablation: rank gaps without C_pre")
    pl.add_argument("--no-mode-table", action="store_true", help="ablation: solve every mode afresh")
    pl.add_argument("--time-limit", type=TIME_LIMIT, default=None, metavar="S",
                    help="planning budget [s] (default: search.yaml's time_limit_s, 100)")
    pl.add_argument("--seed", type=SEED, default=None, metavar="N",
                    help="seed of the world's perturbation (default: execution.yaml's seed, 0)")
    pl.add_argument("--no-execute", action="store_true", help="plan only")
    pl.add_argument("--mismatch", type=number(0.0, 1.0, hi_open=True), default=None, metavar="F",
                    help="perturb mass, floor friction and force limit by +-F in the world "
                         "(default: execution.yaml's mismatch, 0)")
    pl.add_argument("--oracle", action="store_true",
                    help="plan with the perturbed world's physics (a planner that knew the world: the best "
                         "any method could do under --mismatch)")
    pl.add_argument("--json", default=None, metavar="FILE", help="write the report as JSON")
    pl.add_argument("--html", default=None, metavar="FILE", help="save the execution as a Meshcat recording")
    pl.add_argument("--figures", default=None, metavar="DIR", help="write ranked-gap and snapshot figures")
    pl.add_argument("--quiet", action="store_true", help="no progress display")
    pl.set_defaults(func=cmd_plan)

    def fault_options(q):
        q.add_argument("--noise", type=number(*NOISE_M), default=0.0, metavar="SIGMA", help="pose noise [m] (default 0)")
        q.add_argument("--latency", type=number(*LATENCY_S), default=0.0, metavar="S", help="motion-capture latency [s]")
        q.add_argument("--drop", type=number(*DROP, hi_open=True), default=0.0, metavar="P",
                       help="probability of a lost pose frame")
        q.add_argument("--blackout", action="append", type=blackout, metavar="T:D",
                       help="no pose frames from T for D seconds")
        q.add_argument("--estop-at", action="append", type=number(0.0, MAX_TIME_S), metavar="T",
                       help="publish an e-stop (stop = true) T seconds after the start (repeatable)")
        q.add_argument("--mismatch", type=number(0.0, 1.0, hi_open=True), default=0.0, metavar="F",
                       help="the simulated robots' world: masses, floor friction and force limit times 1 +- F")
        q.add_argument("--seed", type=SEED, default=0, metavar="N",
                       help="seed of the faults' draws: drops, noise, the signs of --mismatch (default 0)")

    hw = add("hardware", help="closed loop over LCM: poses in (PICHS_POSE), commands out (PICHS_CMD)")
    hw.add_argument("scene", metavar="SCENE")
    hw.add_argument("--lcm-url", required=True, type=lcm_url, metavar="URL",
                    help="memq:// (one process) or udpm://239.255.76.67:7667?ttl=0")
    hw.add_argument("--json", default=None, metavar="FILE", help="write the report (the fields of pichs plan)")
    hw.add_argument("--log", default=None, metavar="FILE", help="record the LCM traffic (EventLog)")
    hw.add_argument("--standin", action="store_true", help="simulate the robots and motion capture on the same bus")
    hw.add_argument("--html", default=None, metavar="FILE",
                    help="show the estimated poses in Meshcat (URL printed) and save them as a recording")
    hw.add_argument("--time-limit", type=TIME_LIMIT, default=None, metavar="S",
                    help="planning limit [s] (default: search.yaml's time_limit_s)")
    hw.add_argument("--quiet", action="store_true")
    fault_options(hw)
    hw.set_defaults(func=cmd_hardware)

    sh = add("sim-hardware", help="a Drake-simulated stand-in for the robots and the motion capture over LCM")
    sh.add_argument("scene", metavar="SCENE")
    sh.add_argument("--lcm-url", required=True, type=lcm_url, metavar="URL")
    sh.add_argument("--duration", type=number(0.0, MAX_TIME_S), default=0.0, metavar="S",
                    help="stop after S simulated seconds (0: until Ctrl-C)")
    fault_options(sh)
    sh.set_defaults(func=cmd_sim_hardware)

    rp = add("replay", help="replay a recorded LCM log into the estimator (and Meshcat)")
    rp.add_argument("log", metavar="LOG")
    rp.add_argument("--scene", default=None, help="the run's scenario (for the bodies' shapes in the recording)")
    rp.add_argument("--html", default=None, metavar="FILE", help="save the replay as a Meshcat recording")
    rp.add_argument("--json", default=None, metavar="FILE",
                    help="write the summary (frames, commands, estop_latency_s, max_command_gap_s, planning_wall_s)")
    rp.set_defaults(func=cmd_replay)

    bn = add("bench", help="run methods on a benchmark suite: results.csv, table.md (Table I), plots")
    bn.add_argument("--suite", default="nominal", help="nominal | dense30 | density8x8 | robots | mismatch | hardware")
    bn.add_argument("--scenes", type=number(1, 10_000, integer=True), default=None, metavar="N",
                    help="scenes per variant (default: per suite)")
    bn.add_argument("--seed", type=SEED, default=0, metavar="S", help="first seed (default 0)")
    bn.add_argument("--methods", default="pichs", help="all or a comma list (default pichs)")
    bn.add_argument("--workers", type=number(1, 256, integer=True), default=1, metavar="K",
                    help="parallel jobs (default 1)")
    bn.add_argument("--time-limit", type=TIME_LIMIT, default=None, metavar="S",
                    help="planning limit per run [s] (default: search.yaml's time_limit_s)")
    bn.add_argument("--out", default="out/bench", metavar="DIR", help="output directory (default out/bench)")
    bn.add_argument("--executor", default="process", help="process (default) or dask")
    bn.add_argument("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler address")
    bn.add_argument("--quiet", action="store_true", help="no progress bar")
    bn.add_argument("--resume", action="store_true",
                    help="keep the runs already in OUT/journal.jsonl (an interrupted sweep) and run the rest")
    bn.set_defaults(func=cmd_bench)

    im = sub.add_parser("import", help="a floor plan (SVG) or an occupancy map (ROS map_server) as a scenario file")
    im_sub = im.add_subparsers(dest="source", metavar="SOURCE", parser_class=_Parser)
    im.set_defaults(func=cmd_import)
    isv = im_sub.add_parser("svg", parents=[common], help="an SVG floor plan (conventions: docs/import.md)")
    isv.add_argument("file", metavar="FILE.svg")
    isv.add_argument("-o", "--output", required=True, metavar="FILE", help="the scenario file to write")
    isv.add_argument("--scale", type=number(0.0, 1000.0, lo_open=True), default=0.001, metavar="M",
                     help="metres per SVG user unit (default 0.001: the drawing is in millimetres)")
    isv.add_argument("--width", type=number(0.0, MAX_SIZE_M, lo_open=True), default=None, metavar="W",
                     help="the vehicle's width [m] (default: the start circle's diameter)")
    isv.add_argument("--name", default=None, help="the scene's name (default: the file's stem)")
    isv.set_defaults(func=cmd_import_svg)
    ima = im_sub.add_parser("map", parents=[common], help="a ROS map_server map (YAML + PGM/PNG image)")
    ima.add_argument("file", metavar="MAP.yaml")
    ima.add_argument("-o", "--output", required=True, metavar="FILE", help="the scenario file to write")
    ima.add_argument("--extras", default=None, metavar="FILE",
                     help="YAML with the vehicle, robots, movable obstacles (map frame), physics, name")
    coord = number(-MAP_COORD_M, MAP_COORD_M)
    ima.add_argument("--width", type=number(0.0, MAX_SIZE_M, lo_open=True), default=None, metavar="W",
                     help="the vehicle's width [m]")
    ima.add_argument("--start", type=coord, nargs=2, default=None, metavar=("X", "Y"), help="vehicle start (map frame)")
    ima.add_argument("--goal", type=coord, nargs=2, default=None, metavar=("X", "Y"), help="vehicle goal (map frame)")
    ima.add_argument("--robot", type=coord, nargs=2, action="append", metavar=("X", "Y"),
                     help="a robot at X Y (map frame; repeatable)")
    ima.add_argument("--robot-radius", type=number(0.01, MAX_SIZE_M), default=0.18, metavar="R",
                     help="radius [m] of the --robot robots (default 0.18)")
    ima.add_argument("--name", default=None, help="the scene's name (default: the map file's stem)")
    ima.set_defaults(func=cmd_import_map)

    w = add("wccg", help="W-clearance connectivity: corridor or frontier gaps")
    w.add_argument("scene", metavar="SCENE")
    w.add_argument("--width", type=number(0.0, MAX_SIZE_M, lo_open=True), default=None,
                   help="W [m] (default: the scene's vehicle width)")
    w.add_argument("--json", action="store_true", help="print one JSON object")
    w.add_argument("--robots", action="store_true", help="with --json: also say which robots reach each side")
    w.add_argument("--png", default=None, metavar="FILE", help="draw the overlay (paper Fig. 3 style)")
    w.set_defaults(func=cmd_wccg)
    m = _push_parser(add, "modes", "the best pushing mode for an obstacle and a twist")
    m.add_argument("--png", default=None, metavar="FILE", help="draw the mode")
    m.set_defaults(func=cmd_modes)
    e = _push_parser(add, "evalsim", "simulate one candidate push in Drake: does it open the gap?")
    e.add_argument("--html", default=None, metavar="FILE", help="save the rollout as a Meshcat recording")
    e.set_defaults(func=cmd_evalsim)
    tn = _push_parser(add, "tune", "the push controller's step response in EvalSim: tracking, velocities, "
                                   "forces, slip; settling time, overshoot, steady-state error")
    tn.add_argument("--set", action="append", default=None, metavar="KEY=VALUE",
                    help="change a parameter of the set for this run (repeatable; e.g. q_position=50)")
    tn.add_argument("--sweep", default=None, metavar="KEY=V1,V2,...", help="one run per value of a parameter")
    tn.add_argument("--band", type=number(0.0, 10.0, lo_open=True), default=0.02, metavar="M",
                    help="settling band of the position error [m] (default 0.02)")
    tn.add_argument("--window", type=number(0.0, MAX_TIME_S, lo_open=True), default=1.0, metavar="S",
                    help="steady-state window: the push's last S seconds (default 1)")
    tn.add_argument("-o", "--output", required=True, metavar="DIR", help="folder for the report")
    tn.set_defaults(func=cmd_tune)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the `pichs` command on `argv`; returns the exit status (0 ok, 2 bad input, 3 unsatisfiable, 1 internal)."""
    route_library_output()
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            raise InputError(f"{parser.prog}: a command is required (see {parser.prog} --help)")
        if getattr(args, "controllers", None) is not None:
            controllers(args)  # a set named on the command line is checked before any work
        return int(args.func(args) or 0)
    except PichsError as e:
        print(one_line(f"error: {e}"), file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except SystemExit as e:
        if not isinstance(e.code, str):  # --help, or an exit on purpose
            raise
        # pydrake turns a failed Drake assertion into SystemExit(message): an internal error too
        return internal_error(e)
    except Exception as e:  # a bug, not bad input: still one line unless debugging
        return internal_error(e)


if __name__ == "__main__":
    sys.exit(main())
