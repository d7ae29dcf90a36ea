"""CAN bridge: frame order. An isolated timestamp glitch costs only its frame; a log written in
per-ID blocks (all of one ID, then all of the next, as some PCAN .trc exports) loses no frame."""

from __future__ import annotations

import numpy as np
import pytest

from wlbfmu.canbridge.api import replay_log

from .can_helpers import DBC, MAPS, msg, rig_db, steady, write_log


@pytest.fixture(scope="module")
def db():
    return rig_db()


@pytest.fixture(scope="module")
def clean(db):
    return steady(db, 4.0, speed=120.0, t0=1000.0)


@pytest.fixture(scope="module")
def clean_result(bearing_fmu, clean):
    return replay_log(list(clean), DBC, bearing_fmu, MAPS)


def test_a_forward_glitch_costs_only_its_frame(bearing_fmu, db, clean, clean_result):
    glitch = msg(clean[100].timestamp + 1000.0, 0x101,
                 db.encode_message("ShaftSpeed", {"Speed": 20.0, "Direction": 0}))
    frames = [*clean[:101], glitch, *clean[101:]]
    r = replay_log(iter(frames), DBC, bearing_fmu, MAPS)
    assert r.counts["time_glitch"] == 1
    assert r.counts["time_reversal"] == 0
    assert r.counts["decoded"] == clean_result.counts["decoded"]
    assert r.gaps == []
    np.testing.assert_array_equal(r.t, clean_result.t)
    np.testing.assert_array_equal(r.outputs["lambda_max"], clean_result.outputs["lambda_max"])


def test_a_real_gap_is_not_a_glitch(bearing_fmu, db):
    frames = [*steady(db, 1.0), *steady(db, 1.0, t0=3.0)]
    r = replay_log(iter(frames), DBC, bearing_fmu, MAPS)
    assert r.counts["time_glitch"] == 0
    assert len(r.gaps) == 1


@pytest.mark.parametrize("suffix", [".csv", ".blf", ".trc", None])
def test_a_block_ordered_log_loses_no_frame(bearing_fmu, tmp_path, clean, clean_result, suffix):
    blocks = sorted(clean, key=lambda m: m.arbitration_id)  # stable: time order within each ID
    source = blocks if suffix is None else write_log(tmp_path / f"blocks{suffix}", blocks)
    r = replay_log(source, DBC, bearing_fmu, MAPS)
    assert r.counts["time_reversal"] == 0
    assert r.counts["decoded"] == clean_result.counts["decoded"] == len(clean)
    assert r.reordered
    assert abs(r.t.size - clean_result.t.size) <= 1  # TRC/CSV store µs: a step may shift
    n = min(r.t.size, clean_result.t.size)
    np.testing.assert_allclose(r.outputs["lambda_max"][:n], clean_result.outputs["lambda_max"][:n],
                               rtol=1e-6, atol=1e-9)


def test_the_text_report_says_the_log_was_reordered(bearing_fmu, tmp_path, capsys, clean):
    """``reordered`` was in summary.json only; the printed report says it too."""
    from wlbfmu.cli import main

    from .can_helpers import cli_args

    path = write_log(tmp_path / "blocks.asc", sorted(clean, key=lambda m: m.arbitration_id))
    assert main(cli_args(path, bearing_fmu)) == 0
    out = capsys.readouterr().out
    (line,) = [x for x in out.splitlines() if "reordered" in x]
    assert "sorted by timestamp" in line
    in_order = write_log(tmp_path / "in_order.asc", clean)
    assert main(cli_args(in_order, bearing_fmu)) == 0
    assert "reordered" not in capsys.readouterr().out
