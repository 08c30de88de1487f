"""assistant/threads.py: the command lines' wait for their per-port threads, which must leave
Ctrl-C reachable in the main thread while it waits."""
from __future__ import annotations

import _thread
import threading

import pytest

from assistant.threads import join_all, start_and_wait


def test_the_wait_returns_once_every_thread_has_ended():
    done = []
    threads = [threading.Thread(target=done.append, args=(i,)) for i in range(3)]
    start_and_wait(threads, poll_s=0.01)
    assert sorted(done) == [0, 1, 2] and not any(t.is_alive() for t in threads)


def test_a_ctrl_c_while_waiting_reaches_the_caller_with_the_threads_still_running():
    release = threading.Event()

    def worker() -> None:
        _thread.interrupt_main()  # what Ctrl-C does: KeyboardInterrupt in the main thread
        release.wait(10)

    threads = [threading.Thread(target=worker, daemon=True)]
    try:
        with pytest.raises(KeyboardInterrupt):
            start_and_wait(threads, poll_s=0.01)
        assert threads[0].is_alive()  # the caller cancels, then joins
    finally:
        release.set()
        assert join_all(threads, 5.0) == []


def test_joining_after_an_interrupt_while_starting_skips_the_threads_never_started():
    release = threading.Event()
    started = threading.Thread(target=release.wait, args=(10,), daemon=True)
    started.start()
    never = threading.Thread(target=lambda: None)
    release.set()
    assert join_all([started, never], 5.0) == []  # no RuntimeError for the unstarted one
