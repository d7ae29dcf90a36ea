"""The exception tree: one tree in one module, every error pickles, the command line maps each to its
exit status, and a missing optional package names the extra that installs it."""

from __future__ import annotations

import pickle
import re
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import solver.errors
import wlbfmu.errors as errors
from wlbfmu.errors import (
    BearingError,
    CanBridgeError,
    ConfigError,
    ConvergenceError,
    EquilibriumConvergenceError,
    FmuBuildError,
    FmuRunError,
    InputError,
    MappingError,
    MissingDependencyError,
    ReynoldsConvergenceError,
    TableError,
)

ROOT = Path(__file__).resolve().parents[1]

#: One instance of every error class, built as the code builds it, with every attribute set.
EXAMPLES: dict[type[BearingError], BearingError] = {
    BearingError: BearingError("something failed"),
    InputError: InputError("geometry.clearance", -1e-4, "a finite number in (0, 0.01] m"),
    ConfigError: ConfigError("unknown key 'geometry.radiuss' (did you mean geometry.radius?)",
                             name="geometry.radiuss", value=0.045, expected="a configuration key"),
    ConvergenceError: ConvergenceError("solve stopped", 7, 3.5e-3, {"pressure": np.arange(3.0)}),
    ReynoldsConvergenceError: ReynoldsConvergenceError("film solve did not converge", 50, 1.2e-2,
                                                       {"pressure": np.linspace(0.0, 1.0, 4)}),
    EquilibriumConvergenceError: EquilibriumConvergenceError(
        "equilibrium at W=2500 N, speed=41.9 rad/s: load balance not reached", 30, 0.02, None),
    TableError: TableError("3 of 384 nodes did not converge"),
    FmuBuildError: FmuBuildError("pythonfmu build failed (exit 1): ModuleNotFoundError"),
    CanBridgeError: CanBridgeError("bus error"),
    MappingError: MappingError("signal BearingLoad.Nope is not in the DBC"),
    FmuRunError: FmuRunError("doStep refused at t = 1.2 s"),
    MissingDependencyError: MissingDependencyError("asammdf", "mf4", "writing MF4 results"),
}

#: Exit status of ``wlbfmu`` for each class (the command line's contract, in its docstring and
#: the README): 2 for input, 3 for a solve or run that failed.
EXIT = {InputError: 2, ConfigError: 2, MappingError: 2, MissingDependencyError: 2,
        BearingError: 3, ConvergenceError: 3, ReynoldsConvergenceError: 3, EquilibriumConvergenceError: 3,
        TableError: 3, FmuBuildError: 3, CanBridgeError: 3, FmuRunError: 3}


def _all_subclasses(cls: type) -> set[type]:
    out = {cls}
    for sub in cls.__subclasses__():
        out |= _all_subclasses(sub)
    return out


def _project_classes() -> set[type]:
    return {c for c in _all_subclasses(BearingError) if c.__module__.split(".")[0] in ("solver", "wlbfmu")}


def test_every_error_class_has_an_example():
    """A new error class must join EXAMPLES (and so the round trip below)."""
    assert _project_classes() == set(EXAMPLES)
    assert set(EXAMPLES) == set(EXIT)


def test_every_error_is_in_the_documented_tree():
    """Each class is exported by wlbfmu.errors and named in its docstring's tree."""
    for cls in EXAMPLES:
        assert getattr(errors, cls.__name__) is cls
        assert cls.__name__ in errors.__all__
        assert re.search(rf"\b{cls.__name__}\b", errors.__doc__), cls.__name__


def test_no_exception_class_outside_the_errors_modules():
    """One exception tree per package, in one module: no ``class ...Error`` anywhere else."""
    pattern = re.compile(r"^class\s+\w+\s*\(([^)]*)\)", re.M)
    allowed = {ROOT / "solver" / "errors.py", ROOT / "wlbfmu" / "errors.py"}
    offenders = []
    for folder in ("solver", "wlbfmu", "fmus"):
        for path in (ROOT / folder).rglob("*.py"):
            if path in allowed:
                continue
            for bases in pattern.findall(path.read_text(encoding="utf-8")):
                if re.search(r"(Error|Exception|Warning)\b", bases):
                    offenders.append(f"{path.relative_to(ROOT)}: ({bases})")
    assert offenders == []


def test_fmu_build_error_keeps_its_old_import_name():
    from wlbfmu.fmu import builder

    assert builder.FmuBuildError is FmuBuildError
    assert issubclass(FmuBuildError, BearingError)
    assert issubclass(FmuBuildError, RuntimeError)


