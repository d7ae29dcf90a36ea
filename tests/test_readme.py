"""The README says what CI runs, and what the FMU is; its quickstart works on a stock machine."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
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
    """Each command makes its own virtual environment: a PEP 668 system Python refuses bare pip."""
    demo, test = _commands()
    assert demo == "python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/wlbfmu demo"
    assert test == ("python3 -m venv .venv && .venv/bin/pip install -e '.[test]' "
                    "&& .venv/bin/python -m pytest -q --runslow -n auto --dist loadgroup")


def test_ci_runs_the_readme_test_command():
    """.ci/run evaluates the command it reads from the README, not a copy of it, and outside any
    activated environment (the README command brings its own)."""
    ci = (ROOT / ".ci" / "run").read_text()
    assert "python3 .ci/readme_commands.py test" in ci
    assert 'eval "${test_command}"' in ci
    assert "activate" not in ci.split("#!/usr/bin/env bash", 1)[1].split("set -euo", 1)[1]
    assert "ruff check ." in ci


def test_readme_fmu_variables_are_the_fmus(bearing_fmu):
    """The README's variable table equals the one generated from a freshly built FMU."""
    from wlbfmu.fmu.variables import readme_block, variables_markdown

    assert readme_block(README.read_text()) == variables_markdown(bearing_fmu)


#: Set in the environment of the quickstart test's inner run of the test command, so that run
#: does not start the quickstart test again.
_INNER = "WLBFMU_QUICKSTART_INNER"

#: The inner run of the test command is narrowed to these (through PYTEST_ADDOPTS, the command
#: itself runs as written): they import the installed package and parse every README command, which
#: is what the command's install has to make work. The whole suite from that command is what
#: .ci/run itself runs, in its own fresh clone.
_INNER_SELECTION = "tests/test_readme.py -k 'quickstart_is_exactly or readme_wlbfmu_commands_parse'"


def _system_python() -> str:
    """The machine's own interpreter (not a venv's, not pyenv's), Python 3.11 or later."""
    for cand in ("/usr/bin/python3", "/usr/local/bin/python3"):
        if not os.path.exists(cand):
            continue
        probe = subprocess.run([cand, "-c", "import sys, ensurepip; print(sys.version_info >= (3, 11))"],
                               capture_output=True, text=True, check=False)
        if probe.stdout.strip() == "True":
            return cand
    pytest.skip("needs a system python3 >= 3.11 with venv support (Debian: python3-venv)")


def _stock_env(python: str) -> dict[str, str]:
    """This environment as a stock machine's: PATH holds the system interpreter's folder and /bin,
    and nothing names a virtual environment, pyenv or a PYTHONPATH. Machine settings (pip's
    configuration, certificates, HOME for pip's cache) stay."""
    drop = ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME", "PYTEST_ADDOPTS", "CONDA_PREFIX")
    env = {k: v for k, v in os.environ.items() if k not in drop and not k.startswith(("PYENV", "CONDA"))}
    env["PATH"] = os.pathsep.join(dict.fromkeys([str(Path(python).parent), "/bin"]))
    return env


def _run(command: str, cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", command], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=1800, check=False)


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get(_INNER) == "1", reason="inside the quickstart test's own run")
def test_quickstart_on_the_system_python(tmp_path):
    """Both README commands, verbatim, one after the other in a fresh clone of this checkout's HEAD,
    with only the system interpreter on PATH and no activated virtual environment."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs git and a repository")
    python = _system_python()
    env = _stock_env(python)
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    assert _run("command -v python3", clone, env).stdout.strip() == str(Path(python).parent / "python3")

    stdlib = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_path('stdlib'))"],
                            capture_output=True, text=True, check=True).stdout.strip()
    marker = Path(stdlib, "EXTERNALLY-MANAGED")
    if marker.exists():  # the old quickstart fails here, so this machine is the case to pass
        bare = _run("python3 -m pip install --dry-run --no-deps .", clone, env)
        assert bare.returncode != 0
        assert "externally-managed-environment" in bare.stdout + bare.stderr

    demo, test = _commands()
    proc = _run(demo, clone, env)
    assert proc.returncode == 0, (proc.stdout[-1500:], proc.stderr[-3000:])
    out = clone / "wlbfmu-demo"
    report = (out / "report.md").read_text()
    assert "## Start-up and shut-down" in report
    assert "## Rig log replay" in report
    for png in ("startup.png", "replay.png"):
        assert (out / png).stat().st_size > 1000
    assert (out / "WlbfmuBearing.fmu").is_file()
    assert (out / "WlbfmuRig.fmu").is_file()  # the rig log goes through the rig bearing

    proc = _run(test, clone, {**env, _INNER: "1", "PYTEST_ADDOPTS": _INNER_SELECTION})
    assert proc.returncode == 0, (proc.stdout[-3000:], proc.stderr[-3000:])
    assert "2 passed" in proc.stdout, proc.stdout[-1500:]
    # the editable install points at the clone, not at this checkout (run from outside both, as
    # `python -c` puts its working folder first on sys.path)
    where = subprocess.run([str(clone / ".venv" / "bin" / "python"), "-c",
                            "import wlbfmu; print(wlbfmu.__file__)"],
                           capture_output=True, text=True, check=True, env=env, cwd=tmp_path).stdout.strip()
    assert Path(where).resolve().is_relative_to(clone.resolve())


def _readme_wlbfmu_commands() -> list[list[str]]:
    """Every `wlbfmu ...` command in the README's bash blocks (continuations joined)."""
    import re
    import shlex

    cmds = []
    for block in re.findall(r"```bash\n(.*?)```", README.read_text(), flags=re.S):
        text = block.replace("\\\n", " ")
        for line in text.splitlines():
            for part in line.split("&&"):
                part = part.split("#")[0].strip().removeprefix(".venv/bin/")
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
