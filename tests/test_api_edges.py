"""The Python API at the edges of its input: wrong objects, Booleans for numbers, empty lists and
the units of the messages. Each case failed deep inside (AttributeError, a bare ValueError,
NaN coefficients) or returned something silently; now each is an InputError naming the
parameter."""

from __future__ import annotations

import math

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
