"""`pichs bench`: every method on the same scenes under the same rules, one row per scene and method.

Each job plans (time limit per job) and executes in the same world (`apps.plan.run_plan`), so the
success definition, the W-clearance criterion, the contact model and the execution world are the
same for all. Jobs run on any `concurrent.futures`-style executor: a local process pool by default,
a Dask cluster with `--executor dask --scheduler ADDRESS`. Every run that is not a success gets
a named cause (`failure_class`: the `failure` column, counted per class in table.md).
"""
from __future__ import annotations

import csv
import io
import json
import math
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from pichs_drake.apps.generate import generate
from pichs_drake.apps.provenance import code_commit
from pichs_drake.errors import InputError
from pichs_drake.execution import reasons as rs
from pichs_drake.files import atomic_write

SUITE_NAMES = ("nominal", "dense30", "density8x8", "robots", "mismatch", "hardware")
COLUMNS = ("scene", "method", "success", "status", "planning_time_s", "execution_time_s", "sim_calls", "pushes",
           "expansions", "visited", "replans", "obstacles", "robots", "mismatch", "vehicle_reached_goal",
           "clearing_time_s", "controllers", "controllers_hash", "replan_time_s", "wall_time_s", "failure",
           "failure_reason", "plan_cost", "time_limit_s", "max_sim_calls", "rollouts_per_round", "rollout_workers",
           "commit")  # the commit the job ran at (apps.provenance.code_commit)
# The causes of a run that is not a success (the `failure` column; "" for a success):
#   planning_budget  the search ran out of time or simulation calls (budget_exhausted)
#   no_candidate     no validated push opens the way: infeasible, the search space exhausted
#   corridor_closed  execution: the corridor closed and the replans did not reopen it
#   vehicle_touched  the vehicle's disk touched an obstacle or a robot
#   robot_stuck      a transit (the replans' last cause) or a parking that failed
#   other            anything else (an e-stop, a crash, the vehicle short of its goal): see failure_reason
FAILURES = ("planning_budget", "no_candidate", "corridor_closed", "vehicle_touched", "robot_stuck", "other")
# method -> RunOptions overrides
METHODS = {
    "pichs": {},
    "pichs-w1": {"heuristic_weight": 1.0},  # the paper's f = chi + min_g Cost(g) (search.yaml's weight: 4)
    "pichs-no-presearch": {"presearch": False},
    "pichs-no-mode-table": {"mode_table": False},
    "dfs-wccg": {"method": "dfs-wccg"},
    "sl-push": {"method": "sl-push"},
    "rec-namo": {"method": "rec-namo"},
    "pichs-oracle": {"oracle": True},  # plans with the world's perturbed physics (mismatch suite: the best any
    # method could do); not in `all` (without a mismatch it is pichs)
}
NOT_IN_ALL = ("pichs-oracle",)
# The files a sweep writes into its --out folder.
OUTPUT_NAMES = ("results.csv", "table.md", "journal.jsonl", "success_vs_obstacles.png", "planning_time.png",
                "table.png", "counts.png", "clearing_vs_team.png")
# How long `--executor dask` waits for its scheduler before giving up [s].
CONNECT_TIMEOUT_S = 5.0
DEFAULT_SCENES = {"nominal": 40, "dense30": 10, "density8x8": 10, "robots": 10, "mismatch": 10, "hardware": 10}


@dataclass(frozen=True)
class Job:
    """One scene (by generator arguments) and one method, with the controller set it runs (the
    loaded set itself travels with the job: a worker, local or on a Dask cluster, reads no file)."""

    suite: str  # generator suite
    seed: int
    method: str
    time_limit_s: float
    obstacles: int | None = None
    robots: int | None = None
    mismatch: float = 0.0
    # an apps.controllers.ControllerSet (that module loads Drake: imported where a job runs); None: the shipped set
    controllers: "ControllerSet | None" = field(default=None, compare=False)  # noqa: F821

    def scene(self):
        """The job's generated scene."""
        return generate(self.suite, self.seed, obstacles=self.obstacles, robots=self.robots)

    def key(self) -> str:
        """The job's identity in a sweep journal (same command, same keys)."""
        return f"{self.suite}/{self.seed}/{self.method}/{self.obstacles}/{self.robots}/{self.mismatch:g}/" \
               f"{self.time_limit_s:g}/{self.controllers.digest[:16] if self.controllers else '-'}"


