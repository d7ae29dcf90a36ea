"""The replay's files: every file whole, and one run's set when two runs share an ``--out``.

Two replays given one ``--out`` at once left files interleaved from both (the last writer wins
per write): a summary of one run beside the CSV of the other, or invalid JSON.
"""

from __future__ import annotations

import csv
import json
import threading

import pytest

from wlbfmu.canbridge import outputs
from wlbfmu.canbridge.api import replay_log

from .can_helpers import DBC, MAPS, rig_db, steady

#: How long the first run waits inside its writing for the second run to finish [s]. With the
#: folder lock the second cannot start, so the first waits this long and goes on.
WAIT_S = 3.0


@pytest.fixture(scope="module")
def two_results(bearing_fmu):
    db = rig_db()
    return (replay_log(steady(db, 1.0), DBC, bearing_fmu, MAPS),
            replay_log(steady(db, 2.0), DBC, bearing_fmu, MAPS))


def _steps_in(folder) -> tuple[int, int]:
    """(steps the summary states, data rows of the CSV)."""
    summary = json.loads((folder / "summary.json").read_text())
    with (folder / "replay.csv").open(newline="") as fh:
        rows = sum(1 for _ in csv.reader(fh)) - 1  # less the header
    return summary["steps"], rows


def test_two_runs_writing_one_folder_leave_one_whole_set(two_results, tmp_path, monkeypatch):
    a, b = two_results
    assert a.t.size != b.t.size  # the premise: the two sets can be told apart
    folder = tmp_path / "out"
    folder.mkdir()
    a_writing, b_done = threading.Event(), threading.Event()
    plot = outputs.write_plot

    def paused_plot(result, path, title=""):
        if result is a:  # A stops between its CSV and its PNG until B has written (or WAIT_S)
            a_writing.set()
            b_done.wait(WAIT_S)
        return plot(result, path, title)

    monkeypatch.setattr(outputs, "write_plot", paused_plot)
    first = threading.Thread(target=outputs.write_outputs, args=(a, folder))
    first.start()
    assert a_writing.wait(30)

    def second():
        outputs.write_outputs(b, folder)
        b_done.set()

    other = threading.Thread(target=second)
    other.start()
    first.join(60)
    other.join(60)
    assert _steps_in(folder) == (b.t.size, b.t.size)  # B's set, whole: B wrote last
    assert not list(folder.glob(".*partial*"))  # no temporary file left


def test_a_failed_write_keeps_the_previous_file(two_results, tmp_path, monkeypatch):
    """A write that fails part-way leaves the file it would have replaced as it was."""
    a, b = two_results
    path = outputs.write_summary(a, tmp_path / "summary.json")
    before = path.read_text()

    write = outputs.Path.write_text

    def broken(self, text, *args, **kw):  # a full disk: the first bytes go out, then it fails
        write(self, text[:10], *args, **kw)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(outputs.Path, "write_text", broken)
    with pytest.raises(OSError, match="No space"):
        outputs.write_summary(b, path)
    assert path.read_text() == before
    assert not list(tmp_path.glob(".*partial*"))
