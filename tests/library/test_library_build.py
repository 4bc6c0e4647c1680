"""``build_library`` on real Dask clusters: determinism across worker counts, a killed worker, resuming an
interrupted build, failures recorded with their reasons (also of a task that raises inside its worker)."""

from __future__ import annotations

import contextlib
import os
import signal
import sqlite3
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from aeroprim.control.mpc import MPCSettings
from aeroprim.library import BuildSettings, build_library, open_library, parse_grid, read_tasks
from aeroprim.library._build_task import run_task, task_key

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning", "ignore::ResourceWarning")

NAMES = ("x", "y", "beta")
# an MPC preset that reaches these goals (horizon 20 and a terminal weight, as the Figure 8 demonstrations)
SETTINGS = BuildSettings(mpc=MPCSettings(horizon=20, q_terminal=(50.0, 50.0, 5.0)).to_dict(), certify=True)
GRID = parse_grid("x=0.5:1.5:3,y=-0.5:0.5:3,beta=0:0.5:2", NAMES)  # 3 x 3 x 2


def _content(path: Path) -> dict[str, Any]:
    """Everything a build stores that must not depend on workers or completion order (not the timestamps)."""
    with open_library(path) as lib:
        prims = {r.name: (r.dmp.weights.tobytes(), r.dmp.goal.tobytes(), r.dmp.start.tobytes(), r.dmp.duration,
                          r.certificate, r.provenance) for r in lib.list()}
        tasks = {t.key: (t.status, t.name, t.kind, t.reason, t.goal) for t in read_tasks(lib.conn)}
    return {"primitives": prims, "tasks": tasks}


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Any, dict[str, Any]]:
    """The 1-worker build of GRID: its result and content."""
    path = tmp_path_factory.mktemp("reference") / "one.sqlite"
    res = build_library(GRID, settings=SETTINGS, library=path, workers=1, batch_size=4)
    return res, _content(path)


@pytest.fixture
def cluster() -> Iterator[Any]:
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address="127.0.0.1:0",
                      silence_logs=40) as c, Client(c) as client:
        yield c, client


@pytest.mark.slow
def test_a_two_worker_build_equals_the_one_worker_build_bit_for_bit(tmp_path: Path, reference: Any) -> None:
    one, a = reference
    two = build_library(GRID, settings=SETTINGS, library=tmp_path / "two.sqlite", workers=2, batch_size=4)
    assert one.workers == 1 and two.workers == 2
    assert one.complete and two.complete and one.n_goals == two.n_goals == 18
    assert one.n_stored >= 6, one.failures  # primitives and failures both take part in the comparison
    assert _content(tmp_path / "two.sqlite") == a
    # every stored primitive is certified, named after its key, and its goal is the requested one
    with open_library(tmp_path / "two.sqlite") as lib:
        for rec in lib.list():
            key = rec.provenance["build_key"]  # type: ignore[index]
            assert rec.name.endswith(key[:10]) and rec.certificate is not None and rec.certificate["contracting"]
            assert task_key(SETTINGS.to_dict(), rec.dmp.start, rec.dmp.goal) == key


@pytest.mark.slow
def test_a_killed_worker_loses_nothing_and_duplicates_nothing(tmp_path: Path, cluster: Any, reference: Any) -> None:
    c, client = cluster
    pids = list(client.run(os.getpid).values())
    killed: list[int] = []

    def progress(done: int, failed: int, total: int) -> None:
        if done == 2 and not killed:  # a task is running on every worker now: kill one of them
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

    res = build_library(GRID, settings=SETTINGS, library=tmp_path / "lib.sqlite", scheduler=c.scheduler_address,
                        batch_size=3, progress=progress)
    assert killed and res.complete and res.n_lost == 0
    assert res.n_new == 18 and res.n_stored + res.n_failed == 18
    with sqlite3.connect(tmp_path / "lib.sqlite") as conn:
        assert conn.execute("SELECT count(*), count(DISTINCT key) FROM build_tasks").fetchone() == (18, 18)
        n_prims = conn.execute("SELECT count(*) FROM entries").fetchone()[0]
    conn.close()
    assert n_prims == res.n_stored
    # and the result is the one a quiet build gets
    assert _content(tmp_path / "lib.sqlite") == reference[1]


