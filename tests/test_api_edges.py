"""The Python API at the edges of its input: wrong objects, Booleans for numbers, empty lists and
the units of the messages. Each case failed deep inside (AttributeError, a bare ValueError,
NaN coefficients) or returned something silently; now each is an InputError naming the
parameter."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wlbfmu
from solver import OperatingPoint, solve_film, solve_point
from solver.coefficients import film_coefficients
from solver.errors import InputError
from wlbfmu import sweep as sw

COARSE = ["grid.n_theta=48", "grid.n_axial=13"]


@pytest.fixture(scope="module")
def bearing():
    return wlbfmu.load_config(overrides=COARSE)


@pytest.mark.parametrize(("call", "named"), [
    (lambda b: wlbfmu.operating_point(2500.0, 100.0, "rig"), "bearing"),
    (lambda b: wlbfmu.operating_point(True, 100.0, b), "load"),
    (lambda b: solve_point(b, (2500.0, 10.0)), "op"),
    (lambda b: solve_point("rig", OperatingPoint.from_rpm(2500.0, 10.0)), "bearing"),
    (lambda b: __import__("wlbfmu.point").point.operating_point_modes(None), "result"),
    (lambda b: wlbfmu.point_to_dict(None), "result"),
    (lambda b: sw.speed_sweep(b, [], [10.0, 100.0], 0.2), "loads"),
    (lambda b: sw.speed_sweep(b, 2500.0, [10.0, 100.0], 0.2), "loads"),
    (lambda b: sw.speed_sweep(b, [2500.0], [100.0], 0.2), "speeds_rpm"),
    (lambda b: sw.speed_sweep(None, [2500.0], [10.0, 100.0], 0.2), "bearing"),
    (lambda b: sw.parse_axis(None), "axis"),
    (lambda b: sw.parse_axis("load:1:inf:3"), "axis"),
    (lambda b: sw.MapSpec(axes=("load:500:800:2",)), "axes"),
    (lambda b: wlbfmu.load_config(5), "preset"),
    (lambda b: wlbfmu.load_config(overrides=None), "overrides"),
    (lambda b: wlbfmu.load_config(overrides=[("grid.n_theta", 64)]), "KEY=VALUE string"),
    (lambda b: wlbfmu.load_config(overrides={5: 1}), "5"),
    # NumPy's Booleans (np.True_: its type is named "bool" under NumPy 2) passed as numbers
    (lambda b: wlbfmu.operating_point(np.True_, 400.0, b), "Boolean"),
    (lambda b: sw.MapSpec(axes=(sw.parse_axis("load:500:800:2"),), load=np.True_), "Boolean"),
    # an axis' values and key: raw TypeError, AttributeError, "truth value ... ambiguous"
    (lambda b: sw.Axis("load", ("a", "b")), "load"),
    (lambda b: sw.Axis("load", (None,)), "load"),
    (lambda b: sw.Axis("load", (True, 2000.0)), "Boolean"),
    (lambda b: sw.Axis(5, (1.0,)), "axis key"),
    (lambda b: sw.Axis("load", 2500.0), "sequence"),
    (lambda b: sw.parse_values(5), "values"),
    # an axis beyond the point solve's range, named in its own unit before any solve
    (lambda b: sw.Axis("speed", (100.0, 2e6)), "r/min"),
    (lambda b: sw.Axis("mu", (0.1, 5.0)), "mu"),
    # the worker count: 2.7 ran 2 workers, True one; None and "two" were a bare TypeError
    (lambda b: sw.executor(2.7).__enter__(), "workers"),
    (lambda b: sw.executor(True).__enter__(), "workers"),
    (lambda b: sw.executor(None).__enter__(), "workers"),
    (lambda b: sw.executor("two").__enter__(), "workers"),
    (lambda b: sw.speed_sweep(b, [2500.0], [200.0, 100.0], 0.2), "speeds_rpm"),
])
def test_wrong_object_is_an_input_error_naming_the_parameter(bearing, call, named: str) -> None:
    with pytest.raises(InputError) as info:
        call(bearing)
    assert named in str(info.value)


@pytest.mark.parametrize(("call", "unit"), [
    (lambda b: sw.speed_sweep(b, [2500.0], [math.nan, 100.0], 0.2), "r/min"),
    (lambda b: sw.MapSpec(axes=(sw.parse_axis("load:500:800:2"),), speed=math.nan), "r/min"),
])
def test_messages_speak_the_units_given(bearing, call, unit: str) -> None:
    """Speeds given in r/min were reported in rad/s, converted before the check."""
    with pytest.raises(InputError) as info:
        call(bearing)
    assert unit in str(info.value)
    assert "rad/s" not in str(info.value)


def test_axes_and_map_specs_hold_floats() -> None:
    """NumPy values of a configuration axis were written back as 'np.float64(1e-06)', which the
    configuration refused; a load given as "2500" reached the plot's number formats as a string;
    overrides as a dict (as load_config takes them) failed at the solve."""
    axis = sw.Axis("surface.roughness", np.linspace(1e-6, 2e-6, 3))
    assert axis.values == (1e-6, 1.5e-6, 2e-6)
    assert all(type(v) is float for v in axis.values)
    spec = sw.MapSpec(axes=(axis,), load="2500", overrides={"grid.n_theta": 48})
    assert spec.load == 2500.0
    assert type(spec.load) is float
    assert spec.overrides == ("grid.n_theta=48",)
    from wlbfmu.maps import _bearing

    bearing = _bearing(spec, {"surface.roughness": np.float64(1.5e-6)})
    assert bearing.surface.roughness == 1.5e-6
    assert bearing.grid.n_theta == 48


def test_free_bounds_of_numpy_numbers() -> None:
    """Written back as their repr, NumPy bounds were refused as outside the key's range."""
    from wlbfmu.calibrate_targets import parse_free

    (free,) = parse_free([("surface.asperity_density", np.float64(3e8), np.float64(5e9))])
    assert (free.lo, free.hi) == (3e8, 5e9)
    with pytest.raises(InputError, match="free"):
        parse_free([("surface.asperity_density", "x", 5e9)])
    with pytest.raises(InputError, match="free"):
        parse_free([("surface.asperity_density", 3e8)])


def test_map_spec_takes_one_override_string() -> None:
    """A string was iterated character by character ("override 'g' is not KEY=VALUE")."""
    spec = sw.MapSpec(axes=(sw.parse_axis("load:500:800:2"),), overrides="grid.n_theta=64")
    assert spec.overrides == ("grid.n_theta=64",)


@pytest.mark.parametrize(("position", "velocity", "named"), [
    ([1e-5, 0.0, 0.0], (0.0, 0.0), "position"),
    (1e-5, (0.0, 0.0), "position"),
    ([1e-5, 0.0], (0.0,), "velocity"),
])
def test_film_position_of_the_wrong_size(bearing, position, velocity, named: str) -> None:
    """A bare ValueError "cannot reshape array of size 3 into shape (2,)"."""
    with pytest.raises(InputError, match=named):
        solve_film(bearing, position, 10.0, velocity)


@pytest.mark.parametrize("step", [0.0, -1.0, 10.0, math.nan])
def test_finite_difference_step_out_of_range(bearing, step: float) -> None:
    """step = 0 gave NaN coefficients with only a warning; -1 and 10 a misleading convergence error."""
    from solver import solve_equilibrium

    _eq, st = solve_equilibrium(bearing, OperatingPoint.from_rpm(2500.0, 400.0))
    with pytest.raises(InputError, match="step"):
        film_coefficients(st, "fd", step=step)
