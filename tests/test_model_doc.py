"""docs/model.md is the repository's own model reference: its sections are numbered, and every
``docs/model.md §N`` cited in the repository names a section that exists."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "docs" / "model.md"
#: A citation of the model document: "docs/model.md §3" or "model.md §4.2"; §-lists such as
#: "docs/model.md §2–§3" or "§7, §12" cite every number listed.
CITATION = re.compile(r"model\.md\)?,?\s*((?:§\d+(?:\.\d+)?(?:\s*(?:[–,-]|and)\s*)?)+)")


def _sections() -> list[int]:
    return [int(n) for n in re.findall(r"^## (\d+)\. ", MODEL.read_text(encoding="utf-8"), flags=re.M)]


def test_sections_are_numbered_in_order():
    numbers = _sections()
    assert numbers == list(range(1, len(numbers) + 1))
    assert len(numbers) >= 14  # the deformation models have their own section


def test_contents_list_matches_the_headings():
    text = MODEL.read_text(encoding="utf-8")
    headings = re.findall(r"^## (\d+)\. (.+)$", text, flags=re.M)
    block = text.split("Contents:", 1)[1].split("\n## ", 1)[0]
    listed = re.findall(r"^(\d+)\. (.+)$", block, flags=re.M)
    assert listed == headings


def test_deformation_section_states_the_layer_model():
    """The bonded-layer compliance and both of its limits are written out (the solver cites them)."""
    text = MODEL.read_text(encoding="utf-8")
    sec = text.split("## 14. ", 1)[1].split("\n## ", 1)[0]
    for needle in ('"rigid"', '"winkler"', '"ifm"', "(3 − 4ν) sinh(2kh) − 2kh",
                   "(3 − 4ν) cosh(2kh) + 2(kh)² + 5 − 12ν + 8ν²", "2(1 − ν²)/(E|k|)",
                   "(1 + ν)(1 − 2ν) h/((1 − ν) E)"):
        assert needle in sec, needle


def _tracked_text_files() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("needs git and a repository")
    keep = (".py", ".md", ".toml", ".txt", ".dbc", ".cff", ".yaml", ".yml", ".cfg")
    return [ROOT / f for f in out.splitlines() if f.endswith(keep) and (ROOT / f).is_file()]


def test_every_citation_names_an_existing_section():
    sections = set(_sections())
    bad = []
    for path in _tracked_text_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for m in CITATION.finditer(text):
            for n in re.findall(r"§(\d+)", m.group(1)):
                if int(n) not in sections:
                    bad.append(f"{path.relative_to(ROOT)}: {m.group(0)!r}")
    assert bad == []
