"""Stopping a run: Ctrl-C, SIGTERM, SIGKILL and a lost Dask cluster (the fault-injection report).

Each test failed on b8cbb56, the commit before these fixes:

1. Ctrl-C did not stop a `--executor process` run: SIGINT to the parent ran every queued unit
   to the end; to the process group it lost the units in flight and still ran the queued ones;
   both ended in a traceback. Now queued units are cancelled, workers stopped, completed units
   kept, one line says how many are complete and how to resume, and the exit code is 130; the
   same for serial and dask (`test_closing_the_process_executor_stops_its_workers_at_once`,
   `test_sigint_to_the_parent_stops_a_process_run_and_a_rerun_resumes`,
   `test_sigint_to_the_process_group_stops_a_process_run`, `test_sigint_stops_a_serial_run`,
   `test_sigint_to_the_process_group_stops_a_dask_run`).
2. SIGTERM or SIGKILL of the parent left orphan workers writing units. Now workers die with
   their parent (PR_SET_PDEATHSIG on Linux, a thread watching the parent's pid elsewhere), and
   SIGTERM stops a run as Ctrl-C does, exit 143 (`test_pool_workers_die_with_their_parent`,
   `test_an_orphaned_worker_exits_when_its_parent_dies`,
   `test_sigkill_of_the_parent_takes_its_workers_with_it`,
   `test_sigterm_to_the_parent_stops_a_run_as_ctrl_c_does`).
3. A Dask run with no worker left waited forever, and a lost scheduler gave a traceback. Now
   both end with exit 1 and a message saying how many units are complete and that a rerun
   resumes (`test_a_dask_cluster_whose_workers_close_times_out`,
   `test_a_dask_run_with_no_worker_stops_with_a_resume_message`,
   `test_a_dask_run_whose_scheduler_dies_stops_with_a_resume_message`).

The runs are subprocesses in their own session, so the parent alone or its whole process group
(what a terminal's Ctrl-C reaches) can be signalled.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from roadtrack.harness.runs import executors

CONFIG = """experiments:
  e:
    dataset: synth
    sequences: [sparse-10, urban-30, synth-top-300-f150]
    motion: [constvel, simcai]
    repeats: 1
"""
UNITS = 6
HARNESS = "import sys; from roadtrack.harness.cli import main; sys.exit(main())"  # `harness`
STOP_S = 10.0  # "promptly", with room for a loaded 2-core machine
START_S = 180.0  # until the first unit is complete (Dask's cluster start is slow under load)
RESUME = re.compile(r"interrupted: (\d+) of (\d+) units complete in (\S+); "
                    r"run the same command again to resume$")


@pytest.fixture
def started() -> Iterator[list[subprocess.Popen]]:
    """Processes a test starts, each in its own session: killed with their groups after."""
    procs: list[subprocess.Popen] = []
    yield procs
    for proc in procs:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        proc.wait()


def _sigint_default() -> None:  # a shell's `cmd &` starts its children with SIGINT ignored
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(started: list, args: list[str], cwd: Path, **env: str) -> subprocess.Popen:
    ignored = signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    proc = subprocess.Popen(
        args, cwd=cwd, env={**os.environ, "OMP_NUM_THREADS": "1", **env},
        stdout=(cwd / "stdout.txt").open("w"), stderr=(cwd / "stderr.txt").open("w"),
        start_new_session=True, preexec_fn=_sigint_default if ignored else None)
    started.append(proc)
    return proc


def _harness(tmp_path: Path, executor: str, *extra: str) -> list[str]:
    config = tmp_path / "c.yaml"
    config.write_text(CONFIG)
    return [sys.executable, "-c", HARNESS, "run", "--config", str(config),
            "--out", str(tmp_path / "out"), "--executor", executor, "--workers", "2",
            "--no-progress", "--no-cache", *extra]


def _records(tmp_path: Path) -> dict[Path, bytes]:
    return {p: p.read_bytes() for p in sorted((tmp_path / "out").glob("*/units/*.json"))}


def _wait_for_a_unit(proc: subprocess.Popen, tmp_path: Path) -> None:
    deadline = time.monotonic() + START_S
    while not _records(tmp_path):
        assert proc.poll() is None, f"the run ended first:\n{_stderr(tmp_path)}"
        assert time.monotonic() < deadline, "no unit complete in time"
        time.sleep(0.05)


def _first_line(proc: subprocess.Popen, tmp_path: Path, within: float = 60.0) -> str:
    """The child's first line of stdout, once it is whole (the child still running)."""
    deadline = time.monotonic() + within
    while not (tmp_path / "stdout.txt").read_text().endswith("\n"):
        assert proc.poll() is None, _stderr(tmp_path)
        assert time.monotonic() < deadline
        time.sleep(0.05)
    return (tmp_path / "stdout.txt").read_text()


