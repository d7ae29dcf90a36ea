"""The examples run (reduced resolution) and write what they promise."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# A start-up crosses the steady critical speed late (the speed ramps on while λ_max, sampled
# once a step, falls through 0) and through the coarse test table's interpolation: within
# 0.8–1.5 × the steady solver's critical speed at the same load.
CROSSING_LAG_MIN, CROSSING_LAG_MAX = 0.8, 1.5


def test_paper_figures_quick(tmp_path: Path) -> None:
    script = ROOT / "examples" / "paper_figures.py"
    proc = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--quick", "--workers", "1"],
                          capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    expected = {"fig08_response_stable", "fig08_response_unstable", "fig09_load_mu", "fig11_roughness",
                "fig12_clearance", "fig14_groove_width", "fig16_speed"}
    assert set(summary["figures"]) == expected
    for fig in summary["figures"].values():
        for png in fig["png"]:
            assert Path(png).stat().st_size > 1000
    assert all(fig.get("failed", 0) == 0 for fig in summary["figures"].values())
    # the Fig. 8 pair is stable and unstable as labelled (its λ_max from the model, not the label)
    assert summary["figures"]["fig08_response_stable"]["as_labelled"]
    assert summary["figures"]["fig08_response_unstable"]["as_labelled"]


def test_shaftline_cosim_osp_and_ssp_agree(bearing_fmu, tmp_path: Path) -> None:
    """6 s of the start-up in libcosim (when installed) and fmpy's SSP master."""
    script = ROOT / "examples" / "shaftline_cosim" / "run.py"
    proc = subprocess.run([sys.executable, str(script), "--bearing-fmu", str(bearing_fmu), "--time", "6",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    s = json.loads((tmp_path / "summary.json").read_text())
    ssp = s["crossing"]["fmpy SSP"]
    assert ssp is not None  # the start-up crosses the critical speed within 6 s
    # where the library puts the critical speed at the load of the crossing (independent path:
    # the steady solver, not the FMU's table); the start-up passes it late by the ramp's lag and
    # the coarse test table (measured: 94 r/min against ~81 r/min with the passive bush row)
    from solver.sweep import SpeedScanTask, scan_speed
    from wlbfmu.config import load_config

    rpm = 3.141592653589793 / 30.0
    speeds = tuple(n * rpm for n in (10.0, 20.0, 40.0, 60.0, 80.0, 100.0, 150.0, 300.0))
    scan = scan_speed(SpeedScanTask(load_config(), ssp["load_n"], speeds, 0.2))
    assert len(scan.critical) == 1
    n_crit = scan.critical[0].speed / rpm
    assert CROSSING_LAG_MIN * n_crit < ssp["speed_rpm"] < CROSSING_LAG_MAX * n_crit, (n_crit, ssp)
    assert (tmp_path / "startup.png").stat().st_size > 1000
    assert (tmp_path / "OspSystemStructure.xml").is_file()
    assert (tmp_path / "shaftline.ssp").is_file()
    if "libcosim (OSP)" not in s["masters"]:
        pytest.skip("libcosimpy not installed: the SSP run alone was checked")
    osp = s["crossing"]["libcosim (OSP)"]
    assert osp["time_s"] == pytest.approx(ssp["time_s"], abs=s["step_s"] + 1e-9)
    d = s["max_abs_difference"]  # from the second step on (fmpy starts its connectors at 0)
    assert d["shaftline.n"] < 1e-3  # r/min
    assert d["bearing.lambda_max"] < 1e-3  # 1/s


def test_fmpy_startup_script(bearing_fmu, tmp_path: Path) -> None:
    """Up-and-down ramps at three loads: the critical speed exists, rises with load, and the
    way down mirrors the way up."""
    script = ROOT / "examples" / "fmpy_startup.py"
    # 4050 and 8000 N: on this coarse FMU (bonded-layer bush) the critical speed is 95.3, 96.0
    # and 687 r/min at 4050, 6000 and 8000 N (a 20 s ramp), so 4050 and 6000 N fall within one
    # sample of the 4 s ramp here (about 5 r/min); 8000 N is far above both. (2025 N: 99.5 r/min,
    # above 4050 N's: the model's trend at low load is not the paper's, tests/test_findings.py.)
    proc = subprocess.run([sys.executable, str(script), "--fmu", str(bearing_fmu), "--time", "4", "--out",
                           str(tmp_path), "--loads", "2025,4050,8000"], capture_output=True, text=True,
                          timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    s = json.loads((tmp_path / "summary.json").read_text())["loads"]
    up4, down4 = s["4050.0"]["stable_above_rpm"], s["4050.0"]["unstable_below_rpm"]
    up8 = s["8000.0"]["stable_above_rpm"]
    assert len(up4) == len(down4) == len(up8) == 1
    assert up8[0] > up4[0]  # the critical speed rises with the load (docs/model.md §11)
    # the ramp is sampled at 201 points and fmpy holds inputs for one step: ~1 sample of lag
    assert down4[0] == pytest.approx(up4[0], rel=0.1)
    rows = (tmp_path / "startup.csv").read_text().splitlines()
    assert rows[0].startswith("load_n,t_s,n_rpm,lambda_max")
    assert len(rows) > 3 * 400
    assert (tmp_path / "startup.png").stat().st_size > 1000


@pytest.mark.parametrize("bad", [["--loads", "abc"], ["--loads", "-100"], ["--mu", "-1"], ["--time", "0"],
                                 ["--step", "-0.01"], ["--fmu", "no/such.fmu"]])
def test_fmpy_startup_script_refuses_bad_options(bad: list[str], tmp_path: Path) -> None:
    """A traceback, or exit 0 with "stable above []" after the FMU had refused every step."""
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "fmpy_startup.py"), *bad,
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert bad[0] in proc.stderr
