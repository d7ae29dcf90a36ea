"""CAN bridge input filter: what ReplaySettings.filter says it does at 1 Hz, measured."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from wlbfmu.canbridge.api import replay_log
from wlbfmu.canbridge.replay import ReplaySettings

from .can_helpers import DBC, MAPS, good, rig_db

#: Amplitude tolerance: the speed signal's DBC resolution is 0.05 rpm on a 20 rpm amplitude
#: (0.25 %), and sampling at 100 Hz moves a first-order lag's 1 Hz gain by < 0.1 % from the
#: continuous-time value.
GAIN_RTOL = 0.01


def _gain_at_1hz(bearing_fmu) -> float:
    db = rig_db()
    f, amp = 1.0, 20.0  # Hz, rpm
    t = 0.01 * np.arange(800)  # 8 s at 100 Hz
    frames = [x for tk in t for x in good(db, tk, speed=100.0 + amp * math.sin(2 * math.pi * f * tk))]
    r = replay_log(frames, DBC, bearing_fmu, MAPS)
    keep = r.t > 2.0  # past the filter's start-up (20 time constants)
    t, n = r.t[keep], r.speed[keep]
    basis = np.column_stack([np.sin(2 * math.pi * f * t), np.cos(2 * math.pi * f * t), np.ones_like(t)])
    a, b, _ = np.linalg.lstsq(basis, n, rcond=None)[0]
    return math.hypot(a, b) / amp


def test_the_filter_docstring_states_the_measured_1hz_gain(bearing_fmu):
    tau = ReplaySettings().filter
    analytic = 1.0 / math.hypot(1.0, 2 * math.pi * 1.0 * tau)  # first-order low-pass |H(j 2π f)|
    measured = _gain_at_1hz(bearing_fmu)
    assert measured == pytest.approx(analytic, rel=GAIN_RTOL)
    stated = re.search(r"1 Hz [^.]*?(\d\.\d+) of its amplitude", " ".join(ReplaySettings.__doc__.split()))
    assert stated is not None, "the docstring states the 1 Hz gain"
    assert float(stated.group(1)) == pytest.approx(measured, abs=0.005)  # stated to two decimals
