"""Work off the GUI thread (ui/task.py): it runs in a thread of its own, and what it reports
and how it ended arrive in the GUI thread, in order, with an error said rather than lost."""
from __future__ import annotations

import threading

import pytest
from PySide6.QtCore import Qt

from assistant.ui.task import Task


def test_the_work_runs_off_the_gui_thread_and_its_result_arrives_in_it(qtbot):
    gui = threading.current_thread()
    ran_in = []
    heard_in = []

    def work(report):
        ran_in.append(threading.current_thread())
        return 42

    task = Task(work, "sum")
    task.done.connect(lambda result, error: heard_in.append(threading.current_thread()),
                      Qt.ConnectionType.DirectConnection)  # runs where done is emitted
    with qtbot.waitSignal(task.done, timeout=5000) as blocker:
        task.start()
        assert task.running
    assert blocker.args == [42, None]
    assert ran_in and ran_in[0] is not gui and ran_in[0].name == "sum"
    assert heard_in == [gui]  # even a direct connection: done is emitted in the GUI thread
    assert not task.running and task.wait(0)


def test_what_the_work_reports_arrives_in_order_in_the_gui_thread_before_done(qtbot):
    gui = threading.current_thread()
    heard = []
    go = threading.Event()

    def work(report):
        go.wait(5)
        for i in range(50):
            report(i)
        return "end"

    task = Task(work, "counting")
    task.progress.connect(lambda event: heard.append((event, threading.current_thread())))
    task.done.connect(lambda result, error: heard.append((result, threading.current_thread())))
    with qtbot.waitSignal(task.done, timeout=5000):
        task.start()
        go.set()
    assert [event for event, _ in heard] == list(range(50)) + ["end"]
    assert {thread for _, thread in heard} == {gui}


def test_an_exception_in_the_work_is_handed_over_not_lost(qtbot):
    def work(report):
        raise OSError(28, "No space left on device")

    task = Task(work, "export")
    with qtbot.waitSignal(task.done, timeout=5000) as blocker:
        task.start()
    result, error = blocker.args
    assert result is None and isinstance(error, OSError) and error.errno == 28


def test_a_task_runs_once_and_wait_joins_its_thread(qtbot):
    release = threading.Event()
    task = Task(lambda report: release.wait(5), "held")
    task.start()
    with pytest.raises(RuntimeError, match="started already"):
        task.start()
    assert not task.wait(0.05)  # still held
    release.set()
    assert task.wait(5)
    qtbot.waitUntil(lambda: not task.running, timeout=5000)  # done came through the loop