@pytest.mark.slow
def test_an_interrupted_build_resumed_stores_exactly_the_missing_goals(tmp_path: Path, reference: Any) -> None:
    path = tmp_path / "lib.sqlite"

    def interrupt(done: int, failed: int, total: int) -> None:
        if done == 7:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_library(GRID, settings=SETTINGS, library=path, workers=2, batch_size=5, progress=interrupt)
    with open_library(path) as lib:
        first = {t.key for t in read_tasks(lib.conn)}
    assert 5 <= len(first) <= 7  # what completed before Ctrl-C is kept (committed on the way out)
    res = build_library(GRID, settings=SETTINGS, library=path, workers=2)
    assert res.n_skipped == len(first) and res.n_new == 18 - len(first) and res.complete
    with open_library(path) as lib:
        assert first <= {t.key for t in read_tasks(lib.conn)}
    again = build_library(GRID, settings=SETTINGS, library=path, workers=1)
    assert again.n_skipped == 18 and again.n_new == 0 and again.seconds < res.seconds
    assert _content(path) == reference[1]


def test_failures_are_recorded_with_their_reasons_and_do_not_stop_the_build(tmp_path: Path) -> None:
    goals = np.array([[1.0, 0.0, 0.0],    # reached and stored
                      [0.0, 0.0, 0.0],    # the start itself: nothing to imitate
                      [3.0, 0.0, 0.0]])   # outside the MPC's state bounds |x| <= 2
    quick = BuildSettings(mpc=MPCSettings(max_time=5.0).to_dict())
    far = np.array([[0.0, 1.5, 0.0]])     # sideways: not reached in 5 s
    res = build_library(np.vstack([goals, far]), settings=quick, library=tmp_path / "lib.sqlite", workers=1)
    assert res.complete and res.n_stored == 1
    assert res.failures == {"invalid": 2, "not_reached": 1}
    with open_library(tmp_path / "lib.sqlite") as lib:
        rows = {tuple(t.goal): t for t in read_tasks(lib.conn)}
        assert len(lib) == 1
    assert rows[(3.0, 0.0, 0.0)].kind == "invalid" and "bound" in str(rows[(3.0, 0.0, 0.0)].reason)
    assert rows[(0.0, 0.0, 0.0)].kind == "invalid" and "imitation" in str(rows[(0.0, 0.0, 0.0)].reason)
    assert rows[(0.0, 1.5, 0.0)].kind == "not_reached" and "from the goal after 5 s" in str(
        rows[(0.0, 1.5, 0.0)].reason)
    assert rows[(1.0, 0.0, 0.0)].status == "stored" and rows[(1.0, 0.0, 0.0)].name is not None


def test_a_task_raising_inside_its_worker_becomes_a_recorded_failure(tmp_path: Path) -> None:
    broken = BuildSettings(mpc=SETTINGS.mpc)
    object.__setattr__(broken, "dt", "not a number")  # passes the client, fails only inside the task
    ahead = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0], [1.5, 0.0, 0.0]])  # every MPC reaches these
    res = build_library(ahead, settings=broken, library=tmp_path / "lib.sqlite", workers=2)
    assert res.complete and res.n_stored == 0 and res.failures == {"error": 3}
    with open_library(tmp_path / "lib.sqlite") as lib:
        reasons = {t.reason for t in read_tasks(lib.conn)}
    assert reasons == {"ValueError: could not convert string to float: 'not a number'"}


