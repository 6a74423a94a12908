"""Fuzz: the command line as a hostile user would try it, from a seeded generator.

Each case mutates a valid scene (its YAML mapping or its text), picks a file kind (mostly the
mutated file; sometimes a FIFO, /dev/zero, a directory, a missing or an oversized file), a command
(`validate`, `wccg`, `show`; none that plans) with output paths good and bad, or an option list
with one bad value for any command, and runs `pichs_drake.apps.cli.main` in this process. For
every case: exit 0, 2 or 3 only; on failure exactly one stderr line `error: ...`, on success
nothing on stderr (capfd: C-level writes count too); the input file unchanged; no temporary or
partial output left, an earlier output kept on failure, and the output named written on success;
and a time bound per case (a hang guard, not a timing test).

The default run has FUZZ_CASES cases (well under a minute); the long mode is
`PICHS_FUZZ_CASES=5000 pytest -m slow tests/apps/test_fuzz.py` (any count, and PICHS_FUZZ_SEED
for another sequence). A failing case prints its index, seed and arguments to replay it.
"""
from __future__ import annotations

import copy
import hashlib
import os
import random
import signal
import time
from pathlib import Path

import pytest
import yaml
from conftest import SCENARIOS, TEST_SCENES, base_scene_dict

from pichs_drake.apps.cli import main

FUZZ_CASES = 300
LONG_CASES = 5000
CASE_BOUND_S = 60.0  # no case may take this long (the slowest take about a second)
SEED = int(os.environ.get("PICHS_FUZZ_SEED", "0"))

HOSTILE = [float("nan"), float("inf"), float("-inf"), -1.0, 0.0, -0.0, 1e-300, 1e308, 10**40, 10**400, "1e9",
           "", "text", None, True, [], {}, [1.0], [1.0, 2.0, 3.0, 4.0], "x" * 5000, [[[[]]]], 1e9, -1e-9,
           "WorldModelInstance", "wall_left", "floor", "vehicle", "wall:top", "a::b", "two\nlines"]
RESERVED = ["WorldModelInstance", "DefaultModelInstance", "wall_left", "wall_top", "floor", "floor_visual",
            "vehicle", "wall", "wall:left"]
BAD_TEXT = ["nan", "inf", "-inf", "", "abc", "1e400", "9" * 80, "0x10", "--", "1,5", " "]


class Hung(BaseException):
    """A case ran past CASE_BOUND_S (a BaseException: the command line's handler must not catch it)."""


def _base_scenes() -> list[dict]:
    scenes = [base_scene_dict()]
    for f in sorted(TEST_SCENES.glob("*.yaml")) + [SCENARIOS / "hardware_5x6.yaml"]:
        scenes.append(yaml.safe_load(f.read_text()))
    return scenes


BASES = _base_scenes()


# --------------------------------------------------------------------------------------------
# Mutations


def _slots(d, path=()):
    """Every (container, key) under `d`, with the path for the message."""
    out = []
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
    for k, v in items:
        out.append((d, k))
        out += _slots(v, path + (k,))
    return out


def _dicts(d: dict, key: str) -> list[dict]:
    """The mappings in the list d[key] (mutations may have made it anything)."""
    v = d.get(key)
    return [x for x in v if isinstance(x, dict)] if isinstance(v, list) else []


