"""Synthetic CAN log of the propulsion test rig (docs/model.md §10, Table 4 bearing), in BLF and ASC.

    python examples/rig/make_log.py [--out DIR]      # default DIR: this folder

writes ``rig_log.blf`` and ``rig_log.asc``: the paper's test programme on the Table 4 bearing
(R_B = 40 mm, L = 320 mm, p = W / (2 R_B L)) as the rig PLC would put it on the bus, encoded with
cantools from ``rig.dbc`` and written with python-can's BLF and ASC writers.

Programme: at 0.2 MPa (W = 5.12 kN), then at 0.3 MPa (W = 7.68 kN), the speed steps through
20, 40, 60, 80, 110, 140, 180 r/min, each held 8 s, with 2 s linear ramps between the steps; after
the 0.2 MPa block the speed ramps back to 20 r/min in 2 s, and the pressure ramps 0.2 → 0.3 MPa in
3 s at 20 r/min. Frames: ShaftSpeed and ShaftTorque at 100 Hz, BearingLoad at 50 Hz, WaterTemp at
10 Hz, each with ±0.5 ms uniform jitter and Gaussian sensor noise. Injected on top (times in the
module constants below, log-relative seconds; absolute = EPOCH + t): a 1.5 s bus-off gap with no
frames at all, a burst of 3 error frames just before it, 2 remote frames of ShaftSpeed, 5 frames
with IDs that are not in the DBC and 2 truncated (DLC 1) ShaftSpeed frames.

Determinism: one ``numpy.random.default_rng(SEED)``; timestamps are absolute from the fixed
``EPOCH`` and quantised to 1 µs (the ASC resolution), and the first frame sits exactly on EPOCH, so
BLF, ASC-relative and ASC-absolute timestamps share one origin. BLF stores no wall-clock time when
every message carries a timestamp. python-can's ASCWriter writes ``datetime.now()`` into the
``date`` header line and the local-time start into ``Begin Triggerblock``; :class:`FixedDateASCWriter`
writes EPOCH in UTC into both, so the files do not depend on the clock or the time zone. Note that
``ASCReader(relative_timestamp=False)`` parses that date as *local* time, so its absolute
timestamps equal EPOCH + t only where the local zone is UTC; the default (relative) timestamps
are log-relative seconds everywhere.

Importing this module does no work: :func:`programme`, :data:`INJECTED`, :data:`DURATION_S` and
the constants are there for the tests and for replay scripts.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
DBC_PATH = HERE / "rig.dbc"
BLF_NAME = "rig_log.blf"
ASC_NAME = "rig_log.asc"

SEED = 20_231_114
EPOCH = 1_700_000_000.0  # s, Unix time of log t = 0 (2023-11-14 22:13:20 UTC)
TIME_QUANTUM_S = 1e-6  # timestamps are rounded to this (ASC stores 6 decimals)
CHANNEL = 0  # python-can channel index; both writers store it as CAN channel 1
SIZE_LIMIT_BYTES = 2 * 1024 * 1024  # report a file above this size

# --- the Table 4 bearing and the test programme ---------------------------------------------------
R_B = 0.040  # m, inner radius
L_B = 0.320  # m, bearing width
PRESSURES_MPA = (0.2, 0.3)
SPEED_STEPS_RPM = (20.0, 40.0, 60.0, 80.0, 110.0, 140.0, 180.0)
HOLD_S = 8.0  # each speed step is held this long
RAMP_S = 2.0  # linear speed ramp between steps (and from the last step back to the first)
PRESSURE_RAMP_S = 3.0  # linear pressure ramp between the blocks, at the first speed step


def load_from_pressure(p_mpa: float | np.ndarray) -> float | np.ndarray:
    """Radial load W [N] of the Table 4 bearing at specific pressure p [MPa]: W = p · 2 R_B L."""
    return np.asarray(p_mpa) * 1e6 * 2.0 * R_B * L_B


def _breakpoints() -> tuple[tuple[float, float, float], ...]:
    """(t [s], p [MPa], n [r/min]) corners of the piecewise-linear programme."""
    pts: list[tuple[float, float, float]] = []
    t = 0.0
    for i, p in enumerate(PRESSURES_MPA):
        if i:  # back to the first step, then the pressure ramp
            t += RAMP_S
            pts.append((t, PRESSURES_MPA[i - 1], SPEED_STEPS_RPM[0]))
            t += PRESSURE_RAMP_S
            pts.append((t, p, SPEED_STEPS_RPM[0]))
        for j, n in enumerate(SPEED_STEPS_RPM):
            if j:
                t += RAMP_S
            pts.append((t, p, n))
            t += HOLD_S
            pts.append((t, p, n))
    return tuple(pts)


BREAKPOINTS = _breakpoints()
DURATION_S = BREAKPOINTS[-1][0]  # 141 s
#: (t_start, t_end, p [MPa], n [r/min]) of every constant-speed, constant-pressure hold
HOLDS = tuple((a[0], b[0], a[1], a[2]) for a, b in itertools.pairwise(BREAKPOINTS)
              if b[0] - a[0] == HOLD_S and a[1:] == b[1:])


def programme(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nominal (noise-free) specific pressure [MPa] and shaft speed [r/min] at log-relative time t [s].

    Piecewise linear through :data:`BREAKPOINTS`; held at the end values outside [0, DURATION_S].
    """
    t = np.asarray(t, dtype=float)
    bp = np.asarray(BREAKPOINTS)
    return np.interp(t, bp[:, 0], bp[:, 1]), np.interp(t, bp[:, 0], bp[:, 2])


