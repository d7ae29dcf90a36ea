"""CAN command line start-up: what a replay does not need is not imported, and the FMU is
unpacked once per content (its Python sources keep their bytecode between runs)."""

from __future__ import annotations

import json
import subprocess
import sys

from .can_helpers import DBC, MAPS, ROOT, rig_db, steady, write_log

#: Modules a replay of a .asc log must not import: the numerical core's heavy dependencies
#: (scipy, numba, the film kernels) and python-can's MF4 support (asammdf, pandas).
NOT_NEEDED = ("scipy", "numba", "solver.reynolds", "asammdf", "pandas")

PROBE = """
import json, sys
from wlbfmu.cli import main
code = main(sys.argv[1:])
print(json.dumps({"code": code, "loaded": [m for m in %r if m in sys.modules]}))
"""


def test_a_replay_imports_only_what_it_needs(bearing_fmu, tmp_path, monkeypatch):
    monkeypatch.setenv("WLBFMU_CACHE_DIR", str(tmp_path / "cache"))
    log = write_log(tmp_path / "tiny.asc", steady(rig_db(), 0.1))
    maps = (x for m in MAPS for x in ("--map", m))
    args = ["replay", str(log), "--dbc", str(DBC), "--fmu", str(bearing_fmu), *maps, "--json", "--quiet"]
    out = subprocess.run([sys.executable, "-c", PROBE % (NOT_NEEDED,), *args], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout
    probe = json.loads(out.strip().splitlines()[-1])
    assert probe["code"] == 0
    assert probe["loaded"] == []


def test_the_fmu_is_unpacked_once_per_content(bearing_fmu, tmp_path, monkeypatch):
    from wlbfmu.fmu.runner import FmuRunner

    monkeypatch.setenv("WLBFMU_CACHE_DIR", str(tmp_path / "cache"))
    with FmuRunner(bearing_fmu) as a:
        first = a.unzip
    with FmuRunner(bearing_fmu) as b:
        assert b.unzip == first  # the same folder, kept
    assert (tmp_path / "cache" / "fmu").is_dir()
    assert [p.name for p in (tmp_path / "cache" / "fmu").iterdir()] == [first.rsplit("/", 1)[-1]]
