"""The verify checks on live telemetry (assistant.verify.live), Qt-free, on synthetic traffic:
each verdict comes from the window of the last seconds, so it recovers when the cause goes."""
from __future__ import annotations

from wire import command, uplink

from assistant.traffic import Received, Sent
from assistant.protocol import StreamParser
from assistant.verify import FAIL, NA, PASS, WARN
from assistant.verify.live import BADGES, LiveHealth

PERIOD = 0.05  # 20 Hz
TURN_GZ = 1876  # LSB: 0.5 rad/s on gyro Z


class Chassis:
    """A synthetic stream: one status frame a read, 20 a second, and the commands sent."""

    def __init__(self, health: LiveHealth) -> None:
        self.health, self.parser, self.mono = health, StreamParser(), 100.0

    def run(self, seconds: float, **frame) -> None:
        for _ in range(round(seconds / PERIOD)):
            self.mono += PERIOD
            data = uplink(**frame)
            self.health.add([Received(0.0, self.mono, self.parser.offset, data,
                                      self.parser.feed(data))])

    def send(self, **velocity_mrad) -> None:
        self.health.add([Sent(0.0, self.mono, command(**velocity_mrad), "command")])

    def verdicts(self) -> dict[str, str]:
        return {k: r.verdict for k, r in self.health.evaluate(self.mono).items()}


def test_a_good_chassis_at_rest_passes_and_motion_is_not_judged():
    c = Chassis(LiveHealth(window_s=8.0))
    c.run(5.0)
    v = c.verdicts()
    assert list(v) == list(BADGES)
    for bid in ("link.rate", "link.bcc", "battery", "imu.gravity", "imu.gyro_bias", "flag_stop"):
        assert v[bid] == PASS, bid
    assert v["motion.sign"] == NA and v["floor.yaw_vs_gyro"] == NA


def test_a_flat_battery_fails_and_recovers_once_the_window_has_passed_it():
    health = LiveHealth(window_s=8.0)
    c = Chassis(health)
    c.run(5.0, battery_mv=19500, flag_stop=1)
    results = health.evaluate(c.mono)
    assert results["battery"].verdict == FAIL and results["battery"].value == 19.5
    assert "19.50 V" in results["battery"].why.en
    assert results["flag_stop"].verdict == WARN
    c.run(3.0)  # charged: the window still holds the flat frames' majority
    assert c.verdicts()["battery"] == FAIL
    c.run(6.0)
    v = c.verdicts()
    assert v["battery"] == PASS and v["flag_stop"] == PASS


def test_bad_checksums_fail_the_share_and_recover():
    c = Chassis(LiveHealth(window_s=5.0))
    c.run(2.0)
    for _ in range(10):
        c.run(0.5)
        c.run(PERIOD, bcc_delta=1)
    assert c.verdicts()["link.bcc"] == FAIL
    c.run(6.0)
    assert c.verdicts()["link.bcc"] == PASS


def test_a_reversed_z_while_turning_fails_the_sign_and_the_gyro_ratio_then_recovers():
    c = Chassis(LiveHealth(window_s=8.0))
    c.run(3.0)
    c.send(vz=500)  # +0.5 rad/s; the uplink says -0.5 while the gyro feels +0.5
    c.run(2.5, vz=-500, gyro=(0, 0, TURN_GZ))
    v = c.health.evaluate(c.mono)
    assert v["motion.sign"].verdict == FAIL and "reversed" in v["motion.sign"].why.en
    assert v["motion.sign"].detail["axis"] == "vz"
    assert v["floor.yaw_vs_gyro"].verdict == FAIL
    assert v["battery"].verdict == PASS  # judged at rest, before the turn
    c.send()
    c.run(2.0)
    c.send(vz=500)
    c.run(2.5, vz=500, gyro=(0, 0, TURN_GZ))
    v = c.verdicts()
    assert v["motion.sign"] == PASS and v["floor.yaw_vs_gyro"] == PASS


def test_no_traffic_is_grey_not_red():
    health = LiveHealth()
    assert {r.verdict for r in health.evaluate(50.0).values()} == {NA}
    c = Chassis(health)
    c.run(2.0)
    assert {r.verdict for r in health.evaluate(c.mono + 20.0).values()} == {NA}


def test_a_flood_is_judged_on_its_newest_reads_with_bounded_memory():
    # a pty flood (100 k frames/s) once made the window hold seconds of it (+178 MB) and stall
    # while judging them
    from assistant.verify import live
    health = LiveHealth()
    parser = StreamParser()
    block = uplink(vx=0) * 1000
    t = 100.0
    for _ in range(4 * live.MAX_PENDING):
        health.add([Received(t, t, parser.offset, block, parser.feed(block))])
        t += 0.001
    # only the newest are kept to judge: MAX_PENDING reads, of MAX_PENDING_BYTES at most
    kept = list(health._pending)
    assert len(kept) == live.MAX_PENDING_BYTES // len(block) < live.MAX_PENDING
    assert kept[-1].offset == parser.offset - len(block)
    health.evaluate(t)
    frames, _ = health.evidence._all()
    assert frames.size <= live.MAX_FRAMES
    assert not health._pending


def test_traffic_taken_at_once_is_judged_as_queued_traffic_is_with_bounded_memory():
    # The window's drain hands each slice's reads to ``take`` (the refresh then only judges):
    # the verdicts are those of the same traffic queued, and a flood between two judgements
    # is held to the newest MAX_FRAMES frames beyond what was judged.
    from assistant.verify import live
    queued, taken = LiveHealth(setup="stand"), LiveHealth(setup="stand")
    for health, feed in ((queued, queued.add), (taken, taken.take)):
        c = Chassis(health)
        c.health = type("Feed", (), {"add": staticmethod(feed)})()
        c.run(3.0)
        c.send(vz=500)
        c.run(2.5, vz=-500, gyro=(0, 0, TURN_GZ))  # a reversed z: something to judge
    assert len(taken.evidence.window()) == 110  # in the evidence before any judgement
    verdicts = {k: r.verdict for k, r in taken.evaluate(c.mono).items()}
    assert verdicts == {k: r.verdict for k, r in queued.evaluate(c.mono).items()}
    assert verdicts["motion.sign"] == FAIL
    parser = StreamParser()
    block = uplink(vx=0) * 1000
    t = c.mono
    for _ in range(3 * live.MAX_FRAMES // 1000):
        taken.take([Received(t, t, parser.offset, block, parser.feed(block))])
        t += 0.001
        frames, _ = taken.evidence._all()
        assert frames.size <= 2 * live.MAX_FRAMES + 1000
    taken.evaluate(t)
    assert taken.evidence._all()[0].size <= live.MAX_FRAMES


def test_at_most_the_newest_max_pending_small_reads_are_kept():
    from assistant.verify import live
    health = LiveHealth()
    parser = StreamParser()
    frame = uplink(vx=0)
    for i in range(2 * live.MAX_PENDING):
        health.add([Received(100.0 + i, 100.0 + i, parser.offset, frame, parser.feed(frame))])
    assert len(health._pending) == live.MAX_PENDING
    assert health._pending[0].mono == 100.0 + live.MAX_PENDING
