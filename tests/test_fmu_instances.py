"""Per-instance cost of the bearing FMU: instantiate/free cycles keep no more than pythonfmu's own.

The baseline is an identity pythonfmu FMU (one input, one output) built here and cycled the same
way in the same kind of child process; Python allocations still held after 1000 cycles are
measured with ``tracemalloc`` (the FMU's Python runs in the host interpreter).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

CYCLES = 1000
#: Allowed excess over the identity FMU [bytes per cycle]: a cycle of either keeps pythonfmu's
#: per-instantiation class object (≈ 2.5 kB measured for both); the bearing's own state must not
#: add to it. The slave that pythonfmu recompiled at every instantiation kept 42 kB.
EXCESS_PER_CYCLE = 1024

IDENTITY = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real
from pythonfmu.enums import Fmi2Initial


class IdentityProbe(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self.y = 0.0
        self.register_variable(Real("x", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output, initial=Fmi2Initial.exact))

    def do_step(self, current_time, step_size):
        self.y = self.x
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


def _cycles(fmu) -> dict:
    proc = subprocess.run([sys.executable, "-c", CHILD, str(fmu), str(CYCLES)], capture_output=True,
                          text=True, timeout=900, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def identity_fmu(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("identity")
    (tmp / "identity_probe.py").write_text(IDENTITY)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(tmp / "identity_probe.py"),
                    "-d", str(tmp)], check=True, capture_output=True, cwd=tmp)
    return tmp / "IdentityProbe.fmu"


def test_instantiate_free_cycles_keep_no_more_than_pythonfmu(bearing_fmu, identity_fmu):
    ours, floor = _cycles(bearing_fmu), _cycles(identity_fmu)
    assert ours["bytes_per_cycle"] <= floor["bytes_per_cycle"] + EXCESS_PER_CYCLE, (ours, floor)