def _mutate_tree(rng: random.Random, d: dict) -> dict:
    """One to three structural mutations of a scene mapping."""
    d = copy.deepcopy(d)
    for _ in range(rng.randint(1, 3)):
        slots = _slots(d)
        op = rng.randrange(9)
        if not slots:
            break
        box, key = rng.choice(slots)
        if op <= 2:  # a hostile value anywhere
            box[key] = copy.deepcopy(rng.choice(HOSTILE))
        elif op == 3:  # a number scaled far out, or negated
            if isinstance(box[key], (int, float)) and not isinstance(box[key], bool):
                box[key] = box[key] * rng.choice([1e-9, 1e-3, -1.0, 1e3, 1e9, 1e300])
        elif op == 4 and isinstance(box, dict):  # a field dropped, or an unknown one added
            if rng.random() < 0.5:
                del box[key]
            else:
                box[rng.choice(["widht", "extra", "x" * 300, "1"])] = 1.0
        elif op == 5:  # a reserved or repeated name
            named = _dicts(d, "obstacles") + _dicts(d, "robots")
            if named:
                rng.choice(named)["name"] = rng.choice(RESERVED + [n.get("name") for n in named])
        elif op == 6:  # a polygon made degenerate
            polys = [o for o in _dicts(d, "obstacles") if isinstance(o.get("vertices"), list)]
            if polys:
                p = rng.choice(polys)
                v = p["vertices"]
                how = rng.randrange(4)
                if how == 0 and v:
                    i = rng.randrange(len(v))
                    v.insert(i, copy.deepcopy(v[i]))  # a repeated vertex
                elif how == 1:
                    v.reverse()  # clockwise
                elif how == 2:
                    rng.shuffle(v)  # usually self-intersecting
                else:
                    p["vertices"] = [[0.0, 0.0], [rng.choice([1e-300, 1e-9, 0.3]), 0.0], [0.1, 1e-12]]
        elif op == 7:  # an obstacle copied onto another (overlap and a repeated name)
            obs = d.get("obstacles")
            if isinstance(obs, list) and obs:
                obs.append(copy.deepcopy(rng.choice(obs)))
        else:  # a room, size or radius at or beyond the format's limits
            for o in [d.get("workspace")] + _dicts(d, "obstacles"):
                if isinstance(o, dict) and rng.random() < 0.3:
                    for k in ("size", "radius"):
                        if k in o:
                            o[k] = rng.choice([[0.01, 0.01], [50.0, 50.0], [1.7e308, 1.0], 1e-300, 0.01, 60.0])
    return d


def _mutate_text(rng: random.Random, text: str) -> str:
    """One mutation of the YAML text itself."""
    lines = text.splitlines(keepends=True)
    op = rng.randrange(8)
    if op == 0 and lines:  # a line written twice: a duplicate key, mostly
        i = rng.randrange(len(lines))
        lines.insert(i, lines[i])
    elif op == 1:  # the file cut short
        return text[:rng.randrange(len(text) + 1)]
    elif op == 2:  # random bytes
        i = rng.randrange(len(text) + 1)
        return text[:i] + "".join(rng.choice("\t\x00\x07\xff{}[]&*!|>%@`'\":- \n#") for _ in range(rng.randint(1, 6))) \
            + text[i:]
    elif op == 3:  # an alias bomb whose top is used as a field's value
        bomb = "b0: &b0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
            f"b{k}: &b{k} [" + ", ".join([f"*b{k - 1}"] * 10) + "]\n" for k in range(1, 9))
        return bomb + text.replace("name:", "name: *b8 #", 1)
    elif op == 4:  # nesting far too deep
        n = rng.choice([40, 600, 5000])
        return text + "deep: " + "[" * n + "]" * n + "\n"
    elif op == 5:  # numbers YAML 1.1 reads oddly, or that overflow
        return text.replace(": 0.", ": 1" + "0" * rng.choice([20, 400]) + " #", 1) if rng.random() < 0.5 \
            else text.replace("mass: ", "mass: 1e9 #", 1).replace("width: ", "width: .nan #", 1)
    elif op == 6 and len(lines) > 2:  # two lines swapped
        i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    else:  # a second document
        return text + "---\n" + text
    return "".join(lines)


# --------------------------------------------------------------------------------------------
# Cases