# --- sensors ------------------------------------------------------------------------------------
#: message name -> (rate [Hz], phase [s]); the phases keep the streams from colliding, and ShaftSpeed
#: starts on t = 0 so the first frame of the log is at EPOCH.
STREAMS = {"ShaftSpeed": (100.0, 0.0), "ShaftTorque": (100.0, 0.0021),
           "BearingLoad": (50.0, 0.0043), "WaterTemp": (10.0, 0.0067)}
JITTER_S = 0.5e-3  # uniform ± jitter of every periodic frame
SPEED_NOISE_RPM = 0.3  # σ of the speed reading
PRESSURE_NOISE_MPA = 0.002  # σ of the loading-pressure reading
TORQUE_NOISE_NM = 0.3  # σ of the torque-meter reading
TEMP_NOISE_C = 0.05  # σ of the water-temperature reading (the signal's LSB is 0.5 °C)
# Stribeck-like friction coefficient for the torque channel (a plausible stand-in, not the model):
# μ = μ_h + (μ_m − μ_h) · (0.2 MPa / p) · exp(−n / n_s), giving T = μ W R_B ≈ 6–35 N·m on the programme.
MU_HYDRO = 0.02
MU_MIXED = 0.22
STRIBECK_RPM = 60.0
TEMP_START_C = 20.0
TEMP_RISE_C = 1.2  # friction heating over the whole log
TEMP_WAVE_C, TEMP_WAVE_S = 0.2, 90.0  # slow wander of the tank temperature


def friction_torque(p_mpa: np.ndarray, n_rpm: np.ndarray) -> np.ndarray:
    """Noise-free friction torque [N·m] of the torque channel."""
    mu = MU_HYDRO + (MU_MIXED - MU_HYDRO) * (PRESSURES_MPA[0] / p_mpa) * np.exp(-n_rpm / STRIBECK_RPM)
    return mu * load_from_pressure(p_mpa) * R_B


def water_temperature(t: np.ndarray) -> np.ndarray:
    """Noise-free water temperature [°C]: ~20 °C, slowly drifting."""
    return (TEMP_START_C + TEMP_RISE_C * t / DURATION_S
            + TEMP_WAVE_C * np.sin(2.0 * np.pi * t / TEMP_WAVE_S))


# --- injected special frames (log-relative seconds) -------------------------------------------------
BUS_OFF_START_S = 95.25  # in the 60 r/min hold at 0.3 MPa
BUS_OFF_DURATION_S = 1.5  # no frames at all in [start, start + duration)
ERROR_FRAME_TIMES_S = (95.1003, 95.1702, 95.2304)  # the error burst that drives the node bus-off
REMOTE_FRAME_TIMES_S = (12.3456, 104.5005)  # remote requests of ShaftSpeed (DLC 8, no data)
#: (t, arbitration id, extended) of frames whose ID is not in the DBC
UNKNOWN_FRAMES = ((5.5002, 0x7E0, False), (5.5051, 0x7E8, False), (33.0007, 0x18FF1234, True),
                  (63.0004, 0x18FF1234, True), (120.7503, 0x0CF00400, True))
