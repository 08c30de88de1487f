"""ArrivalTimes: each frame's time from the reads of its hand-over, looked up for many frames
at once as for one (a hand-over holds a read or more per frame: one by one, it cost its frames
times its reads)."""
from __future__ import annotations

import random

import numpy as np
import pytest
from wire import uplink

from assistant.protocol import StreamParser
from assistant.traffic import ArrivalTimes, Received
from assistant.verify.evidence import Evidence


def _hand_overs(seed: int, frames: int = 300):
    """A stream cut into reads of random sizes, the reads into hand-overs of random counts."""
    rnd = random.Random(seed)
    stream = b"".join(uplink(vx=i) for i in range(frames))
    parser, pos, mono, out = StreamParser(), 0, 100.0, []
    while pos < len(stream):
        offset, arrivals = pos, []
        for _ in range(rnd.randint(1, 40)):
            if pos >= len(stream):
                break
            pos = min(len(stream), pos + rnd.randint(1, 70))
            mono += rnd.uniform(0.001, 0.01)
            arrivals.append((pos, mono))
        data = stream[offset:pos]
        out.append(Received(1.7e9 + mono, mono, offset, data, parser.feed(data), tuple(arrivals)))
    return out


def test_many_ends_at_once_are_each_the_time_one_end_gets():
    for seed in range(20):
        times = ArrivalTimes()
        for item in _hand_overs(seed):
            ends = [item.offset - 30, item.offset, item.offset + 1, item.offset + len(item.data),
                    item.offset + len(item.data) + 5]
            ends += sorted(random.Random(seed).sample(range(item.offset + 1,
                                                            item.offset + len(item.data) + 1),
                                                      min(10, len(item.data))))
            one_by_one = [times.mono(end, item) for end in ends]
            assert times.monos(np.array(ends), item).tolist() == one_by_one
            times.add(item)


def test_the_evidence_looks_a_hand_overs_frames_up_at_once(monkeypatch):
    looked_up = []
    real = ArrivalTimes.mono
    monkeypatch.setattr(ArrivalTimes, "mono", lambda self, end, item: looked_up.append(end)
                        or real(self, end, item))
    evidence = Evidence()
    items = _hand_overs(1)
    for item in items:
        evidence.add(item)
    assert evidence.frames == 300
    assert looked_up == []  # not one by one
    t, _ = evidence._all()
    expected = ArrivalTimes()
    want = []
    for item in items:
        block = item.batch.blocks["uplink"]
        want += [real(expected, int(end), item) for end in block.offsets + block.spec.length]
        expected.add(item)
    assert t.tolist() == want


def test_the_log_looks_a_hand_overs_lines_up_at_once(monkeypatch):
    from assistant.session import Session
    items = _hand_overs(2)
    expected, want = ArrivalTimes(), []
    for item in items:
        block = item.batch.blocks["uplink"]
        want += [item.t + (expected.mono(int(end), item) - item.mono)
                 for end in block.offsets + block.spec.length]
        expected.add(item)
    looked_up = []
    real = ArrivalTimes.mono
    monkeypatch.setattr(ArrivalTimes, "mono", lambda self, end, item: looked_up.append(end)
                        or real(self, end, item))
    session = Session()
    session.ingest(items)
    # one at a time only for a read of a few lines (session/log.py FEW_LINES: numpy's own
    # cost is more than a few lines'); every bigger one at once
    from assistant.session.log import FEW_LINES
    sizes = [len(item.batch.blocks["uplink"]) if "uplink" in item.batch.blocks else 0
             for item in items]
    assert any(n > FEW_LINES for n in sizes)
    assert len(looked_up) <= sum(n for n in sizes if n <= FEW_LINES)
    assert [e.t for e in session.log.entries_since(0)] == pytest.approx(want)
