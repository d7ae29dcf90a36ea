"""Library plots draw on their own ``matplotlib.figure.Figure``: they leave the caller's backend and
pyplot's figure list alone, and still write the PNG."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: A plot with axes, lines and labels is well above this; an empty or failed file is below it.
MIN_PNG_BYTES = 5000


def test_no_backend_switch_or_pyplot_in_library_code():
    """No module of the packages calls matplotlib.use or imports pyplot (global state)."""
    bad = re.compile(r"matplotlib\.use\(|matplotlib\.pyplot|from matplotlib import pyplot")
    hits = [f"{p.relative_to(ROOT)}:{i}" for folder in ("solver", "wlbfmu", "fmus")
            for p in (ROOT / folder).rglob("*.py")
            for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if bad.search(line)]
    assert hits == []


def _map():
    from wlbfmu.sweep import Axis, MapSpec, StabilityMap

    loads = tuple(np.linspace(500.0, 8000.0, 6))
    mus = tuple(np.linspace(0.0, 0.4, 5))
    spec = MapSpec(axes=(Axis("mu", mus), Axis("load", loads)), speed=100.0)
    L, M = np.meshgrid(loads, mus)
    lam = 400.0 * M - 0.02 * L  # a made-up field that changes sign, for the λ_max = 0 line
    ok = np.ones(lam.shape, bool)
    ok[0, 0] = False
    z = np.zeros(lam.shape)
    return StabilityMap(spec, lam, z, z, z, z, z, ok, {(0, 0): "did not converge"})


def _scans():
    rpm = np.geomspace(10.0, 2000.0, 8)
    pts = [SimpleNamespace(speed=n * np.pi / 30, lambda_max=(50.0 - n,), contact_load=1e3 / n,
                           contact_stiffness=1e9 / n**2) for n in rpm]
    cross = SimpleNamespace(speed=50.0 * np.pi / 30)
    return [SimpleNamespace(points=pts, load=2025.0, friction=0.2, critical=[cross], liftoff=[cross])]


def _response():
    t = np.linspace(0.0, 0.1, 200)
    hist = np.column_stack([np.sin(50 * t), np.cos(50 * t), np.sin(80 * t)]) * 1e-3
    r = SimpleNamespace(t=t, velocity=hist, acceleration=hist * 50, lambda_max=-70.0, method="foh", dt=5e-4)
    return SimpleNamespace(response=r, point=SimpleNamespace(load=2500.0, speed=400 * np.pi / 30), mu=0.2,
                           excitation=SimpleNamespace(rms=1e-7))


def _ramps(accel: bool = False):
    t = np.linspace(0.0, 4.0, 100)
    res = {"time": t, "speed": 10 + 100 * t, "lambda_max": 50 - 30 * t, "v_xi": 1e-4 * np.sin(t)}
    if accel:
        res["a_xi"] = 1e-2 * np.cos(t)
    return {2500.0: res}


def _replay():
    t = np.linspace(0.0, 10.0, 50)
    return SimpleNamespace(t=t, speed=20 + 10 * t, load=np.full(t.size, 5120.0),
                           outputs={"lambda_max": 40 - 10 * t}, unstable_intervals=[[0.0, 4.0]],
                           gaps=[[6.0, 6.5]], not_watched=[], last_t=10.0)


def _plots(tmp: Path):
    from wlbfmu.canbridge.replay import write_plot
    from wlbfmu.demo import plot_ramps
    from wlbfmu.response import plot_response
    from wlbfmu.sweep import plot_map, plot_speed_sweep

    yield "map", lambda: plot_map(_map(), tmp)
    yield "speed sweep", lambda: [plot_speed_sweep(_scans(), tmp / "sweep.png")]
    yield "response", lambda: [plot_response(_response(), tmp / "response.png")]
    yield "demo ramps", lambda: [plot_ramps(_ramps(), tmp / "startup.png")]
    yield "ramps with acceleration", lambda: [plot_ramps(_ramps(accel=True), tmp / "startup_a.png", mu=0.2)]
    yield "replay", lambda: [write_plot(_replay(), tmp / "replay.png", "rig log")]


@pytest.fixture
def foreign_backend():
    """A backend that is not Agg, as a caller might have chosen: the plots must leave it."""
    before = matplotlib.get_backend()
    matplotlib.use("svg")
    yield "svg"
    matplotlib.use(before)


def test_plots_leave_the_backend_and_pyplot_alone(foreign_backend, tmp_path):
    import matplotlib.pyplot as plt

    open_before = plt.get_fignums()
    for name, draw in _plots(tmp_path):
        paths = draw()
        assert paths, name
        for path in paths:
            data = Path(path).read_bytes()
            assert data.startswith(PNG_MAGIC), name
            assert len(data) > MIN_PNG_BYTES, name
        assert matplotlib.get_backend().lower() == foreign_backend, name
        assert plt.get_fignums() == open_before, name