OPTION_TEMPLATES = [  # (argv before the option, option, integer?, bad values beyond the range)
    (["plan", "{scene}"], "--time-limit", False, ["0", "-1", "86401"]),
    (["plan", "{scene}"], "--seed", True, ["-1", "4294967296", "1.5"]),
    (["plan", "{scene}"], "--mismatch", False, ["1", "-0.1", "2"]),
    (["bench", "--quiet"], "--seed", True, ["-1", "1.5"]),
    (["bench", "--quiet"], "--scenes", True, ["0", "-3", "10001"]),
    (["bench", "--quiet"], "--workers", True, ["0", "257"]),
    (["bench", "--quiet"], "--time-limit", False, ["0", "-1e-9"]),
    (["generate", "--suite", "nominal", "-o", "{out}/g.yaml"], "--seed", True, ["-1", "1e3"]),
    (["generate", "--suite", "hardware", "--seed", "1", "-o", "{out}/g.yaml"], "--obstacles", True, ["0", "1001"]),
    (["hardware", "{scene}", "--lcm-url", "memq://", "--standin"], "--noise", False, ["-1", "2"]),
    (["hardware", "{scene}", "--lcm-url", "memq://", "--standin"], "--latency", False, ["-1", "11"]),
    (["hardware", "{scene}", "--lcm-url", "memq://", "--standin"], "--drop", False, ["1", "-0.5"]),
    (["hardware", "{scene}", "--lcm-url", "memq://", "--standin"], "--blackout", False, ["1", "1:0", "-1:2", "1:2:3"]),
    (["sim-hardware", "{scene}", "--lcm-url", "memq://"], "--duration", False, ["-1", "1e9"]),
    (["hardware", "{scene}"], "--lcm-url", False, ["udpm://999.1.1.1:7667", "udpm://239.1.1.1:0", "tcp://x",
                                                   "udpm://239.1.1.1:7667?ttl=300", "udpm://1.2.3.4"]),
    (["wccg", "{scene}"], "--width", False, ["0", "-1", "51"]),
    (["modes", "{scene}", "--obstacle", "o0"], "--twist", False, ["101", "-1e9"]),
    (["import", "svg", "{scene}", "-o", "{out}/i.yaml"], "--scale", False, ["0", "-1", "1001"]),
    (["import", "map", "{scene}", "-o", "{out}/i.yaml"], "--width", False, ["0", "-1", "51"]),
]


def _paths(case: Path, scene: Path) -> list[tuple[str, bool]]:
    """Output paths to try, and whether a write there may succeed."""
    out = case / "out"
    return [(str(out / "pic.png"), True), (str(out / "noext"), True), (str(out / "old.png"), True),
            (str(out / "new" / "deep.svg"), True), (str(out), False), ("/dev/full", False),
            (str(out / "old.png" / "x.png"), False), (str(scene), False), (str(out / "pic.gif"), False)]


def _case(rng: random.Random, case: Path) -> tuple[list[str], Path, str | None]:
    """(argv, the scene file it reads, the output it may write) for one random case."""
    scene = case / "scene.yaml"
    base = rng.choice(BASES)
    if rng.random() < 0.35:
        text = _mutate_text(rng, yaml.safe_dump(_mutate_tree(rng, base) if rng.random() < 0.3 else base,
                                                sort_keys=False))
    elif rng.random() < 0.85:
        text = yaml.safe_dump(_mutate_tree(rng, base), sort_keys=False, allow_unicode=True)
    else:
        text = yaml.safe_dump(base, sort_keys=False)  # valid: the success paths get exercised too
    scene.write_text(text, encoding="utf-8")
    kind = rng.random()
    src = scene
    if kind < 0.02:
        src = case / "fifo.yaml"
        os.mkfifo(src)
    elif kind < 0.03:
        src = Path("/dev/zero")
    elif kind < 0.04:
        src = case / "out"
    elif kind < 0.05:
        src = case / "missing.yaml"
    elif kind < 0.06:
        src = case / "big.yaml"
        with open(src, "wb") as fh:
            fh.truncate(60 << 20)
    what = rng.random()
    if what < 0.55:
        return ["validate", str(src)], scene, None
    if what < 0.78:
        argv = ["wccg", str(src)]
        if rng.random() < 0.5:
            argv.append("--json")
        if rng.random() < 0.3:
            argv += ["--width", rng.choice(["0.3", "1.0", "2.5", "1e-3"])]
        out = None
        if rng.random() < 0.15:
            out = rng.choice(_paths(case, scene))[0]
            argv += ["--png", out]
        return argv, scene, out
    if what < 0.86:
        out = rng.choice(_paths(case, scene))[0]
        return ["show", str(src), "-o", out], scene, out
    if what < 0.97:
        pre, opt, _, bad = rng.choice(OPTION_TEMPLATES)
        value = rng.choice(bad + BAD_TEXT)
        argv = [a.format(scene=scene, out=case / "out") for a in pre]
        argv += ["--twist", "0", "0", value] if opt == "--twist" else [opt, value]
        return argv, scene, None
    return rng.choice([["frobnicate"], ["validate"], ["wccg", str(scene), "--frobnicate"], [], ["show"],
                       ["plan", str(scene), "--time-limit"]]), scene, None


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else "-"


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _on_alarm(signum, frame):
    raise Hung(f"a fuzz case ran past {CASE_BOUND_S:g} s")


