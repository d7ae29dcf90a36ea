"""Command line: exit codes, one-line errors, JSON and human output."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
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
    "mu", "eigenvalues", "lambda_max", "frequency_hz", "stable", "viscous_friction", "notes",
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
    assert data["mu"] == 0.2  # the configuration's friction.mu [A] (docs/model.md §3.5 of the paper)
    assert len(data["eigenvalues"]) == 6
    assert all(len(e) == 2 for e in data["eigenvalues"])
    assert data["lambda_max"] == max(e[0] for e in data["eigenvalues"])
    assert data["stable"] is (data["lambda_max"] <= 0)


@needs_solver
def test_point_mu_option_changes_only_the_eigen_analysis(capsys: pytest.CaptureFixture[str]) -> None:
    runs = []
    for mu in ("0.0", "0.4"):
        assert main(["point", "--json", "--load", "6000", "--mu", mu, *COARSE]) == 0
        runs.append(json.loads(capsys.readouterr().out))
    assert runs[0]["k_c"] == runs[1]["k_c"]
    assert runs[1]["lambda_max"] > runs[0]["lambda_max"]  # more friction, less stable (docs/model.md §11)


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


TABLE3_COEFFS = ROOT / "examples" / "table3_coeffs.json"


@pytest.mark.parametrize(("mu", "phi", "stable", "lam"), [
    ("0.3", "0", False, 29.4),  # Eq. 40 (docs/model.md §7 fits φ = 0°)
    ("0.05", "5", True, -71.2),  # Eq. 39's slow pair is −86.5 ± 26.9j; λ_max is the bush mode here
])
def test_eig_on_table3(mu, phi, stable, lam, capsys: pytest.CaptureFixture[str]) -> None:
    # Eq. 39–40 are eigenvalues of Eq. 31's K: reproduced with that bush row, within 10 %
    assert main(["eig", "--coeffs", str(TABLE3_COEFFS), "--mu", mu, "--phi-deg", phi, "--json",
                 "--set", "dynamics.bush_coupling=eq31"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["stable"] is stable
    assert data["bush_coupling"] == "eq31"
    assert data["lambda_max"] == pytest.approx(lam, rel=0.10)
    # the default (passive) bush row keeps the paper's verdicts
    assert main(["eig", "--coeffs", str(TABLE3_COEFFS), "--mu", mu, "--phi-deg", phi, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["bush_coupling"] == "passive"
    assert data["stable"] is stable


def test_eig_human(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eig", "--coeffs", str(TABLE3_COEFFS), "--mu", "0.3"]) == 0
    out = capsys.readouterr().out
    assert "UNSTABLE" in out
    assert "1/s" in out


@pytest.mark.parametrize(("content", "named"), [
    ("{not json", "valid JSON"),
    ('{"k": [[1, 2], [3, 4]], "k_c": 1, "attitude_deg": 0}', "b"),
    ('{"k": [[1, 2]], "b": [[1, 0], [0, 1]], "k_c": 1, "attitude_deg": 0}', "2x2"),
    ('{"k": [[1, 0], [0, 1]], "b": [[1, 0], [0, 1]], "attitude_deg": 0}', "k_c"),
])
def test_eig_bad_file_names_the_key(tmp_path: Path, content: str, named: str,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "c.json"
    f.write_text(content)
    assert main(["eig", "--coeffs", str(f)]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert named in err


@needs_solver
def test_map_writes_csv_and_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["map", "--x", "load:2000:6000:2", "--y", "mu:0:0.4:2", "--speed", "400", "--out",
            str(tmp_path), "--json", *COARSE]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["points"] == 4
    assert data["failed"] == []
    rows = (tmp_path / "map.csv").read_text().splitlines()
    assert rows[0].startswith("mu,load_n,lambda_max_1_per_s")
    assert len(rows) == 5
    assert (tmp_path / "map.png").stat().st_size > 1000


def test_map_bad_axis_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "--x", "load:1:2", "--y", "mu:0:1:2", "--out", str(tmp_path)]) == EXIT_INPUT
    assert "KEY:START:STOP:N" in capsys.readouterr().err


@needs_solver
def test_sweep_speed_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["sweep", "speed", "--from", "20", "--to", "2000", "--points", "6", "--load", "2025,4050",
            "--mu", "0.2", "--out", str(tmp_path), "--json", *COARSE]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["loads"] == [2025.0, 4050.0]
    assert len(data["critical_speed_rpm"]) == len(data["liftoff_speed_rpm"]) == 2
    lift = data["liftoff_speed_rpm"]
    assert all(isinstance(v, float) for v in lift)
    assert lift[1] > lift[0]  # a higher load lifts off later (docs/model.md §11)
    assert (tmp_path / "speed_sweep.csv").exists()
    assert (tmp_path / "speed_sweep.png").exists()


def test_sweep_speed_bad_load_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "speed", "--load", "2025,x"]) == EXIT_INPUT
    assert "--load" in capsys.readouterr().err


@needs_solver
def test_simulate_writes_histories(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["simulate", "--time", "0.05", "--mu", "0.3", "--out", str(tmp_path), "--json", *COARSE]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["success"] is True
    assert data["steps"] == 50_000  # 0.05 s at the default 1 µs
    rows = (tmp_path / "response.csv").read_text().splitlines()
    assert rows[0].split(",")[:3] == ["t_s", "q_m", "x_xi_m"]
    assert len(rows) == 1 + 501  # 10 kHz samples over [0, 0.05] s, both ends
    assert (tmp_path / "response.png").stat().st_size > 1000


def test_simulate_bad_time_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--time", "-1", "--out", str(tmp_path), *COARSE]) == EXIT_INPUT
    assert "--time" in capsys.readouterr().err  # the option, not the library's "duration"


def test_demo_quick_writes_the_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`wlbfmu demo --quick`: two coarse FMUs (Table 1 and rig), short ramps through the Table 1
    FMU, the rig log through the rig FMU, report and summary."""
    from wlbfmu.canbridge.replay import ReplaySettings
    from wlbfmu.fmu.runner import FmuRunner

    from .can_helpers import rig_make_log

    ml = rig_make_log()

    assert main(["demo", "--quick", "--out", str(tmp_path), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert {name: f["built"] for name, f in s["fmus"].items()} == {"WlbfmuBearing": True, "WlbfmuRig": True}
    assert set(s["startup"]) == {"2025", "4050", "6000"}
    assert s["startup"]["6000"]["lambda_max_range"][1] > 0  # unstable at start-up speed
    # the log goes through the rig bearing: Table 4's geometry (examples/rig/make_log.py's R_B and
    # W = p · 2 R_B L), on a table over the rig's range, 0.05–0.35 MPa × 5–250 r/min
    with FmuRunner(tmp_path / "WlbfmuRig.fmu") as rig:
        assert rig.meta["geometry"]["radius"] == pytest.approx(ml.R_B)
        assert rig.area * 0.2e6 == pytest.approx(ml.load_from_pressure(0.2))
        with np.load(Path(rig.unzip) / "resources" / "wlbfmu_table.npz") as z:
            loads, speeds = z["loads"], z["speeds"] * 30 / np.pi
    np.testing.assert_allclose([loads[0], loads[-1]], ml.load_from_pressure(np.array([0.05, 0.35])))
    np.testing.assert_allclose([speeds[0], speeds[-1]], [5.0, 250.0])
    rep = s["replay"]
    assert rep["fmu"] == "WlbfmuRig"
    # nothing out of the rig table: the only stretch not watched is the injected bus-off
    start, end = ml.INJECTED["bus_off"]["start_s"], ml.INJECTED["bus_off"]["end_s"]
    (gap,) = rep["not_watched"]
    assert gap["reason"] == "missing_input"
    # from input_timeout after the last frame before the bus-off to the first frame after it
    assert start < gap["start"] < gap["end"] == pytest.approx(end, abs=ReplaySettings().step + 1e-9)
    report = (tmp_path / "report.md").read_text()
    assert "![start-up](startup.png)" in report
    assert "![replay](replay.png)" in report
    assert "`WlbfmuRig.fmu`: the rig bearing" in report
    assert "coarse" in report
    # a second run reuses both FMUs in the folder
    assert main(["demo", "--quick", "--out", str(tmp_path), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert not any(f["built"] for f in again["fmus"].values())


def test_blas_threads_default_to_one_and_the_users_setting_stays(monkeypatch, capsys):
    """Each worker of --workers N is a process: the CLI asks BLAS for one thread each (unless the
    user set a count), set before the subcommand imports NumPy (measured: the default FMU table,
    2 workers, 118.6 s with OpenBLAS's own thread count, 30.0 s with one)."""
    from wlbfmu.cli import BLAS_THREAD_VARS

    for var in BLAS_THREAD_VARS:
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("MKL_NUM_THREADS", "3")
    assert main(["config"]) == 0
    capsys.readouterr()
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1"
    assert os.environ["OMP_NUM_THREADS"] == "1"
    assert os.environ["MKL_NUM_THREADS"] == "3"
