"""The README says what CI runs, and what the FMU is (issue 6 tests 3 and 4)."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def _commands():
    spec = importlib.util.spec_from_file_location("readme_commands", ROOT / ".ci" / "readme_commands.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.quickstart(README.read_text())


def test_quickstart_is_exactly_two_commands():
    demo, test = _commands()
    assert demo == "pip install . && wlbfmu demo"
    assert test == "pip install -e '.[test]' && python -m pytest -q"


def test_ci_runs_the_readme_test_command():
    """.ci/run evaluates the command it reads from the README, not a copy of it."""
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'python .ci/readme_commands.py test' in ci
    assert 'eval "${test_command}"' in ci
    assert "python3 -m venv" in ci  # a fresh virtual environment


def test_readme_fmu_variables_are_the_fmus(bearing_fmu):
    """The README's variable table equals the one generated from a freshly built FMU."""
    from wlbfmu.fmu.variables import readme_block, variables_markdown

    assert readme_block(README.read_text()) == variables_markdown(bearing_fmu)


@pytest.mark.slow
def test_demo_from_a_clean_checkout_in_a_fresh_venv(tmp_path):
    """The README's first command, verbatim, in a fresh venv on a clean clone of this checkout's HEAD."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs git and a repository")
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    env = {**os.environ, "PATH": f"{venv / 'bin'}{os.pathsep}{os.environ['PATH']}", "VIRTUAL_ENV": str(venv)}
    env.pop("PYTHONPATH", None)
    demo, _ = _commands()
    proc = subprocess.run(["bash", "-c", demo], cwd=clone, env=env, capture_output=True, text=True,
                          timeout=1200, check=False)
    assert proc.returncode == 0, (proc.stdout[-1500:], proc.stderr[-3000:])
    out = clone / "wlbfmu-demo"
    report = (out / "report.md").read_text()
    assert "## Start-up and shut-down" in report
    assert "## Rig log replay" in report
    for png in ("startup.png", "replay.png"):
        assert (out / png).stat().st_size > 1000
    assert (out / "WlbfmuBearing.fmu").is_file()


def _readme_wlbfmu_commands() -> list[list[str]]:
    """Every `wlbfmu ...` command in the README's bash blocks (continuations joined)."""
    import re
    import shlex

    cmds = []
    for block in re.findall(r"```bash\n(.*?)```", README.read_text(), flags=re.S):
        text = block.replace("\\\n", " ")
        for line in text.splitlines():
            for part in line.split("&&"):
                part = part.split("#")[0].strip()
                if part.startswith("wlbfmu "):
                    cmds.append(shlex.split(part)[1:])
    return cmds


def test_readme_wlbfmu_commands_parse():
    """The copyable commands in the README are valid for the command line as built."""
    from wlbfmu.cli import build_parser

    cmds = _readme_wlbfmu_commands()
    assert len(cmds) >= 8
    names = {c[0] for c in cmds}
    assert {"demo", "build", "map", "sweep", "replay", "monitor"} <= names
    parser = build_parser()
    for args in cmds:
        parser.parse_args(args)  # argparse exits (SystemExit) on an unknown option