def run_fuzz(n: int, seed: int, tmp_path: Path, capfd) -> dict[int, int]:
    """Run `n` cases from `seed`; returns how many cases ended with each exit status."""
    rng = random.Random(seed)
    counts: dict[int, int] = {}
    old = signal.signal(signal.SIGALRM, _on_alarm)
    try:
        for i in range(n):
            case = tmp_path / f"c{i}"
            (case / "out").mkdir(parents=True)
            (case / "out" / "old.png").write_bytes(b"an earlier picture")
            argv, scene, out = _case(rng, case)
            scene_before = _digest(scene)
            out_before = _files(case / "out")
            capfd.readouterr()
            where = f"case {i} (PICHS_FUZZ_SEED={seed}): pichs {' '.join(a[:60] for a in argv)[:400]}"
            signal.setitimer(signal.ITIMER_REAL, CASE_BOUND_S)
            t0 = time.monotonic()
            try:
                rc = main(argv)
            except SystemExit as e:  # --help and friends: argparse's own exit
                rc = e.code if isinstance(e.code, int) else 2
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0.0)
            elapsed = time.monotonic() - t0
            std = capfd.readouterr()
            err = std.err.strip().splitlines()
            counts[rc] = counts.get(rc, 0) + 1
            assert rc in (0, 2, 3), f"{where}: exit {rc}: {std.err[-500:]}"
            assert elapsed < CASE_BOUND_S, f"{where}: {elapsed:.1f} s"
            if rc == 0:
                assert not err, f"{where}: stderr on success: {err[:3]}"
            else:
                assert len(err) == 1 and err[0].startswith("error:"), f"{where}: stderr {err[:5]}"
            assert _digest(scene) == scene_before, f"{where}: the input file changed"
            after = _files(case / "out")
            leftovers = [f for f in after if Path(f).name.startswith(".")]
            assert not leftovers, f"{where}: temporary files left: {leftovers}"
            new = {f: b for f, b in after.items() if out_before.get(f) != b}
            if rc != 0:
                assert not new, f"{where}: output written or changed on failure: {sorted(new)}"
            elif out is not None and Path(out).is_relative_to(case / "out"):
                rel = str(Path(out).relative_to(case / "out"))
                assert set(new) == {rel}, f"{where}: wrote {sorted(new)}, not exactly {rel}"
            if i % 50 == 49:
                import shutil

                for j in range(i - 49, i + 1):  # keep the temporary folder small
                    shutil.rmtree(tmp_path / f"c{j}", ignore_errors=True)
    finally:
        signal.signal(signal.SIGALRM, old)
    return counts


def test_fuzz_hostile_inputs_and_options(tmp_path, capfd):
    counts = run_fuzz(FUZZ_CASES, SEED, tmp_path, capfd)
    assert counts.get(0, 0) >= 10 and counts.get(2, 0) >= 100  # both the good and the bad paths ran


@pytest.mark.slow
def test_fuzz_long(tmp_path, capfd):
    n = int(os.environ.get("PICHS_FUZZ_CASES", LONG_CASES))
    counts = run_fuzz(n, SEED + 1, tmp_path, capfd)
    assert counts.get(0, 0) >= n // 30 and counts.get(2, 0) >= n // 3
