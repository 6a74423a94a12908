"""Planning off the control path: the SupervisorSystem's planner service.

The SupervisorSystem never searches inside its Drake update. It submits a request (the observed
state and its belief) here, keeps the request's id in its Context (which request it waits for),
holds the robots, and picks the result up by that id at a later tick. The service is an external
resource, like the LCM bus: the requests and their results live here, not in a Context, and a
result stays available to every Context that waits for its id (a cloned one included).

Where the search runs: in one planner process, forked from this one at the first request and kept
until `close` (Linux; elsewhere a thread, as in evalsim/pool.py). It holds the planner and the
planners derived from beliefs (`planner_for`) with their ModeTables, so a replan sees what the
earlier ones learned, as when the search ran in-line, and it forks its rollout workers as before.
A process and not a thread: the search is mostly Python, and a thread shares the GIL with the
control loop. Measured with the stand-in on 2 cores (5 s of loop at real time while planning): a
planning thread stretched the wall-clock interval between two commands to 0.13-0.16 s, a planning
process left it at 0.053 s (the period is 0.05 s).

`wait`: the world waits for the planner (a simulated world, where no time passes unless the
Simulator advances it): `result` blocks until the request is done, and `pichs plan` gives the
results it gave when the search ran inside the update. On hardware (`wait` False) `result` is None
until the search is done, and the loop runs on.

Requests are served one at a time, in order. `cancel(rid)` (the e-stop) makes the search stop at
its next budget check (`Budget.cancel`, between rollouts)."""
from __future__ import annotations

import itertools
import multiprocessing as mp
import multiprocessing.util
import signal
import threading
import time
from dataclasses import dataclass, field, replace

from pichs_drake.evalsim.pool import can_fork
from pichs_drake.scene.model import Scene
from pichs_drake.search.plan import SearchResult

STOP_TIMEOUT_S = 30.0  # [s] how long `close` waits for a cancelled search to notice before killing the process


@dataclass
class PlanRequest:
    """One request as this process knows it: the search's last progress report, then its result."""

    rid: int
    kind: str  # plan | replan
    submitted_s: float  # time.perf_counter() [s]
    progress: dict = field(default_factory=dict)  # expansions, sim_calls, depth, elapsed_s (Pichs.plan's reports)
    result: SearchResult | None = None
    error: BaseException | None = None
    wall_s: float | None = None  # [s] from submission to the result (or to the cancel)
    cancelled: bool = False

    @property
    def done(self) -> bool:
        """The search has ended (a result or an error)."""
        return self.result is not None or self.error is not None


class PlannerService:
    """Runs plan requests off the control path (module docstring)."""

    def __init__(self, planner, wait: bool = False):
        """`planner`: the scene's planner (a Pichs); `wait`: `result` blocks until the search is done."""
        self.planner, self.wait = planner, wait
        self._planners = {_masses(planner.scene): planner}
        self._requests: dict[int, PlanRequest] = {}
        self._ids = itertools.count(1)
        self._worker: _Worker | None = None
        self._retired: list[_Worker] = []  # closed without waiting: they end by themselves (joined at exit)

    def planner_for(self, belief: Scene):
        """The planner for a belief (the scene's planner rebuilt for its masses, `Pichs.with_scene`;
        cached per set of masses where the search runs)."""
        key = _masses(belief)
        if key not in self._planners:
            self._planners[key] = self.planner.with_scene(belief)
        return self._planners[key]

    def start(self) -> None:
        """Start the worker now (else the first request does: a fork, some milliseconds)."""
        if self._worker is None:
            self._worker = _Worker(self)

    def submit(self, state: Scene, belief: Scene, kind: str = "replan", hint: list | None = None) -> int:
        """Queue a search from `state` with the planner for `belief` (`hint`: the rest of the plan the
        world departed from, tried again first: Pichs.plan); returns the request's id."""
        self.start()
        rid = next(self._ids)
        self._requests[rid] = PlanRequest(rid, kind, time.perf_counter())
        self._worker.conn.send((rid, state, belief, list(hint or [])))
        return rid

    def request(self, rid: int) -> PlanRequest:
        """What is known of request `rid` now."""
        self._receive()
        return self._requests[rid]

    def result(self, rid: int) -> SearchResult | None:
        """The search's result for request `rid`, or None while it runs (with `wait`: blocks until
        it is done). Raises what the search raised."""
        req = self._requests[rid]
        self._receive(until=req if self.wait else None)
        if req.error is not None:
            raise req.error
        return req.result

    def cancel(self, rid: int) -> None:
        """Tell the search of request `rid` (and of every earlier one) to stop."""
        now = time.perf_counter()
        for r in self._requests.values():
            if r.rid <= rid and not r.done and not r.cancelled:
                r.cancelled, r.wall_s = True, now - r.submitted_s
        if self._worker is not None:
            self._worker.cancel_upto.value = max(self._worker.cancel_upto.value, rid)

    def totals(self) -> dict:
        """Over every request so far (the running one as far as it has got): expansions, sim_calls,
        planning_wall_s [s] (submission to result or cancel), replan_wall_s [s] (the same over the
        replans alone: the wall time the loop waited for, or ran on without, a replan), and
        whether one is pending."""
        self._receive()
        now, exp, sims, wall, replan = time.perf_counter(), 0, 0, 0.0, 0.0
        for r in self._requests.values():
            if r.result is not None:
                exp, sims = exp + r.result.expansions, sims + r.result.sim_calls
            else:
                exp, sims = exp + int(r.progress.get("expansions", 0)), sims + int(r.progress.get("sim_calls", 0))
            w = r.wall_s if r.wall_s is not None else now - r.submitted_s
            wall += w
            replan += w if r.kind == "replan" else 0.0
        pending = any(not r.done and not r.cancelled for r in self._requests.values())
        return {"expansions": exp, "sim_calls": sims, "planning_wall_s": wall, "replan_wall_s": replan,
                "pending": pending}

    def close(self, wait: bool = True) -> None:
        """Cancel what is pending and end the worker: it finishes its rollout batch first, and
        `wait` waits for that (else it ends by itself, joined at the latest when this process
        exits: an interrupted loop zeroes the robots first). A later `submit` starts a new one."""
        if self._worker is None:
            return
        self._receive()
        if self._requests:
            self.cancel(max(self._requests))
        if wait:
            self._worker.stop()
        else:
            try:
                self._worker.conn.send(None)
            except (OSError, ValueError):
                pass
            self._retired.append(self._worker)
        self._worker = None
        for r in self._requests.values():
            if not r.done:
                r.error = RuntimeError("the planner service was closed")

    # ------------------------------------------------------------------------------- messages

    def _receive(self, until: PlanRequest | None = None) -> None:
        """Handle the worker's messages that have arrived; with `until`, block until it is done."""
        w = self._worker
        if w is None:
            if until is not None and not until.done:
                raise RuntimeError("the planner service is closed")
            return
        while (until is not None and not until.done) or w.conn.poll():
            try:
                kind, rid, payload = w.conn.recv()
            except (EOFError, OSError):
                for r in self._requests.values():
                    if not r.done:
                        r.error = RuntimeError("the planner worker ended unexpectedly")
                return
            req = self._requests.get(rid)
            if req is None:
                continue
            if kind == "progress":
                req.progress = payload
                continue
            if kind == "done":
                req.result = payload
            else:
                req.error = payload
            if req.wall_s is None:
                req.wall_s = time.perf_counter() - req.submitted_s


