"""`wlbfmu calibrate`: target parsing, bad input, a synthetic fit, the CLI end to end, and a
target whose point does not converge."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from wlbfmu.calibrate import Problem, calibrate
from wlbfmu.calibrate_targets import FAILED_RESIDUAL, parse_free, read_targets, residual
from wlbfmu.cli import main
from wlbfmu.config import load_config
from wlbfmu.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "examples" / "calibration" / "paper.toml"
QUICK = ROOT / "examples" / "calibration" / "paper_quick.toml"
#: Coarse grid for the tests that solve points: a few seconds a point (the fits here test the
#: optimiser and the plumbing, not the model's accuracy).
COARSE = ("grid.n_theta=80", "grid.n_axial=21")
#: Recovery tolerance of the synthetic fit: the targets are met to 1e-3 in cost (FIT_TOL) and
#: the Jacobian is by 2 % steps; 2 % on the parameter is well outside the optimiser's noise and
#: well inside the 50 % distance of the start.
RECOVERY_RTOL = 0.02

_TARGET = """
[[target]]
load = 2500
speed = 400
quantity = "k_c"
value = 4.81e8
source = "Table 3"
"""


def _write(tmp_path: Path, text: str, name: str = "t.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


# --- parsing ------------------------------------------------------------------------------


def test_paper_file_parses_with_every_target_sourced() -> None:
    spec = read_targets(PAPER)
    assert len(spec.targets) >= 30
    assert all(t.source for t in spec.targets)
    quantities = {t.quantity for t in spec.targets}
    assert {"k_c", "k[0][0]", "b[0][0]", "contact_load", "max_contact_pressure", "stable"} <= quantities
    # Eq. 39-40 verdicts at the Table 3 point
    verdicts = {(t.mu, t.value) for t in spec.targets if t.is_stable and (t.load, t.speed) == (2500, 400)}
    assert verdicts == {(0.05, True), (0.3, False)}
    keys = [k for k, _, _ in spec.free]
    assert "surface.asperity_radius" in keys
    assert all(lo < hi for _, lo, hi in spec.free)


def test_quick_file_parses_and_applies_its_global_set() -> None:
    spec = read_targets(QUICK)
    assert 3 <= len(spec.targets) <= 4
    assert all(dict(t.overrides)["grid.n_theta"] == 80 for t in spec.targets)


def test_free_keys_log_space_for_positive_keys() -> None:
    free = parse_free(["surface.asperity_radius=1e-5:1e-4", "grooves.offset_deg=0:45"],
                      overrides=["grooves.offset_deg=22.5"])
    assert free[0].log
    assert (free[0].lo, free[0].hi) == (1e-5, 1e-4)
    assert not free[1].log  # the lower bound 0 is not positive: fitted linearly


def test_residual_definitions() -> None:
    spec = read_targets(PAPER)
    t = next(t for t in spec.targets if t.quantity == "k_c")
    # ln(model/value)/ln(1 + tol): a model at value·(1 + tol) scores exactly 1 (the definition)
    r, met, _ = residual(t, {"k_c": t.value * (1 + t.tolerance)})
    assert math.isclose(r, 1.0)
    assert met
    assert residual(t, None)[0] == FAILED_RESIDUAL
    s = next(t for t in spec.targets if t.is_stable and t.value is False)
    # expected unstable, model stable at λ_max = -tol: one tolerance (asinh(1)/asinh(1))
    r, met, _ = residual(s, {"lambda_max": {s.mu: -s.tolerance}, "frequency_hz": {s.mu: 100.0}})
    assert not met
    assert math.isclose(r, 1.0)
    r, met, _ = residual(s, {"lambda_max": {s.mu: 5.0}, "frequency_hz": {s.mu: 0.0}})
    assert met
    assert r == 0.0


# --- bad input: exit 2, one line ----------------------------------------------------------


BAD_FILES = {
    "empty": ("", "at least one [[target]]"),
    "no load": ("[[target]]\nspeed = 400\nquantity = 'k_c'\nvalue = 1e8\n", "target[0]: load"),
    "no speed": ("[[target]]\nload = 2500\nquantity = 'k_c'\nvalue = 1e8\n", "target[0]: speed"),
    "bad quantity": (_TARGET.replace('"k_c"', '"kc"'), "target[0]: quantity"),
    "bad index": (_TARGET.replace('"k_c"', '"k[2][0]"'), "target[0]: quantity"),
    "unknown set key": (_TARGET + 'set = { "geometry.clearence" = 1e-4 }\n', "target[0]: set"),
    "set value out of range": (_TARGET + 'set = { "geometry.clearance" = -1e-4 }\n', "target[0]: set"),
    "negative value": (_TARGET.replace("4.81e8", "-4.81e8"), "target[0]: value"),
    "stable not bool": (_TARGET.replace('"k_c"', '"stable"').replace("4.81e8", "1"), "target[0]: value"),
    "unknown field": (_TARGET + "tolerence = 0.1\n", "target[0]: field"),
    "bad mu": (_TARGET + "mu = 3\n", "target[0]: mu"),
    "zero tolerance": (_TARGET + "tolerance = 0\n", "target[0]: tolerance"),
    "second target bad": (_TARGET + _TARGET.replace("load = 2500", "load = -5"), "target[1]: load"),
    "not toml": ("[[target]\n", "valid TOML"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_targets_file_exit_2_one_line(case: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    text, needle = BAD_FILES[case]
    path = _write(tmp_path, text)
    status, _out, err = _run(["calibrate", str(path), "--free", "surface.asperity_density",
                             "--out", str(tmp_path / "o")], capsys)
    assert status == 2, err
    assert err.count("\n") == 1, err
    assert err.startswith("wlbfmu: error:"), err
    assert needle in err, err


BAD_FREE = {
    "unknown key": (["--free", "surface.asperity_densty"], "did you mean"),
    "lo >= hi": (["--free", "surface.asperity_density=5e9:3e8"], "LO < HI"),
    "lo == hi": (["--free", "surface.asperity_density=1e9:1e9"], "LO < HI"),
    "malformed bounds": (["--free", "surface.asperity_density=1e9"], "KEY=LO:HI"),
    "non-numeric key": (["--free", "bush.deformation"], "numeric key"),
    "integer key": (["--free", "grooves.count=4:12"], "real-valued key"),
    "bound outside its range": (["--free", "surface.asperity_density=-1:5e9"], "inside the key's range"),
    "auto start": (["--free", "grooves.offset_deg=0:45"], "--set grooves.offset_deg"),
    "twice": (["--free", "bush.hardness", "--free", "bush.hardness=1e8:2e8"], "each key once"),
    "max-nfev": (["--free", "bush.hardness", "--max-nfev", "0"], "--max-nfev"),
}


@pytest.mark.parametrize("case", sorted(BAD_FREE))
def test_bad_free_exit_2_one_line(case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    extra, needle = BAD_FREE[case]
    path = _write(tmp_path, _TARGET)
    status, _out, err = _run(["calibrate", str(path), *extra, "--out", str(tmp_path / "o")], capsys)
    assert status == 2, err
    assert err.count("\n") == 1, err
    assert err.startswith("wlbfmu: error:"), err
    assert needle in err, err
    # the message names the option the bad value came from (the library names its parameter)
    option = "--max-nfev" if case == "max-nfev" else "--free = "
    assert err.startswith(f"wlbfmu: error: {option}"), err


@pytest.mark.parametrize(("items", "needle"), [
    (["surface.asperity_density=1e9"], "KEY=LO:HI"),
    (["grooves.offset_deg=0:45"], "in overrides: grooves.offset_deg=VALUE"),
    (["surface.asperity_density=5e9:3e8"], "LO < HI"),
    ([], "at least one free key"),
])
def test_parse_free_names_its_parameter_not_an_option(items: list[str], needle: str) -> None:
    with pytest.raises(InputError) as info:
        parse_free(items)
    assert info.value.name == "free"
    assert needle in str(info.value)
    assert "--" not in str(info.value)


def test_bad_free_table_names_the_targets_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Without --free the keys come from the file's free table, and the message says so."""
    path = _write(tmp_path, '[free]\n"bush.deformation" = [0, 1]\n' + _TARGET)
    status, _, err = _run(["calibrate", str(path), "--out", str(tmp_path / "o")], capsys)
    assert status == 2, err
    assert err.startswith(f"wlbfmu: error: {path}: free = 'bush.deformation'"), err
    assert "--free" not in err, err


