"""The rollout rounds of one expansion (Pichs.plan): a lane per movable obstacle of the expanded
gap, its candidates rolled out in order until one succeeds, the lanes side by side, the failure
memo skipping what failed before from the same local situation."""
from __future__ import annotations

from dataclasses import dataclass, field

SKIPPED = "skipped: it failed before from the same local situation"  # a failure memo hit (not simulated)


@dataclass
class Lane:
    """One movable obstacle's candidates during an expansion: the next to try, and the first success."""

    name: str
    cands: list
    k: int = 0
    end: int | None = None  # candidates from this index on wait for the widening (Pichs: defer_unbalanced)
    hit: tuple | None = None  # (candidate, EvalResult, trace index)
    spare: dict = field(default_factory=dict)  # candidate index -> (EvalResult, trace index): rolled out in the
    # round of the hit, after it; a widening's continuation of the lane takes them instead of rolling out again

    @property
    def stop(self) -> int:
        """The end of the candidates this lane rolls out now."""
        return len(self.cands) if self.end is None else min(self.end, len(self.cands))

    @property
    def done(self) -> bool:
        return self.hit is not None or self.k >= self.stop


def _take_known(ln: Lane, node, route, trace: list, failed: dict, local_key) -> None:
    """Move `ln` past its next candidates that need no rollout: those rolled out before (a
    continuation's spares: taken as they were) and those that failed before from the same local
    situation (skipped, into `trace`)."""
    while not ln.done:
        if ln.k in ln.spare:
            r, i = ln.spare.pop(ln.k)
            trace[i]["spare"] = False
            ln.k += 1
            if r.success:
                ln.hit = (ln.cands[ln.k - 1], r, i)
            continue
        before = failed.get(local_key(node.state, ln.name, ln.cands[ln.k], route), None)
        if before is None:
            return
        it, _, robots, other, _ = ln.cands[ln.k]
        trace.append({"node": node.nid, "depth": len(node.plan), "gap": [ln.name, other],
                      "obstacle": ln.name, "intent": it.label, "robots": list(robots),
                      "success": False, "reason": f"{SKIPPED} (trace {before})",
                      "simulated": False, "child": None, "spare": False})
        ln.k += 1


def _job_of(node, ln: Lane, j: int, samples, route) -> tuple:
    c = ln.cands[j]
    return (node.state, ln.name, c[0].twist_W, c[1], c[2], c[3], samples, c[4], route)


def roll_lanes(pool, node, lanes: list, samples, route, trace: list, over_budget, sims_left: int | None,
               per_round: int, failed: dict, local_key) -> tuple[int, bool]:
    """Roll out the lanes (one per movable obstacle of the expanded gap) until each has a success
    or no candidates left. Each round takes every open lane's next candidate, rollouts_per_round
    at a time (a lone lane takes every slot; no more than `sims_left` in all), read in order; every
    rollout goes into `trace`. The failure memo: `failed` {local_key(state, obstacle, candidate, route): trace
    index of its failed rollout}, filled here. Returns the simulation calls used and whether
    `over_budget(calls used so far)` stopped it.

    A lane may be given as a function that builds it (its candidates: Pichs._lane); they are built
    here, in order, into `lanes`, and the first round's first rollout starts in a worker as soon as
    it is known (`RolloutPool.start`), so that building the other lanes overlaps it: the same
    rollouts in the same rounds as with the lanes built beforehand, one lane's building less on
    the clock."""
    used = 0
    started = first = None
    for i, ln in enumerate(lanes):
        if callable(ln):
            lanes[i] = ln = ln()
        _take_known(ln, node, route, trace, failed, local_key)
        if first is None and not ln.done and any(callable(x) for x in lanes[i + 1:]) and not over_budget(0):
            first = (ln, ln.k)
            started = pool.start(_job_of(node, ln, ln.k, samples, route))
    while True:
        for ln in lanes:
            _take_known(ln, node, route, trace, failed, local_key)
        jobs = [(ln, ln.k + j) for j in range(per_round) for ln in lanes
                if not ln.done and ln.k + j < ln.stop]
        jobs = jobs[:per_round if sims_left is None else max(1, min(per_round, sims_left - used))]
        if not jobs:
            return used, False
        if over_budget(used):
            return used, True  # (a started rollout is left to finish: the pool waits for it when it closes)
        if started is not None:
            assert jobs[0][0] is first[0] and jobs[0][1] == first[1], "the started rollout is the first round's first"
        results = pool.map([_job_of(node, ln, j, samples, route) for ln, j in jobs], started)
        started = None
        used += sum(r.simulated for r in results)
        for (ln, j), r in zip(jobs, results):
            c = ln.cands[j]
            it, _, robots, other, _ = c
            spare = ln.done  # a lone lane's later candidate, after an earlier one succeeded
            trace.append({"node": node.nid, "depth": len(node.plan), "gap": [ln.name, other],
                          "obstacle": ln.name, "intent": it.label, "robots": list(robots),
                          "success": r.success, "reason": r.reason, "simulated": r.simulated, "child": None,
                          "spare": spare})
            key = local_key(node.state, ln.name, c, route) if r.simulated and not r.success else None
            if key is not None:
                failed.setdefault(key, len(trace) - 1)
            if spare:
                ln.spare[j] = (r, len(trace) - 1)
            else:
                ln.k += 1
                if r.success:
                    ln.hit = (ln.cands[ln.k - 1], r, len(trace) - 1)
