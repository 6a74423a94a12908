"""RolloutPool: rollouts in forked processes give what the calling process would, in job order."""
import os
from dataclasses import replace

import pytest
from conftest import SCENARIOS, TEST_SCENES

from pichs_drake.evalsim.pool import FORK, RolloutPool, can_fork
from pichs_drake.scene.format import load_scene
from pichs_drake.search.pichs import Pichs, SearchConfig

SCENES = TEST_SCENES


class _Echo:
    """A stand-in planner: says which process ran a job."""

    def rollout_job(self, *args):
        return os.getpid(), args


@pytest.mark.skipif(not FORK, reason="worker processes by fork on Linux only (threads elsewhere)")
def test_jobs_after_the_first_run_in_another_process_and_come_back_in_order():
    with RolloutPool(_Echo(), 2) as pool:
        out = pool.map([(i,) for i in range(3)])
        assert [a for _, a in out] == [(0,), (1,), (2,)]
        assert out[0][0] == os.getpid()  # the caller runs the first job itself
        assert {p for p, _ in out[1:]} != {os.getpid()}  # the rest ran in the forked worker
        assert pool.map([(7,)]) == [(os.getpid(), (7,))]  # a lone job stays here
    assert RolloutPool(_Echo(), 1).map([(1,), (2,)]) == [(os.getpid(), (1,)), (os.getpid(), (2,))]


def _in_a_daemon(conn):
    with RolloutPool(_Echo(), 2) as pool:
        conn.send((can_fork(), os.getpid(), pool.map([(i,) for i in range(3)]), pool.start((0,))))


@pytest.mark.skipif(not FORK, reason="worker processes by fork on Linux only (threads elsewhere)")
def test_a_daemonic_process_runs_its_batches_in_threads():
    """A Dask worker is a daemonic process, and Python refuses to start its children: a pool there
    runs the batch in threads of that process (every job in it, results in order), where a forking
    one failed with "daemonic processes are not allowed to have children"."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    here, there = ctx.Pipe()
    proc = ctx.Process(target=_in_a_daemon, args=(there,), daemon=True)
    proc.start()
    forks, pid, out, started = here.recv()
    proc.join(10)
    assert can_fork() and not forks and started is None  # no rollout started beside the caller's work in threads
    assert [a for _, a in out] == [(0,), (1,), (2,)] and {p for p, _ in out} == {pid}


def test_the_search_is_the_same_with_one_process_or_two():
    """Two doors, two pushes: the plan, its predictions and the whole trace are the same whether a
    round's rollouts ran here, one after another, or here and in a forked worker (which rebuilds
    its own reduced diagrams): parallel equals serial."""
    s = load_scene(SCENES / "two_doors.yaml")
    one = Pichs(s, SearchConfig(workers=1, rollouts_per_round=2)).plan()
    two = Pichs(s, replace(SearchConfig(), workers=2, rollouts_per_round=2)).plan()
    assert one.status == two.status == "success"
    assert [t.predicted for t in one.plan] == [t.predicted for t in two.plan]
    assert one.trace == two.trace and one.sim_calls == two.sim_calls


@pytest.mark.skipif(not FORK, reason="worker processes by fork on Linux only (threads elsewhere)")
def test_a_started_job_runs_in_a_worker_and_the_caller_takes_the_next():
    """`start` hands a batch's first job to a worker before the batch is known (the search builds
    the other lanes meanwhile); `map(..., started)` then runs the second job here and returns the
    results in job order."""
    with RolloutPool(_Echo(), 2) as pool:
        started = pool.start((0,))
        out = pool.map([(0,), (1,), (2,)], started)
        assert [a for _, a in out] == [(0,), (1,), (2,)]
        assert out[0][0] != os.getpid() and out[1][0] == os.getpid()
        alone = pool.map([(5,)], pool.start((5,)))  # a started job alone in its batch
        assert alone[0][1] == (5,) and alone[0][0] != os.getpid()
    assert RolloutPool(_Echo(), 1).start((0,)) is None  # no worker: map runs it


@pytest.mark.skipif(not FORK, reason="worker processes by fork on Linux only (threads elsewhere)")
def test_a_rollout_started_while_the_lanes_are_built_leaves_the_search_as_serial(monkeypatch):
    """The nominal scene's first gap has two movable sides: its first rollout starts in the worker
    while the second lane is built (`RolloutPool.start`), and the plan, the trace and the simulation
    count are those of one process rolling everything out in order."""
    starts = []
    real = RolloutPool.start
    monkeypatch.setattr(RolloutPool, "start", lambda self, job: starts.append(job[1]) or real(self, job))
    s = load_scene(SCENARIOS / "nominal.yaml")
    two = Pichs(s, replace(SearchConfig(), workers=2, rollouts_per_round=2)).plan()
    assert starts  # the overlap ran
    one = Pichs(s, replace(SearchConfig(), workers=1, rollouts_per_round=2)).plan()
    assert one.status == two.status == "success"
    assert [t.predicted for t in one.plan] == [t.predicted for t in two.plan]
    assert one.trace == two.trace and one.sim_calls == two.sim_calls
