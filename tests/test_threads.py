"""assistant/threads.py: the command lines' wait for their per-port workers, which must leave
Ctrl-C reachable in the main thread and, after it, still know which workers run."""
from __future__ import annotations

import _thread
import signal
import threading
import time

import pytest

from assistant.threads import Workers


def test_the_wait_returns_once_every_worker_has_ended():
    done = []
    workers = Workers()
    for i in range(3):
        workers.add(done.append, i, name=f"w{i}")
    workers.start_and_wait(poll_s=0.01)
    assert sorted(done) == [0, 1, 2] and workers.wait(0) == []


def test_after_a_ctrl_c_the_wait_still_waits_for_a_worker_that_runs_on():
    """The bug this module exists for: a Ctrl-C landing in Thread.join(timeout) of a running
    thread (CPython 3.11) marked it ended; ``verify A B`` summed up a port as NO REPORT while
    its run was still writing it.  The interrupt is a real SIGINT sent to the main thread, so
    that it lands inside the wait's blocking call, as a Ctrl-C does (where there is no
    pthread_kill, Windows, a simulated one)."""
    main = threading.main_thread().ident
    for _ in range(20):
        wrote = threading.Event()
        interrupted = threading.Event()

        def worker() -> None:
            time.sleep(0.02)  # the main thread is in the wait by then (not starting threads)
            while not interrupted.is_set():
                if hasattr(signal, "pthread_kill"):
                    signal.pthread_kill(main, signal.SIGINT)
                else:
                    _thread.interrupt_main()
                time.sleep(0.002)
            time.sleep(0.05)  # the run writes its report after the interrupt
            wrote.set()

        workers = Workers()
        workers.add(worker, name="verify A")
        with pytest.raises(KeyboardInterrupt):
            workers.start_and_wait(poll_s=0.001)
        interrupted.set()
        try:
            assert workers.wait(5.0) == []
        except KeyboardInterrupt:  # one more of the worker's interrupts, after the first
            assert workers.wait(5.0) == []
        assert wrote.is_set()


def test_a_worker_still_running_after_the_wait_is_named():
    release = threading.Event()
    workers = Workers()
    workers.add(release.wait, 10, name="monitor /dev/ttyUSB1")
    workers.add(lambda: None, name="never started")
    workers._threads[0].start()  # noqa: SLF001 - as start_and_wait does, before an interrupt
    try:
        assert workers.wait(0.05) == ["monitor /dev/ttyUSB1"]  # the one never started is not waited for
    finally:
        release.set()
    assert workers.wait(5.0) == []