SHORT_FRAME_TIMES_S = (44.4441, 127.2502)  # ShaftSpeed truncated to DLC 1 (first byte only)
SHORT_FRAME_DLC = 1

INJECTED: dict[str, dict[str, Any]] = {
    "bus_off": {"start_s": BUS_OFF_START_S, "duration_s": BUS_OFF_DURATION_S,
                "end_s": BUS_OFF_START_S + BUS_OFF_DURATION_S},
    "error_frames": {"count": len(ERROR_FRAME_TIMES_S), "times_s": ERROR_FRAME_TIMES_S},
    "remote_frames": {"count": len(REMOTE_FRAME_TIMES_S), "times_s": REMOTE_FRAME_TIMES_S,
                      "message": "ShaftSpeed", "arbitration_id": 0x101},
    "unknown_ids": {"count": len(UNKNOWN_FRAMES), "times_s": tuple(f[0] for f in UNKNOWN_FRAMES),
                    "ids": tuple(f[1] for f in UNKNOWN_FRAMES),
                    "extended": tuple(f[2] for f in UNKNOWN_FRAMES)},
    "short_frames": {"count": len(SHORT_FRAME_TIMES_S), "times_s": SHORT_FRAME_TIMES_S,
                     "message": "ShaftSpeed", "arbitration_id": 0x101, "dlc": SHORT_FRAME_DLC},
}


def _quantise(t: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(t, dtype=float) / TIME_QUANTUM_S) * TIME_QUANTUM_S


def _in_bus_off(t: np.ndarray) -> np.ndarray:
    return (t >= BUS_OFF_START_S) & (t < BUS_OFF_START_S + BUS_OFF_DURATION_S)


def _stream_times(name: str, rng: np.random.Generator) -> np.ndarray:
    rate, phase = STREAMS[name]
    k = np.arange(int(np.floor((DURATION_S - phase) * rate)) + 1)
    t = phase + k / rate + rng.uniform(-JITTER_S, JITTER_S, k.size)
    if phase == 0.0:
        t[0] = 0.0  # the log starts exactly on EPOCH
    return _quantise(np.clip(t, 0.0, DURATION_S))


def build_frames(db: Any) -> tuple[list[Any], dict[str, int]]:
    """All frames of the log in time order (python-can Messages), and the count of every kind."""
    import can

    rng = np.random.default_rng(SEED)
    rows: list[tuple[float, int, Any]] = []  # (t, tie-break order, Message)
    counts: dict[str, int] = {}

    def add(t: float, **kw: Any) -> None:
        kw.setdefault("is_extended_id", False)  # python-can's default is True
        rows.append((float(t), len(rows), can.Message(timestamp=EPOCH + float(t), channel=CHANNEL, **kw)))

    for name in STREAMS:
        t = _stream_times(name, rng)
        p, n = programme(t)
        if name == "ShaftSpeed":
            values = [{"Speed": v, "Direction": 0}
                      for v in np.clip(n + rng.normal(0.0, SPEED_NOISE_RPM, t.size), 0.0, None)]
        elif name == "ShaftTorque":
            torque = friction_torque(p, n) + rng.normal(0.0, TORQUE_NOISE_NM, t.size)
            values = [{"Torque": v} for v in torque]
        elif name == "BearingLoad":
            pressure = np.clip(p + rng.normal(0.0, PRESSURE_NOISE_MPA, t.size), 0.0, None)
            load_cmd = np.rint(load_from_pressure(p)).astype(int)
            values = [{"LoadingPressure": v, "LoadCmd": int(w)}
                      for v, w in zip(pressure, load_cmd, strict=True)]
        else:
            temp = water_temperature(t) + rng.normal(0.0, TEMP_NOISE_C, t.size)
            values = [{"Temperature": v} for v in temp]
        msg = db.get_message_by_name(name)
        keep = ~_in_bus_off(t)
        for ti, vi, ok in zip(t, values, keep, strict=True):
            if ok:
                add(ti, arbitration_id=msg.frame_id, dlc=msg.length, data=msg.encode(vi))
        counts[name] = int(keep.sum())

    speed = db.get_message_by_name("ShaftSpeed")
    for t in ERROR_FRAME_TIMES_S:
        add(t, is_error_frame=True, arbitration_id=0, dlc=0)
    for t in REMOTE_FRAME_TIMES_S:
        add(t, arbitration_id=speed.frame_id, is_remote_frame=True, dlc=speed.length)
    for t, fid, ext in UNKNOWN_FRAMES:
        payload = rng.integers(0, 256, 8, dtype=np.uint8).tobytes()
        add(t, arbitration_id=fid, is_extended_id=ext, dlc=8, data=payload)
    for t in SHORT_FRAME_TIMES_S:
        n = float(programme(np.array([t]))[1][0])
        data = speed.encode({"Speed": n, "Direction": 0})[:SHORT_FRAME_DLC]
        add(t, arbitration_id=speed.frame_id, dlc=SHORT_FRAME_DLC, data=data)
    counts.update(error_frames=len(ERROR_FRAME_TIMES_S), remote_frames=len(REMOTE_FRAME_TIMES_S),
                  unknown_ids=len(UNKNOWN_FRAMES), short_frames=len(SHORT_FRAME_TIMES_S))
    specials = [r[0] for r in rows[sum(counts[m] for m in STREAMS):]]
    if any(_in_bus_off(np.asarray(specials))):
        raise ValueError("an injected frame falls into the bus-off gap")
    rows.sort(key=lambda r: (r[0], r[1]))
    return [r[2] for r in rows], counts