def jobs_for(suite: str, scenes: int, seed: int, methods: list[str], time_limit_s: float,
             controllers=None) -> list[Job]:
    """The jobs of a suite: `scenes` seeds from `seed` (per obstacle count / team size / mismatch),
    each with `controllers` (None: the shipped set, loaded where the job runs)."""
    if suite not in SUITE_NAMES:
        raise InputError(f"unknown suite {suite!r} (choose from {', '.join(SUITE_NAMES)})")
    variants: list[dict] = [{}]
    gen = suite
    if suite == "density8x8":
        variants = [{"obstacles": k} for k in (15, 30, 45)]
    elif suite == "robots":
        gen, variants = "dense30", [{"robots": k} for k in (2, 3, 4)]  # the same rooms
    elif suite == "mismatch":
        gen, variants = "nominal", [{"mismatch": f} for f in (0.2, 0.4)]
    return [Job(gen, seed + i, m, time_limit_s, **v, controllers=controllers) for v in variants
            for i in range(scenes) for m in methods]


def parse_methods(text: str) -> list[str]:
    """`all` or a comma list -> method names (InputError for unknown ones)."""
    names = [m for m in METHODS if m not in NOT_IN_ALL] if text == "all" else \
        [m.strip() for m in text.split(",") if m.strip()]
    bad = [m for m in names if m not in METHODS]
    if bad or not names:
        raise InputError(f"unknown method(s) {', '.join(bad) or text!r} (choose from {', '.join(METHODS)} or all)")
    return names


def failure_class(status: str, reason: str) -> str:
    """The named cause of a run from its status and reason (`FAILURES`; "" for success and
    already_clear). The search's statuses name their class; an execution_failed run is classed by
    the beginning of the supervisor's reason (`execution.reasons`), a closed corridor as
    robot_stuck when the replans' last cause was a transit that failed."""
    if status in ("success", "already_clear"):
        return ""
    if status == "budget_exhausted":
        return "planning_budget"
    if status == "infeasible":
        return "no_candidate"
    if status == "execution_failed":
        if reason.startswith(rs.VEHICLE_TOUCHED):
            return "vehicle_touched"
        if reason.startswith(rs.PARKING):
            return "robot_stuck"
        if reason.startswith(rs.CORRIDOR_CLOSED):
            last = reason.partition("(last: ")[2]
            return "robot_stuck" if last.partition(": ")[2].startswith(rs.TRANSIT) else "corridor_closed"
        if reason.startswith(rs.REPLAN_FAILED) or reason.startswith(rs.VEHICLE_BLOCKED):
            return "corridor_closed"  # (the vehicle stopped: the corridor closed during its drive)
    return "other"


def run_job(job: Job) -> dict:
    """Plan and execute one job; a row of results.csv (never raises for a failed run)."""
    from pichs_drake.apps.controllers import ControllerSet
    from pichs_drake.apps.plan import RunOptions, run_plan, search_rules

    t0 = time.perf_counter()
    scene = job.scene()
    cs = job.controllers or ControllerSet.load()
    opt = RunOptions(time_limit_s=job.time_limit_s, mismatch=job.mismatch, seed=job.seed, controllers=cs,
                     **METHODS[job.method])
    row = {"scene": scene.name, "method": job.method, "obstacles": len(scene.obstacles),
           "robots": len(scene.robots), "mismatch": job.mismatch, "controllers": cs.path,
           "controllers_hash": cs.digest, **search_rules(opt.search()), "commit": code_commit()}
    try:
        rep = run_plan(scene, opt)
    except Exception as e:  # a crash is a failed trial, recorded, not a lost sweep
        rep = {"status": f"error: {type(e).__name__}: {e}"[:200], "planning_time_s": math.nan,
               "execution_time_s": math.nan, "sim_calls": 0, "pushes": 0, "expansions": 0, "visited": 0,
               "replans": 0, "vehicle_reached_goal": False, "replan_time_s": math.nan, "plan_cost": None,
               "wall_time_s": round(time.perf_counter() - t0, 3)}
    row.update({k: rep.get(k) for k in COLUMNS if k in rep and k not in row})  # the job's own fields stay
    row["success"] = rep["status"] in ("success", "already_clear")
    row["failure"] = failure_class(rep["status"], rep.get("execution_reason") or rep.get("reason") or "")
    row["failure_reason"] = (rep.get("execution_reason") or rep.get("reason") or rep["status"]) if row["failure"] else ""
    return row


