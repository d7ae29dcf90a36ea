"""Per-instance cost of the bearing FMU: instantiate/free cycles keep no more than pythonfmu's own.

The baseline is a trivial pythonfmu FMU (one input, one output, y = 2x) built here and cycled the
same way in the same kind of child process; Python allocations still held after 1000 cycles are
measured with ``tracemalloc`` (the FMU's Python runs in the host interpreter).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

CYCLES = 1000
#: Allowed excess over the trivial FMU [bytes per cycle]: a cycle of either keeps pythonfmu's
#: per-instantiation class object (≈ 2.5 kB measured for both); the bearing's own state must not
#: add to it. The slave that pythonfmu recompiled at every instantiation kept 42 kB.
EXCESS_PER_CYCLE = 1024

#: The floor: a pythonfmu slave that does nothing but y = 2x (also ``benchmarks/bench_fmu.py``'s).
TRIVIAL = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real
from pythonfmu.enums import Fmi2Initial


class Trivial(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self.y = 0.0
        self.register_variable(Real("x", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output, initial=Fmi2Initial.exact))

    def do_step(self, current_time, step_size):
        self.y = 2.0 * self.x
        return True
'''

CHILD = r"""
import gc, json, sys, time, tracemalloc
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu, n = sys.argv[1], int(sys.argv[2])
md = read_model_description(fmu)
s = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="cycle")
def cycle():
    s.instantiate()
    s.fmi2FreeInstance(s.component)
for _ in range(20):
    cycle()
gc.collect()
t = time.perf_counter()
for _ in range(n):
    cycle()
seconds = (time.perf_counter() - t) / n
tracemalloc.start()
gc.collect()
before = tracemalloc.get_traced_memory()[0]
for _ in range(n):
    cycle()
gc.collect()
print(json.dumps({"bytes_per_cycle": (tracemalloc.get_traced_memory()[0] - before) / n, "seconds": seconds}))
"""


def build_slave(source: str, model: str, directory: Path) -> Path:
    """``pythonfmu build`` of the slave script ``source`` (class ``model``) into ``directory``.

    The script is written as ``<model lower case>.py``: FMUs loaded in one process need distinct
    module names. Returns the path of ``<model>.fmu``.
    """
    script = directory / f"{model.lower()}.py"
    script.write_text(source)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(directory)],
                   check=True, capture_output=True, cwd=directory)
    return directory / f"{model}.fmu"


def cycles(fmu) -> dict:
    """Seconds and Python bytes kept per instantiate/free cycle of ``fmu`` (a child process)."""
    proc = subprocess.run([sys.executable, "-c", CHILD, str(fmu), str(CYCLES)], capture_output=True,
                          text=True, timeout=900, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def trivial_fmu(tmp_path_factory):
    return build_slave(TRIVIAL, "Trivial", tmp_path_factory.mktemp("trivial"))


def test_instantiate_free_cycles_keep_no_more_than_pythonfmu(bearing_fmu, trivial_fmu):
    ours, floor = cycles(bearing_fmu), cycles(trivial_fmu)
    assert ours["bytes_per_cycle"] <= floor["bytes_per_cycle"] + EXCESS_PER_CYCLE, (ours, floor)