_DAYS = ("Mon", "Tue", "Wed", "Thu", "Fri", "Sat", "Sun")
_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")


def asc_date(timestamp: float) -> str:
    """ASC header date of a Unix time, in UTC and English names (locale-independent)."""
    d = datetime.fromtimestamp(timestamp, tz=UTC)
    return (f"{_DAYS[d.weekday()]} {_MONTHS[d.month - 1]} {d.day:02d} "
            f"{d:%H:%M:%S}.{d.microsecond // 1000:03d} {d.year}")


def _asc_writer_class() -> type:
    import can

    class FixedDateASCWriter(can.ASCWriter):
        """ASCWriter that writes EPOCH (UTC) as the file date and trigger-block start, not the clock."""

        def _format_header_datetime(self, dt: datetime) -> str:
            return asc_date(EPOCH)

    return FixedDateASCWriter


def write_logs(out: Path) -> dict[str, Any]:
    """Generate the frames and write ``out/rig_log.blf`` and ``out/rig_log.asc``; return a summary."""
    import can
    import cantools

    out.mkdir(parents=True, exist_ok=True)
    db = cantools.database.load_file(str(DBC_PATH))
    frames, counts = build_frames(db)
    paths = {"blf": out / BLF_NAME, "asc": out / ASC_NAME}
    writers = [can.BLFWriter(paths["blf"]), _asc_writer_class()(paths["asc"])]
    try:
        for msg in frames:
            for w in writers:
                w.on_message_received(msg)
    finally:
        for w in writers:
            w.stop()
    return {"frames": counts, "total": len(frames), "first_s": frames[0].timestamp - EPOCH,
            "last_s": frames[-1].timestamp - EPOCH, "duration_s": DURATION_S,
            "sizes": {k: p.stat().st_size for k, p in paths.items()}, "paths": paths}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE, help="output folder (default: this script's folder)")
    args = ap.parse_args(argv)
    if args.out.exists() and not args.out.is_dir():
        ap.error(f"--out {args.out}: a file of that name exists")
    s = write_logs(args.out)
    print(f"rig log: {s['total']} frames, t = {s['first_s']:.6f} … {s['last_s']:.6f} s "
          f"(programme {s['duration_s']:g} s from EPOCH {EPOCH:.1f})")
    for kind, n in s["frames"].items():
        print(f"  {kind:<14} {n:>7}")
    print(f"  bus-off gap    {BUS_OFF_START_S:g} … {BUS_OFF_START_S + BUS_OFF_DURATION_S:g} s (no frames)")
    for kind, size in s["sizes"].items():
        note = "  ** above 2 MB **" if size > SIZE_LIMIT_BYTES else ""
        print(f"  {s['paths'][kind]}: {size / 1024:.1f} KiB{note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
