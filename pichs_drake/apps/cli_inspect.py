"""The `pichs` commands that look at one scene's physics, one piece at a time: `wccg` (its
W-clearance connectivity), `modes` (a pushing mode), `evalsim` (one candidate push simulated) and
`tune` (the push controller's step response). Exit codes and checks as in apps/cli.py, which
dispatches to them."""
from __future__ import annotations

from pichs_drake.apps.console import print_json
from pichs_drake.apps.controller_args import controllers
from pichs_drake.errors import InputError, NoFrontierGapError, UnknownObstacleError
from pichs_drake.files import check_outputs, parse_yaml
from pichs_drake.scene.format import load_scene
from pichs_drake.wccg.graph import WCCG


def cmd_wccg(args) -> int:
    """`pichs wccg`: W-clearance connectivity of a scene: corridor or frontier gaps, as text or JSON, optional PNG."""

    check_outputs(inputs=[args.scene], pictures=[args.png])
    scene = load_scene(args.scene)
    w = WCCG(scene, args.width)
    q = w.query(corridor=True, robots=not args.json or args.robots)
    if args.png:
        from pichs_drake.viz.wccg_plot import save_wccg_png

        save_wccg_png(w, q, args.png)
    if args.json:
        print_json(q.to_json())
        return 0
    print(f"{scene.name}: W = {w.width:g} m, {'connected' if q.connected else 'blocked'} "
          f"({q.n_faces} faces, build {q.build_ms:.2f} ms, query {q.query_ms:.2f} ms)")
    for key, ok in (("start", q.start_free), ("goal", q.goal_free)):
        if not ok:
            print(f"  the vehicle's {key} disk (W = {w.width:g} m) overlaps an obstacle or the wall")
    if q.corridor:
        length = sum(((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5 for a, b in zip(q.corridor, q.corridor[1:]))
        print(f"  corridor: {len(q.corridor)} points, {length:.2f} m")
    for k, g in enumerate(q.frontier_gaps):
        print(f"  g{k}: {g.between[0]} | {g.between[1]}  width {g.width:.3f} m  movable: "
              f"{', '.join(g.movable) or '-'}  beyond: {'plugged' if g.beyond_face is None else f'face {g.beyond_face}'}  robots reach: "
              f"start side {', '.join(g.robots_start_side) or '-'}; far side {', '.join(g.robots_beyond_side) or '-'}")
    if args.png:
        print(f"wrote {args.png}")
    return 0


def _scene_obstacle_twist(args):
    """The scene, with --obstacle checked (exists, movable) and --twist checked (not zero; finite and
    in range by its option type); the outputs are checked first."""
    import numpy as np

    check_outputs(inputs=[args.scene], files=[getattr(args, "html", None)], pictures=[getattr(args, "png", None)])
    scene = load_scene(args.scene)
    if args.obstacle not in scene.obstacle_names:
        raise UnknownObstacleError(f"{args.scene}: no obstacle named {args.obstacle!r} "
                                   f"(obstacles: {', '.join(scene.obstacle_names)})")
    if not scene.obstacle(args.obstacle).movable:
        raise InputError(f"{args.obstacle} is fixed: it cannot be pushed")
    twist = np.array(args.twist, float)
    if not np.any(twist != 0):
        raise InputError(f"--twist must not be all zero; got {args.twist}")
    return scene, twist


def cmd_modes(args) -> int:
    """`pichs modes`: the best pushing mode for --obstacle and world --twist, as text or JSON, optional PNG."""
    import numpy as np

    from pichs_drake.modes.report import mode_report

    scene, twist = _scene_obstacle_twist(args)
    result, drawing = mode_report(scene, args.obstacle, twist, controllers(args).modes)
    if args.png:
        from pichs_drake.viz.modes_plot import save_mode_png

        save_mode_png(scene, scene.obstacle(args.obstacle), *drawing, result, args.png,
                      max(r.radius for r in scene.robots))
    if args.json:
        print_json(result)
        return 0
    print(f"{args.obstacle}: twist (world) {np.round(twist, 4).tolist()}  J_F = {result['J_F']:.4g}  "
          f"J_MF = {result['J_MF']:.4g}  ({result['solve_ms']:.1f} ms)")
    fw = result["friction_wrench"]
    print(f"  floor friction on it: fx {fw[0]:.2f} N, fy {fw[1]:.2f} N, tau {fw[2]:.2f} N m")
    for c in result["contacts"]:
        print(f"  {c['robot']} at ({c['point'][0]:.3f}, {c['point'][1]:.3f}) pushes "
              f"({c['force'][0]:.2f}, {c['force'][1]:.2f}) N")
    if result["J_F"] > 1e-6 * max(1.0, abs(fw[0]) + abs(fw[1])):
        print("  the team cannot fully balance the friction for this motion (J_F > 0)")
    if args.png:
        print(f"wrote {args.png}")
    return 0


def cmd_evalsim(args) -> int:
    """`pichs evalsim`: simulate one candidate push in Drake and report whether it opens the gap."""
    from pichs_drake.apps.evalsim import evalsim_candidate

    scene, twist = _scene_obstacle_twist(args)
    try:
        res = evalsim_candidate(scene, args.obstacle, twist, html=args.html, controllers=controllers(args))
    except NoFrontierGapError as e:
        raise InputError(str(e)) from None
    if args.json:
        print_json(res.to_json())
    else:
        print(f"{'success' if res.success else 'failure'}: {res.reason}")
        print(f"  gap {res.between[0]} | {res.between[1]}: {res.gap_width_before:.3f} m -> {res.gap_width_after:.3f} m")
        print(f"  time {res.time_s:.2f} s (transit + push + settle), effort {res.effort:.2f} J, "
              f"wall {res.wall_ms:.0f} ms")
        if args.html:
            print(f"wrote {args.html}")
    return 0


def cmd_tune(args) -> int:
    """`pichs tune`: the push controller's step response in EvalSim (one run, or a --sweep of one
    parameter): tune.json + tune.png, or sweep.json + sweep.png + sweep.md, in -o DIR."""
    from pichs_drake.apps import tune

    key, values = None, []
    if args.sweep:
        key, eq, text = args.sweep.partition("=")
        values = parse_yaml("[" + text + "]", "--sweep") if eq and key.strip() and text.strip() else None
        if not isinstance(values, list) or not values:
            raise InputError(f"--sweep {args.sweep[:80]!r}: expected KEY=V1,V2,...")
        key = key.strip()
    names = tune.SWEEP_NAMES if key else tune.TUNE_NAMES
    check_outputs(inputs=[args.scene], folders=[(args.output, names)])
    scene, twist = _scene_obstacle_twist(args)
    cs = controllers(args).with_settings(args.set or [])
    if key:
        for v in values:  # every value checked before the first run
            cs.with_values([(key, v)])
    try:
        if key:
            reports = tune.sweep(scene, args.obstacle, twist, key, values, cs, args.band, args.window)
            written = tune.write_sweep(reports, args.output)
        else:
            reports = [tune.tune(scene, args.obstacle, twist, cs, args.band, args.window)]
            written = tune.write_tune(reports[0], args.output)
    except NoFrontierGapError as e:
        raise InputError(str(e)) from None
    if args.json:
        print_json(reports if key else reports[0])
    else:
        for r in reports:
            head = f"{key} = {r['value']}: " if key else ""
            ev = r["evalsim"]
            print(f"{head}{'success' if ev['success'] else 'failure'} ({ev['reason']}), {ev['time_s']:.2f} s; "
                  + tune.summary_line(r))
        for f in written:
            print(f"wrote {f}")
    return 0