def test_no_free_key_anywhere_is_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status, _, err = _run(["calibrate", str(_write(tmp_path, _TARGET)), "--out", str(tmp_path / "o")], capsys)
    assert status == 2
    assert "at least one free key" in err


def test_missing_file_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status, _, err = _run(["calibrate", str(tmp_path / "nope.toml"), "--free", "bush.hardness",
                           "--out", str(tmp_path / "o")], capsys)
    assert status == 2
    assert err.count("\n") == 1


# --- the fit ------------------------------------------------------------------------------


def test_synthetic_fit_recovers_a_known_parameter(tmp_path: Path) -> None:
    """Targets generated by the model itself at D = 3e9 1/m²; the fit starts from the default
    2e9 and must come back to 3e9 (an independent check of the optimiser: the answer is known
    by construction, not from the code under test)."""
    from wlbfmu.point import operating_point, point_to_dict

    truth = 3.0e9
    bearing = load_config(overrides=[*COARSE, f"surface.asperity_density={truth!r}"])
    d = point_to_dict(operating_point(2500.0, 400.0, bearing))
    lines = ['set = { "grid.n_theta" = 80, "grid.n_axial" = 21 }']
    for q in ("k_c", "contact_load"):
        lines += ["[[target]]", "load = 2500", "speed = 400", f'quantity = "{q}"', f"value = {d[q]!r}",
                  'source = "synthetic"']
    spec = read_targets(_write(tmp_path, "\n".join(lines) + "\n"))
    free = parse_free(["surface.asperity_density=1e9:5e9"])
    result = calibrate(Problem(spec.targets, free), max_nfev=10)
    assert result.start["surface.asperity_density"] == 2.0e9
    fitted = result.fitted["surface.asperity_density"]
    assert abs(fitted / truth - 1) < RECOVERY_RTOL, fitted
    assert result.after.cost < 1e-2 * result.before.cost
    assert all(o.met for o in result.after.outcomes)
    assert math.isfinite(result.sigma["surface.asperity_density"])