def _stderr(tmp_path: Path) -> str:
    return (tmp_path / "stderr.txt").read_text()


def _stopped(proc: subprocess.Popen, tmp_path: Path, signum: int, send: str = "parent"
             ) -> tuple[int, dict[Path, bytes]]:
    """Signal a run (its parent, or its process group) and check that it stopped as a stopped
    run should: promptly, exit 128 + signal, no traceback, one line saying what is complete
    (the records on disk) and how to resume. Returns that count and the records."""
    start = time.monotonic()
    (os.kill if send == "parent" else os.killpg)(proc.pid, signum)
    try:
        rc = proc.wait(timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail(f"still running 120 s after {signal.Signals(signum).name}")
    took = time.monotonic() - start
    err = _stderr(tmp_path)
    assert rc == 128 + signum, err
    assert took < STOP_S, f"took {took:.1f} s to stop"
    assert "Traceback" not in err, err
    lines = [line for line in err.splitlines() if "interrupted" in line]
    assert len(lines) == 1, err
    match = RESUME.search(lines[0])
    assert match, lines[0]
    records = _records(tmp_path)
    done, total = int(match[1]), int(match[2])
    assert total == UNITS and 1 <= done == len(records) < UNITS
    assert Path(match[3]) == next(iter(records)).parents[1]
    for record in records.values():
        json.loads(record)  # whole, not cut off by the stop
    return done, records


def _descendants(pid: int) -> list[int]:
    try:
        import psutil
    except ImportError:  # Linux without psutil: parents read from /proc
        parents: dict[int, int] = {}
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                parents[int(stat.parent.name)] = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
        out, frontier = [], [pid]
        while frontier:
            kids = [p for p, parent in parents.items() if parent in frontier]
            out += kids
            frontier = kids
        return out
    return [p.pid for p in psutil.Process(pid).children(recursive=True)]


def _alive(pid: int) -> bool:
    """Running, not a zombie (an orphan's zombie waits for whoever adopted it to reap it)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    except OSError:  # not Linux
        import psutil

        try:
            return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return False
    return state not in ("Z", "X")


def _all_gone(pids: list[int], within: float = 5.0) -> list[int]:
    deadline = time.monotonic() + within
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    return [p for p in pids if _alive(p)]


def test_closing_the_process_executor_stops_its_workers_at_once() -> None:
    """Item 1, in process: the pool's queued items are cancelled and its workers killed when
    the run stops, rather than every queued item run first."""
    import multiprocessing

    stream = executors.execute(time.sleep, [0.01, 10, 10, 10], "process", 2)
    assert next(stream) == (0.01, None)
    workers = [w.pid for w in multiprocessing.active_children()]
    assert workers
    start = time.monotonic()
    stream.close()
    assert time.monotonic() - start < 5
    assert not _all_gone(workers)


def test_pool_workers_die_with_their_parent(tmp_path: Path, started: list) -> None:
    """Item 2: SIGKILL leaves the parent no chance to stop its pool; the kernel kills them."""
    script = ("import multiprocessing, threading, time\n"
              "from roadtrack.harness.runs.executors import execute\n"
              "stream = execute(time.sleep, [60, 60], 'process', 2)\n"
              "threading.Thread(target=list, args=(stream,), daemon=True).start()\n"
              "while len(multiprocessing.active_children()) < 2:\n"
              "    time.sleep(0.01)\n"
              "print(*[p.pid for p in multiprocessing.active_children()], flush=True)\n"
              "time.sleep(60)\n")
    proc = _start(started, [sys.executable, "-c", script], tmp_path)
    workers = [int(p) for p in _first_line(proc, tmp_path).split()]
    assert workers and all(_alive(p) for p in workers)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not _all_gone(workers)


def test_an_orphaned_worker_exits_when_its_parent_dies(tmp_path: Path, started: list) -> None:
    """Item 2, the portable fallback (no prctl): the thread watching the parent's pid."""
    child = ("import os, threading, time\n"
             "from roadtrack.harness.runs.executors import _watch_parent\n"
             "threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()\n"
             "print(os.getpid(), flush=True)\n"
             "time.sleep(60)\n")
    middle = f"import subprocess, sys\nsubprocess.run([sys.executable, '-c', {child!r}])\n"
    proc = _start(started, [sys.executable, "-c", middle], tmp_path)
    orphan = int(_first_line(proc, tmp_path))
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not _all_gone([orphan])


@pytest.mark.slow
def test_sigint_to_the_parent_stops_a_process_run_and_a_rerun_resumes(tmp_path: Path,
                                                                      started: list) -> None:
    """Item 1: SIGINT to the parent alone (b8cbb56 ran every queued unit, then a traceback)."""
    command = _harness(tmp_path, "process")
    proc = _start(started, command, tmp_path)
    _wait_for_a_unit(proc, tmp_path)
    done, records = _stopped(proc, tmp_path, signal.SIGINT)

    rerun = subprocess.run(command, cwd=tmp_path, env={**os.environ, "OMP_NUM_THREADS": "1"},
                           capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    assert f"({UNITS - done} of {UNITS} units run now)" in rerun.stdout
    after = _records(tmp_path)
    assert len(after) == UNITS
    assert all(after[path] == data for path, data in records.items())  # kept, not redone


@pytest.mark.slow
def test_sigint_to_the_process_group_stops_a_process_run(tmp_path: Path, started: list) -> None:
    """Item 1: Ctrl-C at a terminal reaches the workers too (b8cbb56: each worker failed its
    unit with KeyboardInterrupt and took the next)."""
    proc = _start(started, _harness(tmp_path, "process"), tmp_path)
    _wait_for_a_unit(proc, tmp_path)
    workers = _descendants(proc.pid)
    _stopped(proc, tmp_path, signal.SIGINT, send="group")
    assert not _all_gone(workers)


@pytest.mark.slow
def test_sigint_stops_a_serial_run(tmp_path: Path, started: list) -> None:
    """Item 1 under `--executor serial`: the same line and exit code, no traceback."""
    proc = _start(started, _harness(tmp_path, "serial"), tmp_path)
    _wait_for_a_unit(proc, tmp_path)
    _stopped(proc, tmp_path, signal.SIGINT)


@pytest.mark.slow
def test_sigterm_to_the_parent_stops_a_run_as_ctrl_c_does(tmp_path: Path,
                                                          started: list) -> None:
    """Item 2: SIGTERM is handled like SIGINT (exit 143 = 128 + 15), and no worker is left."""
    proc = _start(started, _harness(tmp_path, "process"), tmp_path)
    _wait_for_a_unit(proc, tmp_path)
    workers = _descendants(proc.pid)
    _stopped(proc, tmp_path, signal.SIGTERM)
    assert not _all_gone(workers)


@pytest.mark.slow
def test_sigkill_of_the_parent_takes_its_workers_with_it(tmp_path: Path,
                                                         started: list) -> None:
    """Item 2: b8cbb56's workers outlived a killed `harness run`, writing units (~300 MB each)."""
    proc = _start(started, _harness(tmp_path, "process"), tmp_path)
    _wait_for_a_unit(proc, tmp_path)
    workers = _descendants(proc.pid)
    assert len(workers) >= 2  # the pool's workers (and multiprocessing's resource tracker)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not _all_gone(workers)


@pytest.mark.slow
def test_sigint_to_the_process_group_stops_a_dask_run(tmp_path: Path, started: list) -> None:
    """Item 1 under `--executor dask` (a LocalCluster): its workers, in the group too, print no
    traceback, and none is left."""
    pytest.importorskip("dask.distributed")
    proc = _start(started, _harness(tmp_path, "dask"), tmp_path)
    _wait_for_a_unit(proc, tmp_path)
    workers = _descendants(proc.pid)
    _stopped(proc, tmp_path, signal.SIGINT, send="group")
    assert not _all_gone(workers)


@pytest.mark.slow
def test_a_dask_cluster_whose_workers_close_times_out() -> None:
    """Item 3, in process: the cluster's only worker closes mid-run; b8cbb56 waited forever."""
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        stream = executors.execute(time.sleep, [0.5] * 20, "dask",
                                   scheduler=cluster.scheduler_address, worker_timeout=1.0)
        assert next(stream) == (0.5, None)
        cluster.scale(0)
        start = time.monotonic()
        with pytest.raises(executors.ExecutorLost, match="no worker for 1 s"):
            for _ in stream:
                pass
        assert time.monotonic() - start < 30


@pytest.fixture
def scheduler(tmp_path: Path, started: list) -> tuple[subprocess.Popen, str, Path]:
    """A Dask scheduler with no workers, in its own process (so it can be killed)."""
    pytest.importorskip("dask.distributed")
    folder = tmp_path / "scheduler"
    folder.mkdir()
    proc = _start(started, [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host",
                            "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file",
                            str(folder / "scheduler.json")], folder)
    deadline = time.monotonic() + 60
    while True:
        assert proc.poll() is None and time.monotonic() < deadline, _stderr(folder)
        try:
            return proc, json.loads((folder / "scheduler.json").read_text())["address"], folder
        except (OSError, ValueError, KeyError):
            time.sleep(0.1)


def _lost(tmp_path: Path, proc: subprocess.Popen, reason: str) -> None:
    try:
        rc = proc.wait(timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("the run still waits for its Dask cluster after 120 s")
    err = _stderr(tmp_path)
    assert rc == 1 and "Traceback" not in err, err
    lines = [line for line in err.splitlines() if "error:" in line]
    assert len(lines) == 1, err
    assert reason in lines[0]
    assert lines[0].endswith(f"0 of {UNITS} units complete in {next((tmp_path / 'out').iterdir())}"
                             "; run the same command again to resume"), lines[0]


@pytest.mark.slow
def test_a_dask_run_with_no_worker_stops_with_a_resume_message(tmp_path: Path, started: list,
                                                               scheduler) -> None:
    """Item 3 through the CLI: $ROADTRACK_DASK_WORKER_TIMEOUT seconds with no worker, exit 1."""
    _, address, _ = scheduler
    proc = _start(started, _harness(tmp_path, "dask", "--scheduler", address), tmp_path,
                  ROADTRACK_DASK_WORKER_TIMEOUT="2")
    _lost(tmp_path, proc, "the Dask cluster has had no worker for 2 s")


@pytest.mark.slow
def test_a_dask_run_whose_scheduler_dies_stops_with_a_resume_message(tmp_path: Path,
                                                                     started: list,
                                                                     scheduler) -> None:
    """Item 3: the scheduler is killed while the run waits on it (b8cbb56: a traceback)."""
    sched, address, folder = scheduler
    proc = _start(started, _harness(tmp_path, "dask", "--scheduler", address), tmp_path,
                  ROADTRACK_DASK_WORKER_TIMEOUT="600")
    deadline = time.monotonic() + 120
    while "Receive client connection" not in _stderr(folder):  # the scheduler's log
        assert proc.poll() is None and time.monotonic() < deadline, _stderr(tmp_path)
        time.sleep(0.1)
    time.sleep(2)  # the units submitted
    sched.kill()
    _lost(tmp_path, proc, "lost the connection to the Dask scheduler")


def test_an_interrupt_wrapped_by_numba_is_an_interrupt() -> None:
    """A Ctrl-C landing while numba loads a cached kernel surfaces as a SystemError chained to
    the KeyboardInterrupt: it must stop a run as an interrupt (exit 130), and a SystemError of
    its own must not."""
    from roadtrack.harness.runs.executors import Interrupted, interrupt_within

    def wrapped(inner: BaseException) -> SystemError:
        try:
            try:
                raise inner
            except BaseException as exc:
                raise SystemError("returned a result with an exception set") from exc
        except SystemError as outer:
            return outer

    found = interrupt_within(wrapped(Interrupted("interrupted", signal.SIGTERM)))
    assert isinstance(found, Interrupted) and found.signum == signal.SIGTERM
    assert isinstance(interrupt_within(wrapped(KeyboardInterrupt())), KeyboardInterrupt)
    assert interrupt_within(wrapped(ValueError("x"))) is None
    assert interrupt_within(SystemError("plain")) is None