def test_run_task_is_pure_plain_data_and_feasible() -> None:
    settings = SETTINGS.to_dict()
    a = run_task(settings, [0.0, 0.0, 0.0], [1.5, 0.5, 0.0])
    b = run_task(settings, [0.0, 0.0, 0.0], [1.5, 0.5, 0.0])
    assert a["status"] == "stored" and a["arrays"] == b["arrays"] and a["key"] == b["key"]

    def plain(v: Any) -> bool:
        if isinstance(v, dict):
            return all(isinstance(k, str) and plain(x) for k, x in v.items())
        if isinstance(v, (list, tuple)):
            return all(plain(x) for x in v)
        return v is None or isinstance(v, (str, bytes, int, float, bool))

    assert plain(a)  # nothing of aeroprim's own types crosses the wire
    f = a["feasibility"]
    assert f["feasible"] and f["retime_factor"] >= 1.0
    assert {c["kind"] for c in f["checks"]} == {"speed", "turn_rate", "lateral_velocity"}
    # the stored primitive is the retimed one, and it meets every limit of the vehicle
    from aeroprim.library._codec import decode_array, decode_json
    from aeroprim.primitives import dmp_from_record, primitive_feasibility

    dmp = dmp_from_record(decode_json(a["dmp_meta"], "dmp"),
                          {k: decode_array(*v, k) for k, v in a["arrays"].items()})
    assert primitive_feasibility(dmp, "uav2d").feasible
    assert not primitive_feasibility(dmp.with_(duration=dmp.duration / f["retime_factor"]), "uav2d").feasible


def test_bad_arguments_are_refused_before_any_work(tmp_path: Path) -> None:
    from aeroprim._errors import ShapeError, ValidationError

    with pytest.raises(ShapeError, match="goals"):
        build_library(np.zeros((2, 2)), library=tmp_path / "a.sqlite", workers=1)
    with pytest.raises(ValidationError, match="either workers"):
        build_library(GRID, library=tmp_path / "a.sqlite", workers=1, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ValidationError, match="workers"):
        build_library(GRID, library=tmp_path / "a.sqlite", workers=0)
    with pytest.raises(ValidationError, match="system"):
        BuildSettings(system="helicopter")
    assert not (tmp_path / "a.sqlite").exists()


_CLIENT = """
import os, signal, sys
from aeroprim.control.mpc import MPCSettings
from aeroprim.library import BuildSettings, build_library, parse_grid


def progress(done, failed, total):
    if done == 5:  # 4 results committed (batches of 2), the 5th in the client's buffer: killed now
        os.kill(os.getpid(), signal.SIGKILL)


if __name__ == "__main__":
    s = BuildSettings(mpc=MPCSettings(horizon=20, q_terminal=(50.0, 50.0, 5.0)).to_dict(), certify=True)
    build_library(parse_grid("x=0.5:1.5:3,y=-0.5:0.5:3,beta=0:0.5:2", ("x", "y", "beta")), settings=s,
                  library=sys.argv[1], workers=1, batch_size=2, flush_seconds=3600, progress=progress)
"""


@pytest.mark.slow
def test_a_killed_client_loses_at_most_its_batch_and_a_rerun_completes(tmp_path: Path, reference: Any) -> None:
    import subprocess
    import sys

    path = tmp_path / "lib.sqlite"
    script = tmp_path / "client.py"
    script.write_text(_CLIENT)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, str(script), str(path)], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert proc.wait(timeout=600) == -signal.SIGKILL
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # its local cluster's processes too
    with open_library(path) as lib:
        tasks = read_tasks(lib.conn)
        assert len(tasks) == 4  # the committed batches; the result in the buffer is lost, nothing else
        assert len(lib) == sum(t.status == "stored" for t in tasks)  # no half-written batch
        assert lib.integrity_check() == "ok"
    res = build_library(GRID, settings=SETTINGS, library=path, workers=1)
    assert res.n_skipped == 4 and res.n_new == 14 and res.complete
    assert _content(path) == reference[1]


def test_a_build_beside_another_cluster_does_not_warn_about_its_port() -> None:
    """The cluster a build starts serves its HTTP routes on a free local port: with port 8787 taken (another
    cluster, a notebook's), there is no "Port 8787 is already in use" warning in the user's output."""
    import socket
    import warnings

    from aeroprim.library._build import _client

    with contextlib.ExitStack() as stack:
        taken = stack.enter_context(socket.socket())
        with contextlib.suppress(OSError):  # already taken by someone else: as good
            taken.bind(("127.0.0.1", 8787))
            taken.listen()
        caught = stack.enter_context(warnings.catch_warnings(record=True))
        warnings.simplefilter("always")
        client, cluster = _client(1, None)
        try:
            port = cluster.scheduler.http_server.port
        finally:
            client.close()
            cluster.close()
    assert port != 8787
    assert not [w for w in caught if "already in use" in str(w.message)], [str(w.message) for w in caught]