def _masses(scene: Scene) -> tuple:
    return tuple(o.mass for o in scene.obstacles)


class _Worker:
    """The planner process (a thread where it cannot fork: `pool.can_fork`): requests in on a pipe, progress
    reports and results out; requests with an id up to `cancel_upto` are cancelled."""

    def __init__(self, service: PlannerService):
        fork = can_fork()
        ctx = mp.get_context("fork") if fork else mp.get_context()
        self.conn, child = mp.Pipe()
        self.cancel_upto = ctx.Value("q", 0, lock=False)
        if fork:
            self.proc = ctx.Process(target=_serve, args=(service, child, self.cancel_upto, self.conn),
                                    name="pichs-planner")
            self.proc.start()
            child.close()
        else:
            self.proc = threading.Thread(target=_serve, args=(service, child, self.cancel_upto, None),
                                         name="pichs-planner", daemon=True)
            self.proc.start()
        # ends the worker when the service is dropped or the interpreter exits, before multiprocessing
        # joins its children
        self.stop = multiprocessing.util.Finalize(self, _stop, args=(self.conn, self.proc, self.cancel_upto),
                                                  exitpriority=10)


def _stop(conn, proc, cancel_upto) -> None:
    """Cancel everything, ask the worker to end, read what it still sends until it has (at most
    STOP_TIMEOUT_S), then kill it if it has not."""
    cancel_upto.value = 2 ** 62
    try:
        conn.send(None)
    except (OSError, ValueError):
        pass
    deadline = time.perf_counter() + STOP_TIMEOUT_S
    while proc.is_alive() and time.perf_counter() < deadline:
        try:
            if conn.poll(0.05):
                conn.recv()
        except (EOFError, OSError):
            break
    proc.join(max(0.0, deadline - time.perf_counter()))
    if isinstance(proc, mp.process.BaseProcess) and proc.is_alive():
        proc.terminate()
        proc.join(1.0)
    conn.close()


def _serve(service: PlannerService, conn, cancel_upto, parent_end) -> None:
    """The worker's loop: (rid, state, belief, hint) requests until None or the pipe closes. In a process,
    `parent_end` is this process's copy of the other end (closed, so that the pipe closes when the
    loop's process ends)."""
    if parent_end is not None:
        parent_end.close()
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the loop's to handle; it closes the service
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        rid, state, belief, hint = msg

        def cancelled(rid=rid) -> bool:
            return cancel_upto.value >= rid

        try:
            planner = service.planner_for(belief)
            budget = replace(planner.budget(), cancel=cancelled)
            out = ("done", rid, planner.plan(state=state, budget=budget, hint=hint,
                                             progress=lambda d, rid=rid: conn.send(("progress", rid, dict(d)))))
        except Exception as e:  # handed to the caller, raised where it asks for the result
            out = ("error", rid, e)
        try:
            conn.send(out)
        except Exception as e:  # an exception that does not pickle
            conn.send(("error", rid, RuntimeError(f"planner: {type(out[2]).__name__}: {out[2]} ({e})")))