def _same(a: object, b: object) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and np.array_equal(a, b)
    return a == b


@pytest.mark.parametrize("cls", list(EXAMPLES), ids=lambda c: c.__name__)
def test_pickle_round_trip(cls):
    """The class, the message, the args and every attribute survive pickling."""
    err = EXAMPLES[cls]
    assert type(err) is cls
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is cls
    assert str(back) == str(err)
    assert back.args == err.args
    assert back.__dict__.keys() == err.__dict__.keys()
    for key, value in err.__dict__.items():
        assert _same(getattr(back, key), value), key


def test_pickle_keeps_notes_and_import_name():
    err = InputError("load", -1.0, "a finite number in [0, 1e+08] N")
    err.add_note("while building node 3")
    assert pickle.loads(pickle.dumps(err)).__notes__ == ["while building node 3"]
    missing = pickle.loads(pickle.dumps(EXAMPLES[MissingDependencyError]))
    assert missing.name == "asammdf"  # ImportError's own field, outside __dict__


def _raise_in_worker(cls_name: str) -> None:
    raise EXAMPLES[getattr(errors, cls_name)]


def test_errors_cross_a_process_pool():
    """The failure the round trip is for: an error raised in a worker reaches the caller as itself,
    not as BrokenProcessPool (first the solver's speed scan with too few speeds, then every class)."""
    from solver.sweep import SpeedScanTask, scan_speed
    from wlbfmu.config import load_config

    task = SpeedScanTask(load_config(), 2500.0, (41.9,), 0.2)
    with ProcessPoolExecutor(max_workers=1) as pool:
        with pytest.raises(InputError) as info:
            pool.submit(scan_speed, task).result()
        assert info.value.name == "speeds"
        for cls in EXAMPLES:
            with pytest.raises(cls) as info:
                pool.submit(_raise_in_worker, cls.__name__).result()
            assert type(info.value) is cls
            assert str(info.value) == str(EXAMPLES[cls])


@pytest.mark.parametrize("cls", list(EXAMPLES), ids=lambda c: c.__name__)
def test_cli_maps_each_error_to_its_exit_status(cls, monkeypatch, capsys):
    """``main`` catches the base of the tree: one line on stderr, no traceback, 2 or 3."""
    import wlbfmu.cli as cli
    from wlbfmu.cli import config as config_cmd

    def fail(args):
        raise EXAMPLES[cls]

    monkeypatch.setattr(config_cmd, "run", fail)
    assert cli.main(["config"]) == EXIT[cls]
    err = capsys.readouterr().err
    assert err.startswith("wlbfmu: error: ")
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_missing_dask_names_the_extra(monkeypatch):
    from wlbfmu.sweep import executor

    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(MissingDependencyError) as info, executor(scheduler="tcp://127.0.0.1:8786"):
        pass
    assert info.value.extra == "dask"
    assert "pip install 'wlbfmu[dask]'" in str(info.value)
    assert isinstance(info.value, ImportError)


def test_missing_asammdf_names_the_extra(monkeypatch, tmp_path):
    from wlbfmu.canbridge.replay import write_mf4

    monkeypatch.setitem(sys.modules, "asammdf", None)
    with pytest.raises(MissingDependencyError) as info:
        write_mf4(None, tmp_path / "replay.mf4")  # fails at the import, before reading the result
    assert info.value.extra == "mf4"
    assert "pip install 'wlbfmu[mf4]'" in str(info.value)
    assert not (tmp_path / "replay.mf4").exists()


def test_missing_asammdf_for_an_mf4_log_names_the_extra(monkeypatch, tmp_path):
    from wlbfmu.canbridge.source import LogSource

    log = tmp_path / "rig.mf4"
    log.write_bytes(b"")
    monkeypatch.setitem(sys.modules, "asammdf", None)
    with pytest.raises(MissingDependencyError) as info:
        list(LogSource(log))
    assert info.value.extra == "mf4"
    assert "pip install 'wlbfmu[mf4]'" in str(info.value)


def test_missing_dependency_message():
    err = MissingDependencyError("libcosimpy", "osp")
    assert str(err) == "libcosimpy is not installed: pip install 'wlbfmu[osp]'"
    assert (err.package, err.extra, err.feature) == ("libcosimpy", "osp", "")


def test_solver_tree_is_the_same_objects():
    """wlbfmu re-exports the solver's classes, not copies: ``except`` works across the layers."""
    for name in ("BearingError", "InputError", "ConvergenceError", "ReynoldsConvergenceError",
                 "EquilibriumConvergenceError"):
        assert getattr(errors, name) is getattr(solver.errors, name)
