"""roll_lanes: lanes given as builders give the same rounds as lanes built beforehand, and the first
rollout is handed to a worker before the other lanes are built."""
from types import SimpleNamespace

from pichs_drake.search.lanes import SKIPPED, Lane, roll_lanes

WINS = {("a", 2), ("b", 0)}  # (obstacle, candidate) pairs whose rollout succeeds


def _cands(name, n):
    return [(SimpleNamespace(label=f"{name}{i}", twist_W=None), i, ("r0",), "wall", None) for i in range(n)]


class _Pool:
    """Records what the lanes asked of it, in order; a rollout succeeds when its (obstacle, index) wins."""

    def __init__(self, events):
        self.events = events

    @staticmethod
    def _run(job):
        return SimpleNamespace(success=(job[1], job[3]) in WINS, simulated=True, reason="r")

    def start(self, job):
        self.events.append(("start", job[1], job[3]))
        return ("handle", job)

    def map(self, jobs, started=None):
        self.events.append(("map", [(j[1], j[3]) for j in jobs], started is not None))
        if started is not None:
            assert started[1] == jobs[0]
        return [self._run(j) for j in jobs]


def _roll(lanes, events, failed=None):
    node = SimpleNamespace(state="s", nid=0, plan=[])
    trace = []
    used, stopped = roll_lanes(_Pool(events), node, lanes, "samples", None, trace, lambda used: False, None, 2,
                               {} if failed is None else failed, lambda state, name, c, route: (name, c[1]))
    return used, stopped, trace


def test_lanes_given_as_builders_roll_out_as_built_lanes_with_the_first_rollout_started_early():
    built_events, lazy_events = [], []
    built = [Lane("a", _cands("a", 3)), Lane("b", _cands("b", 2))]
    ref = _roll(built, built_events)

    def builder(name, n):
        def build():
            lazy_events.append(("build", name))
            return Lane(name, _cands(name, n))
        return build

    lazy = [builder("a", 3), builder("b", 2)]
    out = _roll(lazy, lazy_events)
    assert out == ref and ref[0] == 4  # a0, b0 | a1 | a2 (two per round; b won at once)
    assert [ln.name for ln in lazy] == ["a", "b"] and lazy[0].hit[1].success and lazy[1].hit[1].success
    # a's first candidate went to a worker before b was built, and the first round was handed it
    assert lazy_events[:3] == [("build", "a"), ("start", "a", 0), ("build", "b")]
    assert lazy_events[3] == ("map", [("a", 0), ("b", 0)], True)
    assert all(not e[2] for e in lazy_events[4:]) and all(not e[2] for e in built_events)


def test_the_started_rollout_skips_what_the_failure_memo_knows():
    """a0 failed before from the same local situation: it is skipped, not started; a1 is."""
    events = []
    lanes = [lambda: Lane("a", _cands("a", 3)), lambda: Lane("b", _cands("b", 2))]
    _, _, trace = _roll(lanes, events, failed={("a", 0): 7})
    assert ("start", "a", 1) in events and ("start", "a", 0) not in events
    assert trace[0]["reason"].startswith(SKIPPED) and not trace[0]["simulated"]


def test_a_lone_lane_starts_nothing():
    """Nothing is left to build beside a single lane: its batch is handed over whole, as before."""
    events = []
    _roll([lambda: Lane("a", _cands("a", 3))], events)
    assert not any(e[0] == "start" for e in events)
