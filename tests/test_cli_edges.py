"""Command line at the edges of its input: files it cannot read or write, requests too large to
hold, loads too light for the start's root search, runs in which nothing converged, and a
bearing at rest. Each case was a traceback, a silent result or a verdict of rounding error."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from solver.stability import modes
from wlbfmu.cli import main

#: Exit status of an input error / a run that failed.
EXIT_INPUT, EXIT_CONVERGENCE = 2, 3
#: A coarse grid keeps the solver-backed tests quick.
COARSE = ["--set", "grid.n_theta=48", "--set", "grid.n_axial=13"]


def _one_line_error(err: str, named: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("wlbfmu: error: ")
    assert named in lines[0]


def test_config_that_is_not_utf8_is_an_input_error(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "binary.toml"
    bad.write_bytes(b"\xff\xfe\x00garbage")
    assert main(["config", "--config", str(bad)]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "UTF-8")
    assert main(["calibrate", str(bad), "--out", str(tmp_path / "cal")]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "UTF-8")


@pytest.mark.parametrize("command", [
    ["build", "--loads", "500:8000:2", "--speeds", "10:2000:2"],
    ["simulate", "--time", "0.01"],
    ["demo", "--quick"],
])
def test_out_below_a_file_is_refused_before_any_work(command: list[str], tmp_path: Path, capsys) -> None:
    blocker = tmp_path / "afile"
    blocker.write_text("")
    # ``build`` solved its whole table before it reached the folder; now nothing is solved (the
    # error comes at once, and no table file appears).
    assert main([*command, "--out", str(blocker / "sub")]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "--out")
    assert not any(tmp_path.rglob("*.npz"))


@pytest.mark.parametrize("address", ["foo", "http://localhost:8786", "tcp://127.0.0.1"])
def test_malformed_scheduler_address_is_an_input_error(address: str, tmp_path: Path, capsys) -> None:
    assert main(["map", *COARSE, "--x", "load:500:1000:2", "--y", "mu:0:0.4:2",
                 "--out", str(tmp_path), "--scheduler", address]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "tcp://HOST:PORT")


def test_map_too_large_to_hold_is_an_input_error(tmp_path: Path, capsys) -> None:
    assert main(["map", "--x", "load:500:8000:100000", "--y", "mu:0:0.4:100000",
                 "--out", str(tmp_path)]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "at most 1e+06")


def test_map_over_an_integer_key(tmp_path: Path, capsys) -> None:
    """The axis's values are floats; an integer key refused "4.0" at every point."""
    assert main(["map", *COARSE, "--x", "grooves.count:4:8:2", "--y", "mu:0:0.4:2",
                 "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["failed"] == []


def test_map_where_no_point_converges_is_a_failed_run(tmp_path: Path, capsys) -> None:
    assert main(["map", *COARSE, "--set", "tolerances.max_equilibrium_iterations=1",
                 "--x", "load:2000:3000:2", "--y", "mu:0:0.4:2", "--out", str(tmp_path)]) == EXIT_CONVERGENCE
    assert "no point of the map converged" in capsys.readouterr().err
    assert (tmp_path / "map.csv").exists()  # the failures and their messages are kept


def test_sweep_where_no_point_converges_is_a_failed_run(tmp_path: Path, capsys) -> None:
    """It crashed in the plot (a log axis of NaN)."""
    assert main(["sweep", "speed", *COARSE, "--set", "tolerances.max_equilibrium_iterations=1",
                 "--from", "10", "--to", "2000", "--load", "2500", "--points", "3",
                 "--out", str(tmp_path)]) == EXIT_CONVERGENCE
    _one_line_error(capsys.readouterr().err, "no point converged")


@pytest.mark.parametrize("load", [1e-4, 1e-7])
def test_load_lighter_than_the_start_search_converges(load: float, capsys) -> None:
    """The short-bearing start's root search began at ε = 1e-6, which already carries 1e-4 N."""
    assert main(["point", *COARSE, "--load", str(load), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["converged"]
    # The film alone carries the load, along the load line (the balance's own tolerance).
    assert d["film_force"][0] == pytest.approx(-load, rel=1e-3)


@pytest.mark.filterwarnings("error::RuntimeWarning")  # matplotlib's log axis overflowed as it drew
def test_simulate_that_overflows_still_prints_strict_json(tmp_path: Path, capsys) -> None:
    """An unstable run's last finite samples reach 1e300; their squares overflowed to inf in the
    RMS, and ``--json`` refused to print inf."""
    assert main(["simulate", *COARSE, "--load", "8000", "--speed", "400", "--mu", "2", "--time", "40",
                 "--dt", "1e-4", "--rate", "100", "--out", str(tmp_path), "--json"]) == EXIT_CONVERGENCE
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert not d["success"]
    assert all(math.isfinite(v) for v in d["rms_velocity"] + d["rms_acceleration"])
    # exit 3 with its line on stderr, as every failed run has (it had none)
    _one_line_error(cap.err, "did not complete")


@pytest.mark.parametrize(("extra", "named"), [
    (["--rate", "1", "--time", "0.5"], "--rate"),  # was "every = 1000000", after the point solve
    (["--dt", "1e-2", "--time", "0.005"], "--dt"),  # its bound pointed the wrong way
    (["--time", "0"], "--time"),  # was "excitation.duration"
    (["--mu", "3"], "--mu"),
])
def test_simulate_errors_name_its_options(extra: list[str], named: str, tmp_path: Path, capsys) -> None:
    assert main(["simulate", *COARSE, "--load", "1000", "--speed", "50", *extra, "--out", str(tmp_path)]) \
        == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, named)


def test_simulate_longer_than_memory_is_an_input_error(tmp_path: Path, capsys) -> None:
    """1000 s at 1 µs are 1e9 steps: 16 GB of step grid, out of memory with a traceback."""
    assert main(["simulate", *COARSE, "--time", "1000", "--out", str(tmp_path)]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "dt")


def test_free_coordinate_gives_an_exact_double_zero() -> None:
    """A coordinate no force depends on (here the second, driven by the first but not acting
    back) has τ = 0 twice; the others are those of the system without it (block-triangular)."""
    M = np.diag([2.0, 1.0, 3.0])
    K = np.array([[5e9, 0.0, 1e9], [1e9, 0.0, 2e9], [1e9, 0.0, 4e9]])
    C = np.array([[1e4, 0.0, 0.0], [3e3, 0.0, 0.0], [0.0, 0.0, 2e4]])
    tau = modes(M, C, K).eigenvalues
    assert np.count_nonzero(tau == 0.0) == 2
    keep = [0, 2]
    reduced = modes(M[np.ix_(keep, keep)], C[np.ix_(keep, keep)], K[np.ix_(keep, keep)]).eigenvalues
    np.testing.assert_allclose(np.sort_complex(tau[tau != 0.0]), np.sort_complex(reduced), rtol=1e-12)


@pytest.mark.parametrize("mu", ["0", "0.2"])
def test_bearing_at_rest_is_not_unstable_by_rounding(mu: str, capsys) -> None:
    """At n = 0 nothing resists the journal along the bore; the dense solver's ±6.4e-5 1/s
    (μ_c = 0.2) and +1.7e-16 1/s (μ_c = 0) read as UNSTABLE."""
    assert main(["point", *COARSE, "--speed", "0", "--mu", mu, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["lambda_max"] == 0.0
    assert d["stable"]


def test_simulate_at_rest_agrees_with_point(tmp_path: Path, capsys) -> None:
    """``simulate`` took λ_max from the dense eigenvalues of its state matrix: +1.1e-15 1/s and
    "UNSTABLE" at W = 1000 N, n = 0, where ``point`` says 0, stable."""
    assert main(["simulate", *COARSE, "--load", "1000", "--speed", "0", "--time", "0.01",
                 "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["lambda_max"] == 0.0
    assert d["stable"]


def test_demo_refuses_no_workers_before_it_starts(tmp_path: Path, capsys) -> None:
    assert main(["demo", "--quick", "--workers", "0", "--out", str(tmp_path)]) == EXIT_INPUT
    out, err = capsys.readouterr()
    assert out == ""  # "1/5 building ..." was printed first
    _one_line_error(err, "--workers")


def test_one_key_twice_in_a_file_under_two_names(tmp_path: Path, capsys) -> None:
    """friction.mu is an alias of dynamics.friction; the second silently won."""
    path = tmp_path / "twice.toml"
    path.write_text("[friction]\nmu = 0.3\n[dynamics]\nfriction = 0.1\n")
    assert main(["config", "--config", str(path)]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "give it once")


def test_roughness_above_the_clearance_is_refused(capsys) -> None:
    assert main(["point", "--set", "surface.roughness=5e-4"]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "< geometry.clearance")


def test_degree_key_errors_show_the_typed_value(capsys) -> None:
    """30° went to radians and back as 29.999999999999996, the pitch as 30.0001."""
    assert main(["point", "--set", "grooves.count=12", "--set", "grooves.width_deg=30"]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert "= 30.0 is invalid" in err
    assert "pitch 30 deg" in err


@pytest.mark.parametrize(("k", "attitude", "named"), [
    ([[True, 0], [0, 1e8]], 5.0, "k"),
    ([[1e308, 0], [0, 1e8]], 5.0, "k"),
    ([[1e8, 0], [0, 1e8]], 500.0, "attitude_deg"),
])
def test_eig_coefficients_out_of_range(k, attitude: float, named: str, tmp_path: Path, capsys) -> None:
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"k": k, "b": [[1e5, 0], [0, 1e5]], "k_c": 1e8, "attitude_deg": attitude}))
    assert main(["eig", "--coeffs", str(path)]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, named)


def test_replay_out_below_a_file_is_refused_before_the_replay(tmp_path: Path, capsys) -> None:
    blocker = tmp_path / "afile"
    blocker.write_text("")
    root = Path(__file__).resolve().parents[1] / "examples" / "rig"
    assert main(["replay", str(root / "rig_log.blf"), "--dbc", str(root / "rig.dbc"),
                 "--fmu", str(tmp_path / "none.fmu"), "--out", str(blocker), "--quiet"]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "--out")


def test_mass_so_small_that_the_eigen_problem_overflows(capsys) -> None:
    """1e-300 kg is inside the key's range, and M⁻¹K overflowed into a LinAlgError traceback."""
    assert main(["point", *COARSE, "--set", "dynamics.bush_mass=1e-300"]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "dynamics.bush_mass")


def test_more_workers_than_the_machine_can_run_is_an_input_error(tmp_path: Path, capsys) -> None:
    """--workers 100000 forked until the machine stalled."""
    assert main(["map", *COARSE, "--x", "load:500:1000:2", "--y", "mu:0:0.4:2", "--out", str(tmp_path),
                 "--workers", "100000"]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "cores here")


def test_ctrl_c_is_a_line_and_status_130(monkeypatch, capsys) -> None:
    """Ctrl-C printed a KeyboardInterrupt traceback."""
    import wlbfmu.cli.point as point_cmd

    def interrupted(_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(point_cmd, "run", interrupted)
    assert main(["point"]) == 130
    assert capsys.readouterr().err.strip() == "wlbfmu: interrupted"


@pytest.mark.parametrize("command", [
    ["build", "--loads", "500:8000:16", "--speeds", "10:2000:1000000000"],
    ["sweep", "speed", "--points", "100000000", "--load", "2500", "--from", "10", "--to", "2000"],
])
def test_tables_and_sweeps_too_large_to_hold(command: list[str], tmp_path: Path, capsys) -> None:
    """1.6e10 table nodes took 15.7 GB before the first solve; 1e8 sweep speeds 1.6 GB in 10 s."""
    out = ["--out", str(tmp_path)] if command[0] == "build" else []
    assert main([*command, *out]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "at most" if command[0] == "build" else "--points")


@pytest.mark.slow
def test_sigterm_stops_the_workers_with_a_line_and_status_143(tmp_path: Path) -> None:
    """SIGTERM ended the process at once: no line, and the --workers processes left orphaned
    (still running a minute later). The run is its own process group: none of it may be left."""
    import os
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "wlbfmu", "map", *COARSE, "--x", "load:500:8000:30",
                             "--y", "speed:10:2000:30", "--workers", "2", "--out", str(tmp_path)],
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    time.sleep(WORKERS_STARTED_S)
    proc.send_signal(signal.SIGTERM)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert err.strip().endswith("wlbfmu: terminated")
    time.sleep(1.0)
    with pytest.raises(ProcessLookupError):  # no process of the run's group is left
        os.killpg(proc.pid, 0)


@pytest.mark.slow
def test_ctrl_c_cancels_the_queued_work(tmp_path: Path) -> None:
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it) with --workers 2: the
    pool's exit waited for every queued task, so a 60 × 60 map ran on to its end (37 s)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "wlbfmu", "map", *COARSE, "--x", "load:500:8000:60",
                             "--y", "speed:10:2000:60", "--workers", "2", "--out", str(tmp_path)],
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    time.sleep(WORKERS_STARTED_S)
    sent = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    _out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    # the tasks already running may finish (a coarse point takes well under a second)
    assert time.monotonic() - sent < CANCEL_WITHIN_S, err
    assert "Traceback" not in err


#: A 60 × 60 coarse map takes about 40 s on two workers; cancelled, it stops within this [s].
CANCEL_WITHIN_S = 10.0
#: Time for the map's two worker processes to start and take work [s].
WORKERS_STARTED_S = 4.0


def test_a_bearing_too_short_to_carry_a_film_is_flagged(capsys) -> None:
    """``geometry.length = 1e-6`` m converged at e/C = 17 with 46 GPa of contact pressure and no
    word. A nominal contact pressure cannot exceed the hardness (it is H times the real contact
    area fraction for fully plastic summits, Kogut–Etsion): the result carries a note saying so."""
    assert main(["point", *COARSE, "--set", "geometry.length=1e-6", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["max_contact_pressure"] > 0.12e9  # the premise: above the table1 bush's hardness
    (note,) = d["notes"]
    assert "hardness" in note
    assert main(["point", *COARSE, "--set", "geometry.length=1e-6"]) == 0
    assert "NOTE: the contact pressure" in capsys.readouterr().out
    assert main(["point", *COARSE, "--load", "8000", "--speed", "10", "--json"]) == 0  # boundary lubrication
    assert json.loads(capsys.readouterr().out)["notes"] == []


def test_sweep_out_below_a_file_is_refused_before_the_sweep(tmp_path: Path, capsys, monkeypatch) -> None:
    """``sweep speed`` solved its whole sweep before it reached the folder."""
    import wlbfmu.sweep

    def no_sweep(*args, **kwargs):
        raise AssertionError("the sweep ran before the folder was checked")

    monkeypatch.setattr(wlbfmu.sweep, "speed_sweep", no_sweep)
    blocker = tmp_path / "afile"
    blocker.write_text("")
    assert main(["sweep", "speed", *COARSE, "--load", "2500", "--points", "3",
                 "--out", str(blocker / "sub")]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "--out")


def test_points_outside_the_model_are_flagged_in_maps_and_sweeps(tmp_path: Path, capsys) -> None:
    """A point whose contact pressure exceeds the hardness carries a note in ``point``; a map and
    a sweep of it read converged with no word (the same bearing as the ``point`` test above)."""
    short = ["--set", "geometry.length=1e-6"]
    assert main(["map", *COARSE, *short, "--x", "load:2000:2500:2", "--y", "mu:0.1:0.2:2",
                 "--out", str(tmp_path / "map"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["outside_model"]) == 4  # every point (the bearing carries no film)
    assert "hardness" in d["outside_model"][0]["notes"][0]
    assert d["units"]["lambda_max_range"] == "1/s"
    assert "hardness" in (tmp_path / "map" / "map.csv").read_text()
    assert main(["sweep", "speed", *COARSE, *short, "--load", "2500", "--from", "100", "--to", "200",
                 "--points", "2", "--out", str(tmp_path / "sweep"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert all(notes for notes in d["curves"][0]["notes"])
    assert "hardness" in (tmp_path / "sweep" / "speed_sweep.csv").read_text()


@pytest.mark.parametrize(("extra", "named"), [
    (["--name", "None"], "--name"),  # a keyword: pythonfmu's class None(...) failed after the table
    (["--name", "9Lives"], "--name"),
    (["--loads", "1000:1000.0000000000001:3"], "--loads"),  # nodes that coincide after rounding
    (["--speeds", "50:50.00000000000001:3"], "--speeds"),
    (["--set", "dynamics.bush_mass=1e-10"], "dynamics.bush_mass"),  # below the FMU's m_b range
])
def test_build_refuses_before_the_table(extra: list[str], named: str, tmp_path: Path, capsys,
                                        monkeypatch) -> None:
    """Each was found after the table was solved (or not at all: an FMU whose every step was
    refused)."""
    import wlbfmu.fmu.table

    def no_table(*args, **kwargs):
        raise AssertionError("the table was solved before the refusal")

    monkeypatch.setattr(wlbfmu.fmu.table, "run_lines", no_table)
    args = ["build", *COARSE, "--loads", "1000:2000:2", "--speeds", "50:500:2", "--out", str(tmp_path),
            *extra]
    assert main(args) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, named)
    assert not list(tmp_path.glob("*.fmu"))


def test_build_refuses_a_folder_in_the_fmus_place(tmp_path: Path, capsys) -> None:
    """A folder named X.fmu: the error named the temporary file and left the FMU under it."""
    (tmp_path / "X.fmu").mkdir()
    assert main(["build", *COARSE, "--loads", "1000:2000:2", "--speeds", "50:500:2", "--name", "X",
                 "--out", str(tmp_path)]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, "X.fmu")
    assert not list(tmp_path.glob(".*partial*"))


def test_eig_takes_a_files_mu_of_zero(tmp_path: Path, capsys) -> None:
    """``float(d.get("mu") or friction)`` took the configuration's 0.2 for a file's 0: eig on
    ``point --mu 0 --json``'s own output said UNSTABLE where point said stable."""
    assert main(["point", *COARSE, "--load", "1000", "--speed", "50", "--mu", "0", "--json"]) == 0
    path = tmp_path / "point.json"
    path.write_text(capsys.readouterr().out)
    d = json.loads(path.read_text())
    assert main(["eig", "--coeffs", str(path), "--json"]) == 0
    e = json.loads(capsys.readouterr().out)
    assert e["mu"] == 0.0
    assert e["lambda_max"] == pytest.approx(d["lambda_max"], rel=1e-9)  # the same K, C, M


@pytest.mark.parametrize(("edit", "named"), [
    ({"mu": "0.5"}, "mu"), ({"mu": [0.3]}, "mu"), ({"k": [["3.8e8", "4.1e7"], ["-6.4e6", "4.7e6"]]}, "k"),
])
def test_eig_coefficients_of_the_wrong_type(edit: dict, named: str, tmp_path: Path, capsys) -> None:
    """A string mu was a traceback; strings in k passed as their numbers."""
    coeffs = {"k": [[3.8e8, 4.1e7], [-6.4e6, 4.7e6]], "b": [[1e6, 1e4], [1e4, 1e5]], "k_c": 1e8,
              "attitude_deg": 3.0, **edit}
    path = tmp_path / "c.json"
    path.write_text(json.dumps(coeffs))
    assert main(["eig", "--coeffs", str(path)]) == EXIT_INPUT
    _one_line_error(capsys.readouterr().err, f"c.json: {named}")