def make_executor(kind: str, workers: int, scheduler: str | None) -> Executor:
    """A local process pool (`process`) or a Dask cluster's executor (`dask`, at `scheduler`)."""
    if kind == "process":
        return ProcessPoolExecutor(max_workers=workers)
    if kind == "dask":
        try:
            from dask.distributed import Client
        except ImportError:
            raise InputError("--executor dask needs dask.distributed (pip install 'dask[distributed]')") from None
        if not scheduler:
            raise InputError("--executor dask needs --scheduler ADDRESS (for instance tcp://127.0.0.1:8786)")
        probe_scheduler(scheduler)
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        ex = client.get_executor()
        ex.pichs_client = client  # closed with the executor by close_executor
        return ex
    raise InputError(f"unknown executor {kind!r} (process or dask)")


def probe_scheduler(address: str) -> None:
    """Connect to a Dask scheduler once (comm handshake, CONNECT_TIMEOUT_S) before any work; an
    unreachable or wrong address is an InputError at once. (A failed `Client(...)` would also
    leave a half-made client whose clean-up waits 10 s and prints a traceback at exit.)"""
    import asyncio

    from distributed.comm import connect

    async def probe() -> None:
        comm = await connect(address, timeout=CONNECT_TIMEOUT_S)
        await comm.close()

    try:
        asyncio.run(asyncio.wait_for(probe(), CONNECT_TIMEOUT_S + 1.0))
    except Exception as e:  # OSError, TimeoutError, ValueError (no port), garbage from a non-Dask peer
        reason = str(e).splitlines()[0][:100] if str(e) else type(e).__name__
        raise InputError(f"--scheduler {address[:80]!r}: no Dask scheduler answers there within "
                         f"{CONNECT_TIMEOUT_S:g} s ({reason})") from None


def close_executor(ex: Executor) -> None:
    """Shut the executor down (and its Dask client, if any)."""
    ex.shutdown()
    client = getattr(ex, "pichs_client", None)
    if client is not None:
        client.close()


def read_journal(path: Path) -> dict[str, dict]:
    """Finished rows of an earlier (interrupted) sweep by job key; {} if there is no journal."""
    done: dict[str, dict] = {}
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                rec = json.loads(line)
                done[rec["key"]] = rec["row"]
            except (ValueError, KeyError, TypeError):
                continue  # a line cut short by the interruption
    return done


def run_jobs(jobs: list[Job], executor: Executor | None = None, progress=None,
             journal: Path | None = None) -> list[dict]:
    """Rows for `jobs` in job order; `executor` is any concurrent.futures-style executor (None: in
    this process, one after another). With `journal`, each finished row is appended to it at once
    and jobs already there are not run again (an interrupted sweep resumes)."""
    done = read_journal(journal) if journal else {}
    rows: list[dict | None] = [done.get(j.key()) for j in jobs]
    todo = [i for i, r in enumerate(rows) if r is None]

    def finish(i: int, row: dict) -> None:
        rows[i] = row
        if journal:
            journal.parent.mkdir(parents=True, exist_ok=True)
            with open(journal, "a+") as fh:
                fh.seek(0, 2)
                if fh.tell():  # after a line cut short by an interruption, start a new one
                    fh.seek(fh.tell() - 1)
                    if fh.read(1) != "\n":
                        fh.write("\n")
                fh.write(json.dumps({"key": jobs[i].key(), "row": row}) + "\n")
        if progress:
            progress(row)

    if executor is None:
        for i in todo:
            finish(i, run_job(jobs[i]))
        return rows  # type: ignore[return-value]
    futs = {executor.submit(run_job, jobs[i]): i for i in todo}
    for f in as_completed(futs):
        finish(futs[f], f.result())
    return rows  # type: ignore[return-value]


def write_csv(rows: list[dict], path: Path) -> Path:
    """results.csv: one row per job, the COLUMNS in order (written atomically)."""
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=COLUMNS, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    return atomic_write(path, text.getvalue())