def test_cli_quick_file_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_dir = tmp_path / "cal"
    status, out, err = _run(["calibrate", str(QUICK), "--out", str(out_dir), "--max-nfev", "3", "--json"],
                            capsys)
    d = json.loads(out)
    # a fit stopped by --max-nfev before it converged is a failed run, its files written
    assert status == (0 if d["converged"] else 3), err
    for key in ("parameters", "targets", "cost_before", "cost_after", "config", "converged"):
        assert key in d
    for t in d["targets"]:
        assert {"source", "quantity", "value", "before", "after", "met"} <= set(t)
    assert d["cost_after"] <= d["cost_before"]
    key = next(iter(d["parameters"]))
    assert (out_dir / "report.md").read_text().count("| ") > 10
    assert (out_dir / "calibration.png").stat().st_size > 1000
    # calibrated.toml is a configuration the rest of the command line loads
    bearing = load_config(config=d["config"])
    section, _, name = key.partition(".")
    assert math.isclose(getattr(getattr(bearing, section), name), d["parameters"][key], rel_tol=1e-12)
    status, out, err = _run(["point", "--config", d["config"], "--set", "grid.n_theta=80",
                             "--set", "grid.n_axial=21", "--json"], capsys)
    assert status == 0, err


def _good_and_odd(tmp_path: Path, capsys, source: str, overrides: str) -> tuple[dict, dict, dict]:
    """A one-step fit of the Table 3 k_c target and of a copy with ``overrides`` (a TOML inline
    table): (summary, the good target, the odd one). Neither target is fatal to the run."""
    text = ('set = { "grid.n_theta" = 80, "grid.n_axial" = 21 }\n' + _TARGET + _TARGET.replace(
        'source = "Table 3"', f'source = "{source}"\nset = {overrides}'))
    path = _write(tmp_path, text)
    status, out, err = _run(["calibrate", str(path), "--free", "surface.asperity_density=1e9:5e9",
                             "--out", str(tmp_path / "o"), "--max-nfev", "1", "--json"], capsys)
    d = json.loads(out)
    assert status == (0 if d["converged"] else 3), err
    good, odd = d["targets"]
    assert good["note"] == ""
    assert good["after"] is not None
    assert not odd["met"]
    assert odd["residual_after"] == FAILED_RESIDUAL
    return d, good, odd


def test_non_converging_target_is_reported_not_fatal(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    starve = '{ "tolerances.max_equilibrium_iterations" = 1 }'
    _, _, starved = _good_and_odd(tmp_path, capsys, "starved", starve)
    assert "did not converge" in starved["note"]
    assert starved["after"] is None
    assert "did not converge" in (tmp_path / "o" / "report.md").read_text()


def test_a_target_outside_the_model_is_scored_as_no_result(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    """A point whose contact pressure is at or above the hardness is no prediction (its point
    carries a note): it scored as a normal target, met or not. The units come with the JSON."""
    d, good, short = _good_and_odd(tmp_path, capsys, "too short", '{ "geometry.length" = 1e-6 }')
    assert "not a prediction" in short["note"]
    assert "hardness" in short["note"]
    assert d["units"]["parameters"] == {"surface.asperity_density": "1/m²"}
    assert good["unit"] == "N/m"  # k_c


def test_every_target_failing_is_exit_3(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = 'set = { "grid.n_theta" = 80, "grid.n_axial" = 21, "tolerances.max_equilibrium_iterations" = 1 }\n'
    path = _write(tmp_path, text + _TARGET)
    status, _, err = _run(["calibrate", str(path), "--free", "bush.hardness", "--out", str(tmp_path / "o")],
                          capsys)
    assert status == 3
    assert err.count("\n") == 1
    assert "no target could be evaluated" in err


def test_problem_rejects_a_bad_override_before_solving() -> None:
    spec = read_targets(PAPER)
    with pytest.raises(InputError, match=r"geometry\.clearance"):
        Problem(spec.targets[:1], parse_free(["bush.hardness"]), overrides=("geometry.clearance=-1",))


def test_an_undetermined_key_does_not_break_the_report() -> None:
    """The paper fit (four keys, the targets fixing only β·D) gave a log-space 1-σ of thousands:
    e^σ overflowed, and the report was a traceback after the whole fit."""
    from wlbfmu.calibrate_report import _factor

    assert _factor(math.log(1.5)) == " (×/÷ 1.5)"
    assert "undetermined" in _factor(5000.0)
    assert _factor(math.nan) == ""
