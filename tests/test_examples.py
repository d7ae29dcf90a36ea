"""The examples run (reduced resolution) and write what they promise."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_paper_figures_quick(tmp_path: Path) -> None:
    script = ROOT / "examples" / "paper_figures.py"
    proc = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--quick", "--workers", "1"],
                          capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    expected = {"fig08_response_stable", "fig08_response_unstable", "fig09_load_mu", "fig11_roughness",
                "fig12_clearance", "fig14_groove_width", "fig16_speed"}
    assert set(summary["figures"]) == expected
    for fig in summary["figures"].values():
        for png in fig["png"]:
            assert Path(png).stat().st_size > 1000
    assert all(fig.get("failed", 0) == 0 for fig in summary["figures"].values())
