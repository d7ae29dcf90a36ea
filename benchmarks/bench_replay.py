"""Replay of a 1-hour synthetic rig log (100 Hz per signal) through the bearing FMU.

1. Build a log: the rig programme of examples/rig/make_log.py (141 s) repeated to one hour, the
   four shaft-line messages each at 100 Hz (1.44 M frames), written as BLF. Not timed.
2. The floor, in the same run: python-can reading alone, then reading + cantools decoding (the
   bridge's FrameDecoder) with no FMU.
3. The full replay (`replay_log` at the default step 0.02 s, and at 0.01 s; maps
   W=BearingLoad.LoadCmd n=ShaftSpeed.Speed; default 0.1 s input filter) on
   an FMU built here on a coarse grid (or ``--fmu``): frames/s, simulated seconds per wall
   second, and where the time goes (read, decode, FMU stepping = the rest).
4. The fixed start-up of the command line: ``wlbfmu replay`` of a 0.1 s log (10 frames) in a
   fresh process, median wall time of 5 runs after one warm-up (which unpacks the FMU into the
   cache), ``startup_s``; also its CPU time, and the wall time with ``PYTHONDONTWRITEBYTECODE``
   set (every module compiled from source at every start, as in some CI environments). The
   machine's load average is printed beside it: on a shared machine wall time waits for a core.

    python benchmarks/bench_replay.py [--fmu fmus/build/WlbfmuBearing.fmu] [--minutes 60] [--startup-only]

The last line is one JSON object with ``seconds_per_log_hour`` and ``startup_s``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
RIG = ROOT / "examples" / "rig"
MAPS = ["W=BearingLoad.LoadCmd", "n=ShaftSpeed.Speed"]
TARGET_S = 60.0
STARTUP_TARGET_S = 1.0


from _options import existing_file, positive_float  # noqa: E402 - beside this script (run as a file)


def startup(fmu: Path, tmp: Path, runs: int = 5) -> dict:
    """Wall and CPU seconds of `wlbfmu replay` on a 10-frame log, medians of ``runs``."""
    import os
    import resource
    import statistics

    import can
    import cantools

    db = cantools.database.load_file(str(RIG / "rig.dbc"))
    log = tmp / "tiny.asc"
    with can.Logger(str(log)) as w:
        for k in range(5):
            for name, values in (("ShaftSpeed", {"Speed": 100.0, "Direction": 0}),
                                 ("BearingLoad", {"LoadingPressure": 0.2, "LoadCmd": 5000})):
                m = db.get_message_by_name(name)
                w.on_message_received(can.Message(timestamp=1.7e9 + 0.02 * k, arbitration_id=m.frame_id,
                                                  data=m.encode(values), is_extended_id=False))
    cmd = [sys.executable, "-m", "wlbfmu", "replay", str(log), "--dbc", str(RIG / "rig.dbc"), "--fmu",
           str(fmu), *(x for m in MAPS for x in ("--map", m)), "--json", "--quiet"]

    def timed(env) -> tuple[float, float]:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env, cwd=ROOT)
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)

    cached = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    timed(cached)  # warm-up: bytecode written, FMU unpacked into the cache
    runs_cached = [timed(cached) for _ in range(runs)]
    runs_source = [timed({**cached, "PYTHONDONTWRITEBYTECODE": "1"}) for _ in range(runs)]
    return {"startup_s": round(statistics.median(w for w, _ in runs_cached), 3),
            "startup_cpu_s": round(statistics.median(c for _, c in runs_cached), 3),
            "startup_s_no_bytecode": round(statistics.median(w for w, _ in runs_source), 3),
            "load_average": os.getloadavg()[0]}


def _programme():
    spec = importlib.util.spec_from_file_location("rig_make_log_bench", RIG / "make_log.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def make_log(path: Path, seconds: float) -> int:
    import can
    import cantools
    import numpy as np

    ml = _programme()
    db = cantools.database.load_file(str(RIG / "rig.dbc"))
    rng = np.random.default_rng(1)
    t = np.arange(0.0, seconds, 0.01)
    p, n = ml.programme(t % ml.DURATION_S)
    speed = np.clip(n + rng.normal(0, 0.3, t.size), 0, 3000)
    press = np.clip(p + rng.normal(0, 0.002, t.size), 0, 6.5)
    msgs = {name: db.get_message_by_name(name) for name in ("ShaftSpeed", "BearingLoad", "ShaftTorque",
                                                            "WaterTemp")}
    count = 0
    with can.BLFWriter(str(path)) as w:
        for i, ti in enumerate(t):
            ts = 1_700_000_000.0 + ti
            load = round(press[i] / 0.2 * 5120.0) if press[i] > 0 else 0
            for name, values in (("ShaftSpeed", {"Speed": speed[i], "Direction": 0}),
                                 ("BearingLoad", {"LoadingPressure": press[i], "LoadCmd": min(load, 65535)}),
                                 ("ShaftTorque", {"Torque": 20.0}), ("WaterTemp", {"Temperature": 20.0})):
                m = msgs[name]
                w.on_message_received(can.Message(timestamp=ts, arbitration_id=m.frame_id,
                                                  data=m.encode(values), is_extended_id=False))
                count += 1
    return count


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", type=existing_file)
    ap.add_argument("--minutes", type=positive_float, default=60.0, help="log length [min] (default 60)")
    ap.add_argument("--startup-only", action="store_true", help="only the command line's start-up")
    args = ap.parse_args()

    import can
    import cantools

    from wlbfmu.canbridge.api import replay_log
    from wlbfmu.canbridge.decode import FrameDecoder
    from wlbfmu.canbridge.mapping import parse_map, resolve_maps

    tmp = Path(tempfile.mkdtemp(prefix="bench_replay_"))
    fmu = args.fmu
    if fmu is None:
        subprocess.run([sys.executable, "-m", "wlbfmu", "build", "--loads", "1000:8000:8", "--speeds",
                        "10:2000:12", "--set", "grid.n_theta=64", "--set", "grid.n_axial=15", "--out",
                        str(tmp), "--workers", "2"], check=True, capture_output=True)
        fmu = tmp / "WlbfmuBearing.fmu"
    st = startup(fmu, tmp)
    verdict = "met" if st["startup_s"] < STARTUP_TARGET_S else "NOT met"
    print(f"start-up of `wlbfmu replay` (10-frame log): {st['startup_s']:.2f} s wall, "
          f"{st['startup_cpu_s']:.2f} s CPU (target < {STARTUP_TARGET_S:g} s: {verdict}); "
          f"{st['startup_s_no_bytecode']:.2f} s wall without bytecode caching; load average "
          f"{st['load_average']:.1f}")
    if args.startup_only:
        print(json.dumps({**st, "startup_target_s": STARTUP_TARGET_S}))
        return
    log = tmp / "hour.blf"
    t = time.perf_counter()
    frames = make_log(log, args.minutes * 60.0)
    size_mb = log.stat().st_size / 1e6
    print(f"log: {frames} frames, {args.minutes:g} min at 100 Hz per message, {size_mb:.1f} MB BLF "
          f"(made in {time.perf_counter() - t:.0f} s, not timed)")

    t = time.perf_counter()
    n_read = sum(1 for _ in can.LogReader(str(log)))
    read_s = time.perf_counter() - t
    db = cantools.database.load_file(str(RIG / "rig.dbc"))
    dec = FrameDecoder(db, resolve_maps([parse_map(m) for m in MAPS], db, 1.0))
    t = time.perf_counter()
    for msg in can.LogReader(str(log)):
        dec.decode(msg)
    read_decode_s = time.perf_counter() - t

    from wlbfmu.canbridge.replay import ReplaySettings

    out = {}
    for step in (0.02, 0.01):
        t = time.perf_counter()
        r = replay_log(log, RIG / "rig.dbc", fmu, MAPS, settings=ReplaySettings(step=step))
        total_s = time.perf_counter() - t
        log_s = float(r.t[-1])
        per_hour = total_s * 3600.0 / log_s
        fmu_s = total_s - read_decode_s
        out[step] = (per_hour, total_s, r.t.size)
        print(f"replay, step {step:g} s: {total_s:.1f} s for {log_s:.0f} s of log = {log_s / total_s:.0f} s "
              f"simulated per wall s, {n_read / total_s:,.0f} frames/s; {r.t.size} FMU steps")
        print(f"  split: read {read_s:.1f} s, decode {read_decode_s - read_s:.1f} s, FMU stepping and the "
              f"rest {fmu_s:.1f} s ({fmu_s / r.t.size * 1e6:.0f} us per step)")
        verdict = "met" if per_hour < TARGET_S else "NOT met"
        print(f"  per log hour: {per_hour:.1f} s (target < {TARGET_S:g} s: {verdict})")
    print(f"floor: read {read_s:.1f} s ({n_read / read_s:,.0f} frames/s); "
          f"read + decode {read_decode_s:.1f} s, i.e. {read_decode_s * 3600.0 / log_s:.1f} s per log hour")
    per_hour, total_s, steps = out[0.02]
    print(json.dumps({"seconds_per_log_hour": round(per_hour, 2), "step_s": 0.02, "target_s": TARGET_S,
                      "seconds_per_log_hour_step_0p01": round(out[0.01][0], 2),
                      "frames_per_s": round(n_read / total_s), "read_s": round(read_s, 2),
                      "read_decode_s": round(read_decode_s, 2), "replay_s": round(total_s, 2),
                      "fmu_steps": int(steps), "frames": n_read, **st, "startup_target_s": STARTUP_TARGET_S}))


if __name__ == "__main__":
    main()
