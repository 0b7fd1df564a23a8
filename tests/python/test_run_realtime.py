"""Real-time figures of a paced run (sil/run.py realtime_figures), against hand-computed values."""
from __future__ import annotations

import numpy as np
import pytest

from sil import run


def test_realtime_figures_from_slot_latencies():
    """Latency is counted from each frame's slot start: 10 ms is on time, 40 ms misses its slot
    by 6.7 ms, 80 ms is also past the next slot (the backlog exceeded one frame)."""
    period = 1.0 / 30.0
    f = run.realtime_figures(np.array([0.010, 0.040, 0.080, 0.010]), period)
    assert f["missed_slots"] == 2 and f["frames_backlog_over_1"] == 1 and f["missed_slot_frames"] == [1, 2]
    assert f["worst_late_ms"] == pytest.approx(80.0 - 1e3 * period)
    assert f["latency_max_ms"] == pytest.approx(80.0)
    assert f["latency_p50_ms"] == pytest.approx(25.0)
    assert f["margin_p50_ms"] == pytest.approx(1e3 * period - 25.0)
    ok = run.realtime_figures(np.full(5, 0.020), period)
    assert ok["missed_slots"] == 0 and ok["worst_late_ms"] == 0.0 and ok["frames_backlog_over_1"] == 0
