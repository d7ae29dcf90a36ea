"""Small CAN logs and DBCs for the CAN bridge tests (generated here, no external files)."""

from __future__ import annotations

import functools
import importlib.util
from pathlib import Path

import can
import cantools

ROOT = Path(__file__).resolve().parents[1]
RIG = ROOT / "examples" / "rig"
DBC = RIG / "rig.dbc"
BLF = RIG / "rig_log.blf"
MAKE_LOG = RIG / "make_log.py"
#: Load from the commanded force, speed from the shaft encoder (the rig DBC's messages 0x101/0x102).
MAPS = ["W=BearingLoad.LoadCmd", "n=ShaftSpeed.Speed"]


@functools.cache
def rig_make_log():
    """``examples/rig/make_log.py`` as a module (its programme, ``EPOCH``, ``DURATION_S``, ...)."""
    spec = importlib.util.spec_from_file_location("rig_make_log", MAKE_LOG)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def rig_db():
    return cantools.database.load_file(str(DBC))


def msg(t: float, arb: int, data, extended: bool = False, **kw) -> can.Message:
    return can.Message(timestamp=t, arbitration_id=arb, data=bytes(data), is_extended_id=extended, **kw)


def good(db, t: float, speed: float = 100.0, load: float = 5000.0) -> list[can.Message]:
    """One ShaftSpeed and one BearingLoad frame at log time ``t`` [s] (n [rpm], W [N])."""
    return [msg(t, 0x101, db.encode_message("ShaftSpeed", {"Speed": speed, "Direction": 0})),
            msg(t + 1e-4, 0x102, db.encode_message("BearingLoad", {"LoadingPressure": 0.2, "LoadCmd": load}))]


def steady(db, seconds: float, period: float = 0.02, t0: float = 0.0, **kw) -> list[can.Message]:
    """Both mapped messages every ``period`` [s] for ``seconds`` [s] from ``t0``."""
    return [f for k in range(round(seconds / period)) for f in good(db, t0 + period * k, **kw)]


def write_log(path: Path, frames) -> Path:
    """Write frames with python-can's writer for the path's suffix."""
    with can.Logger(str(path)) as writer:
        for f in frames:
            writer.on_message_received(f)
    return path


def cli_args(log, fmu, *extra) -> list[str]:
    maps = (x for m in MAPS for x in ("--map", m))
    return ["replay", str(log), "--dbc", str(DBC), "--fmu", str(fmu), *maps, *extra]
