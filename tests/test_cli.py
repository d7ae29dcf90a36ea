"""Command line: exit codes, one-line errors, JSON and human output."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from wlbfmu.cli import main
from wlbfmu.config import config_to_dict, load_config

#: Exit status of an input error / a solve that did not converge.
EXIT_INPUT, EXIT_CONVERGENCE = 2, 3
#: A coarse grid keeps the solver-backed tests quick.
COARSE = ["--set", "grid.n_theta=48", "--set", "grid.n_axial=13"]
#: Keys that ``wlbfmu point --json`` must print.
POINT_KEYS = {
    "load", "speed_rpm", "eccentricity", "attitude_deg", "h_min", "contact_load", "contact_fraction",
    "max_contact_pressure", "max_film_pressure", "film_force", "k", "b", "k_c", "regime", "converged",
    "iterations", "reynolds_iterations", "residual", "seconds", "units",
}
#: The paper's Table 3 case, the defaults of ``wlbfmu point``.
DEFAULT_LOAD, DEFAULT_SPEED = 2500.0, 400.0
ROOT = Path(__file__).resolve().parents[1]


def _has_solver() -> bool:
    try:
        from solver import solve_point  # noqa: F401
    except ImportError:
        return False
    return True


needs_solver = pytest.mark.skipif(not _has_solver(), reason="solver.solve_point not available yet")


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--load", "-5"], "load"),
        (["--load", "nan"], "load"),
        (["--speed", "nan"], "speed"),
        (["--set", "geometry.clearance=0"], "geometry.clearance"),
        (["--set", "grid.n_theta=3"], "grid.n_theta"),
        (["--set", "nosuch.key=1"], "nosuch.key"),
        (["--set", "grid.n_theta=many"], "grid.n_theta"),
        (["--preset", "nosuch"], "nosuch"),
        (["--config", "/nonexistent/b.toml"], "/nonexistent/b.toml"),
    ],
)
def test_bad_input_is_one_line_exit_2(
    args: list[str], named: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["point", *args]) == EXIT_INPUT
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("wlbfmu: error: ")
    assert named in lines[0]
    assert "Traceback" not in err


def test_range_is_in_message(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["point", "--load", "-5"]) == EXIT_INPUT
    assert "(0, 1e+08] N" in capsys.readouterr().err


def test_usage_error_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["point", "--load", "abc"]) == EXIT_INPUT
    assert "--load" in capsys.readouterr().err
    assert main([]) == EXIT_INPUT


def test_help_exit_0(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["point", "--help"]) == 0
    assert "--load" in capsys.readouterr().out


def test_config_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["config", "--preset", "rig", "--set", "friction.mu=0.298", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["config"]["dynamics.friction"] == 0.298
    assert data["config"]["geometry.radius"] == 0.04
    assert data["units"]["geometry.radius"] == "m"
    assert data["units"]["grooves.width_deg"] == "deg"


def test_config_output_is_reusable_toml(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["config", "--preset", "rig", "--set", "grid.n_theta=80"]) == 0
    path = tmp_path / "resolved.toml"
    path.write_text(capsys.readouterr().out)
    assert tomllib.loads(path.read_text())["geometry"]["radius"] == 0.04
    expected = config_to_dict(load_config("rig", overrides=["grid.n_theta=80"]))
    again = config_to_dict(load_config(config=path))
    for key, value in expected.items():
        assert again[key] == (pytest.approx(value, rel=1e-12) if isinstance(value, float) else value), key


def test_config_bad_key_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["config", "--set", "geometry.clerance=1e-4"]) == EXIT_INPUT
    assert "geometry.clearance" in capsys.readouterr().err


@needs_solver
def test_point_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["point", "--json", *COARSE]) == 0
    data = json.loads(capsys.readouterr().out)  # exactly one JSON document
    assert set(data) == POINT_KEYS
    assert data["converged"] is True
    assert data["load"] == DEFAULT_LOAD
    assert data["speed_rpm"] == pytest.approx(DEFAULT_SPEED, rel=1e-12)
    assert len(data["film_force"]) == 2
    assert [len(row) for row in data["k"]] == [2, 2]
    assert [len(row) for row in data["b"]] == [2, 2]
    assert data["regime"] in {"hydrodynamic", "mixed", "boundary"}
    assert set(data["units"]) <= POINT_KEYS
    assert data["units"]["k"] == "N/m"


@needs_solver
def test_point_human(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["point", *COARSE]) == 0
    out = capsys.readouterr().out
    for word in ("eccentricity", "attitude", "h_min", "um", "regime", "k [N/m]", "b [N*s/m]", "k_c"):
        assert word in out


@needs_solver
def test_no_convergence_exit_3(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["point", "--json", *COARSE, "--set", "tolerances.max_equilibrium_iterations=1"]
    assert main(args) == EXIT_CONVERGENCE
    out, err = capsys.readouterr()
    assert out == ""
    assert len(err.strip().splitlines()) == 1
    assert err.startswith("wlbfmu: error: ")
    assert "iterations=1" in err


def test_console_script_help() -> None:
    script = Path(sys.executable).with_name("wlbfmu")
    exe = str(script) if script.exists() else shutil.which("wlbfmu")
    if exe is None:
        pytest.skip("console script wlbfmu is not installed")
    proc = subprocess.run([exe, "point", "--help"], capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "--load" in proc.stdout


def test_python_m_wlbfmu() -> None:
    proc = subprocess.run([sys.executable, "-m", "wlbfmu", "config", "--json"], capture_output=True,
                          text=True, timeout=120, check=False, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["config"]["grid.n_theta"] == 160
