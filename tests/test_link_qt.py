"""The link on its QThread, as the window uses it: signals arrive in the GUI thread, traffic
is drained in batches, closing joins the thread and leaves zero on the wire."""
from __future__ import annotations

import os

import pytest
from peers import PtyPeer
from wire import MANUAL_UPLINK, STOP_COMMAND, command

from assistant.link import LineSettings, LinkState
from assistant.traffic import Received
from assistant.ui.link_worker import LinkController, running_link_threads

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")


@pytest.fixture
def controller(qtbot):
    c = LinkController()
    yield c
    c.close()
    assert not running_link_threads()


def wait_state(qtbot, controller, state, timeout=5000):
    qtbot.waitUntil(lambda: controller.status is not None and controller.status.state == state,
                    timeout=timeout)


def test_frames_arrive_in_batches_in_the_gui_thread(qtbot, controller, peer):
    with qtbot.waitSignal(controller.status_changed, timeout=5000,
                          check_params_cb=lambda s: s.state == LinkState.OPEN):
        controller.open(LineSettings(peer.path))
    with qtbot.waitSignal(controller.traffic_ready, timeout=5000):
        peer.write(MANUAL_UPLINK * 5)
    frames = []
    qtbot.waitUntil(lambda: frames.extend(
        e for item in controller.drain() if isinstance(item, Received)
        for e in item.batch.events()) or len(frames) == 5, timeout=5000)
    assert [f.offset for f in frames] == [0, 24, 48, 72, 96]
    assert frames[0].values()["vx"] == pytest.approx(0.155)


def test_traffic_ready_fires_once_until_drained(qtbot, controller, peer):
    controller.open(LineSettings(peer.path))
    wait_state(qtbot, controller, LinkState.OPEN)
    fired = []
    controller.traffic_ready.connect(lambda: fired.append(1))
    for _ in range(20):
        peer.write(MANUAL_UPLINK)
    qtbot.waitUntil(lambda: bool(fired), timeout=5000)
    qtbot.wait(200)  # twenty reads' worth of time: no further signal until the drain
    assert len(fired) == 1
    assert sum(len(i.batch.blocks["uplink"]) for i in controller.drain()
               if isinstance(i, Received)) == 20
    peer.write(MANUAL_UPLINK)
    qtbot.waitUntil(lambda: len(fired) == 2, timeout=5000)


def test_close_joins_the_thread_and_leaves_zero_on_the_wire(qtbot, controller, peer):
    controller.open(LineSettings(peer.path))
    wait_state(qtbot, controller, LinkState.OPEN)
    controller.set_command(vx=0.25)
    peer.read_until(lambda b: command(vx=250) in b)
    controller.close()
    assert not controller.active
    peer.read_for(0.1)
    assert peer.received.endswith(STOP_COMMAND)


def test_a_failed_open_is_a_status_with_the_reason_and_no_thread_left(qtbot, controller,
                                                                      tmp_path):
    with qtbot.waitSignal(controller.finished, timeout=5000):
        controller.open(LineSettings(str(tmp_path / "ttyACM3")))
    assert controller.status.state == LinkState.CLOSED
    assert controller.status.failure == "missing"
    qtbot.waitUntil(lambda: not controller.active, timeout=2000)


def test_losing_the_port_is_reported_in_the_gui_thread(qtbot, controller, peer):
    controller.open(LineSettings(peer.path), reconnect=False)
    wait_state(qtbot, controller, LinkState.OPEN)
    seen = []
    controller.status_changed.connect(lambda s: seen.append(s.state))
    peer.close_master()
    qtbot.waitUntil(lambda: LinkState.CLOSED in seen, timeout=5000)
    assert seen[:2] == [LinkState.LOST, LinkState.CLOSED]


def test_reopening_closes_the_previous_link_first(qtbot, controller, peer):
    other = PtyPeer()
    try:
        controller.open(LineSettings(peer.path))
        wait_state(qtbot, controller, LinkState.OPEN)
        controller.open(LineSettings(other.path))
        qtbot.waitUntil(lambda: controller.status.device == other.path
                        and controller.status.state == LinkState.OPEN, timeout=5000)
        assert peer.read_for(0.1).endswith(STOP_COMMAND)  # the first one was closed properly
        assert len(running_link_threads()) == 1
    finally:
        controller.close()
        other.close()
