"""The `pichs` command's allocator (apps/allocator.py): mimalloc preloaded by one re-execution, the
same physics with it as without."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pichs_drake.apps import allocator
from pichs_drake.config import SCENARIOS_DIR

LIB = allocator.library_path()
needs_lib = pytest.mark.skipif(LIB is None or not sys.platform.startswith("linux"),
                               reason="cmeel-mimalloc not installed (Linux only)")

ROLLOUT = """
import json
from pichs_drake.apps import allocator
from pichs_drake.evalsim.candidates import frontier_candidates
from pichs_drake.evalsim.rollout import EvalSim
from pichs_drake.scene.format import load_scene
s = load_scene({path!r})
ev = EvalSim(s)
out = []
for name, other, it, mode, robots in frontier_candidates(s, 2, 1):
    r = ev.rollout(name, it.twist_W, mode, robots, (name, other))
    out.append([r.success, r.time_s, r.effort, sorted(r.final_poses.items())])
print(json.dumps({{"mimalloc": allocator.loaded(), "rollouts": out}}))
"""


@needs_lib
def test_the_command_is_re_executed_once_with_mimalloc_preloaded():
    env = allocator.preload_env({"PATH": "/usr/bin"})
    assert env["LD_PRELOAD"] == LIB and Path(LIB).is_file()
    assert allocator.preload_env(env) is None  # the re-executed process does not again
    assert allocator.preload_env({"LD_PRELOAD": LIB}) is None  # already preloaded
    assert allocator.preload_env({allocator.ENV: "system"}) is None
    both = allocator.preload_env({"LD_PRELOAD": "/x/libother.so"})
    assert both["LD_PRELOAD"] == f"{LIB}:/x/libother.so"  # a user's own preload is kept


@needs_lib
def test_rollouts_are_the_same_with_mimalloc_as_without():
    """Two EvalSim rollouts on the nominal scene in a process with glibc's allocator and in one with
    mimalloc preloaded: the allocator is really loaded in the second, and every figure and final
    pose is the same, bit for bit."""
    code = ROLLOUT.format(path=str(SCENARIOS_DIR / "nominal.yaml"))
    runs = []
    for preload in ("", LIB):
        env = {**os.environ, "LD_PRELOAD": preload}
        p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600, check=False)
        assert p.returncode == 0, p.stderr[-2000:]
        runs.append(json.loads(p.stdout.strip().splitlines()[-1]))
    assert [r["mimalloc"] for r in runs] == [False, True]
    assert runs[0]["rollouts"] and runs[0]["rollouts"] == runs[1]["rollouts"]


@needs_lib
def test_the_pichs_command_runs_under_its_allocator(tmp_path):
    """The console script re-executes itself with mimalloc and does its work (a validation here):
    a sitecustomize on PYTHONPATH records, at the exit of the process that ran the command, whether
    mimalloc was mapped in it and whether it was the re-executed one (the first process never
    exits: execve replaces it)."""
    script = Path(sys.executable).with_name("pichs")
    if not script.is_file():
        pytest.skip("the pichs console script is not installed next to this interpreter")
    seen = tmp_path / "seen.json"
    (tmp_path / "sitecustomize.py").write_text(
        "import atexit, json, os\n"
        "def _record():\n"
        "    maps = open('/proc/self/maps').read()\n"
        f"    json.dump({{'mimalloc': 'libmimalloc' in maps, 'reexec': bool(os.environ.get({allocator._DONE!r}))}},"
        f" open({str(seen)!r}, 'w'))\n"
        "atexit.register(_record)\n")
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", allocator.ENV, allocator._DONE)}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    args = [str(script), "validate", str(SCENARIOS_DIR / "nominal.yaml")]
    p = subprocess.run(args, env=env, capture_output=True, text=True, timeout=300, check=False)
    assert p.returncode == 0, p.stderr[-2000:]
    assert json.loads(seen.read_text()) == {"mimalloc": True, "reexec": True}
    seen.unlink()
    p = subprocess.run(args, env={**env, allocator.ENV: "system"}, capture_output=True, text=True, timeout=300,
                       check=False)
    assert p.returncode == 0, p.stderr[-2000:]
    assert json.loads(seen.read_text()) == {"mimalloc": False, "reexec": False}  # PICHS_ALLOCATOR=system
