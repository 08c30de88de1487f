"""verify's median: np.median's answer without np.median's first-call import of numpy.ma
(a ~140 ms stall when the window's health badges first read the battery)."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from assistant.verify.checks import median


@given(st.lists(st.floats(allow_nan=True, allow_infinity=False, width=32), min_size=1,
                max_size=60))
def test_the_median_is_numpys(values):
    want = float(np.median(np.array(values, dtype=float)))
    got = median(values)
    assert (math.isnan(want) and math.isnan(got)) or got == want


def test_an_empty_series_has_no_median():
    assert math.isnan(median([]))


def test_the_live_health_judging_imports_no_numpy_ma():
    """The badges' whole judging of a live stream, in a fresh interpreter: numpy.ma is not
    imported (np.median imports it on its first call)."""
    code = r"""
import sys
from types import SimpleNamespace
from assistant.sim.chassis import Chassis
from assistant.protocol import StreamParser
from assistant.link.core import Received
from assistant.verify.live import LiveHealth
health = LiveHealth()
parser = StreamParser()
chassis = Chassis()
t = 0.0
for i in range(200):
    data = chassis.advance_to(t) if hasattr(chassis, "advance_to") else b""
    t += 0.05
    if data:
        health.add([Received(1000.0 + t, t, parser.offset, data, parser.feed(data))])
results = health.evaluate(t)
assert any(r.verdict != "n/a" for r in results.values()), results
print("numpy.ma" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "False"
