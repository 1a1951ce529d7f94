"""scripts/setup.sh is quiet (issue 8, item 11): one line per step with its time, the tools'
output in .venv/setup.log, its tail and the log's path only when a step fails; stamps, the
up-to-date fast path, SETUP_FORCE and exit codes as before.

The script runs on a scratch copy of the repository's layout with a stand-in interpreter:
`python -m venv` and `python -m pip` are faked (pip prints 120 lines, as the real one prints
hundreds), everything else goes to this interpreter.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

FAKE_PYTHON = r'''#!/usr/bin/env bash
if [[ "$1" == "-m" && "$2" == "venv" ]]; then
    mkdir -p "$3/bin" && cp "$0" "$3/bin/python" && echo "fake venv in $3" && exit 0
fi
if [[ "$1" == "-m" && "$2" == "pip" ]]; then
    for i in $(seq 1 120); do echo "Collecting fake-package-$i"; done
    echo "fake pip: $*"
    if [[ -n "${FAKE_FAIL:-}" && "$*" == *"$FAKE_FAIL"* ]]; then
        echo "ERROR: fake failure of $FAKE_FAIL" >&2
        exit 7
    fi
    if [[ "$*" == *./tether_msgs* ]]; then
        d="$(dirname "$0")/../share/ament_index/resource_index/packages"
        mkdir -p "$d" && touch "$d/tether_msgs"
    fi
    exit 0
fi
exec @REAL@ "$@"
'''


@pytest.fixture
def scratch(tmp_path) -> Path:
    for tool in ("cmake", "git", "sha256sum"):
        if shutil.which(tool) is None:
            pytest.skip(f"{tool} not found")
    if not (shutil.which("c++") or shutil.which("g++")):
        pytest.skip("no C++ compiler")
    root = tmp_path / "repo"
    (root / "scripts").mkdir(parents=True)
    shutil.copy(REPO / "scripts" / "setup.sh", root / "scripts" / "setup.sh")
    (root / "requirements.txt").write_text("numpy\n")
    (root / "pyproject.toml").write_text("[project]\nname = 'x'\n")
    (root / "tether_msgs").mkdir()
    (root / "tether_msgs" / "package.xml").write_text("<package/>\n")
    (root / "tether_msgs" / "pyproject.toml").write_text("[project]\nname = 'y'\n")
    subprocess.run(["git", "init", "-q", str(root)], check=True, timeout=30)
    fake = tmp_path / "python3.11"
    fake.write_text(FAKE_PYTHON.replace("@REAL@", sys.executable))
    fake.chmod(0o755)
    return root


def _setup(root: Path, **env) -> subprocess.CompletedProcess:
    full = {k: v for k, v in os.environ.items() if k not in ("SETUP_FORCE", "FAKE_FAIL")}
    full.update(PYTHON=str(root.parent / "python3.11"), **env)
    return subprocess.run(["bash", str(root / "scripts" / "setup.sh")], env=full, cwd=root,
                          capture_output=True, text=True, timeout=120)


def test_a_first_setup_prints_one_line_per_step_and_logs_the_rest(scratch):
    proc = _setup(scratch)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    assert "Collecting" not in proc.stdout + proc.stderr and proc.stderr == ""
    assert all(line.startswith("[setup] ") for line in lines), lines
    assert len(lines) <= 7, lines
    import re

    for name in ("venv", "pip upgrade", "requirements", "tether_msgs", "project"):
        assert any(re.fullmatch(rf"\[setup\] {re.escape(name)}.* \.\.\. \d+ s", x)
                   for x in lines), (name, lines)
    log = (scratch / ".venv" / "setup.log").read_text()
    assert "Collecting fake-package-120" in log
    assert "fake pip: -m pip install -r requirements.txt" in log
    assert str(scratch / ".venv" / "setup.log") in lines[-1]

    # up to date: one line, the log of the run that did the work is kept
    again = _setup(scratch)
    assert again.returncode == 0 and again.stdout.splitlines() == [
        f"[setup] everything up to date ({scratch / '.venv'})"], again.stdout
    assert (scratch / ".venv" / "setup.log").read_text() == log


def test_a_failing_step_shows_its_tail_and_the_log_and_keeps_the_exit_code(scratch):
    assert _setup(scratch).returncode == 0
    stamp = (scratch / ".venv" / ".setup-stamp.tether_msgs").read_text()
    (scratch / "tether_msgs" / "a.msg").write_text("float64 x\n")  # tether_msgs changed
    proc = _setup(scratch, FAKE_FAIL="./tether_msgs")
    assert proc.returncode == 7, proc.stdout + proc.stderr
    assert "[setup] requirements: up to date" in proc.stdout
    assert 'step "tether_msgs' in proc.stderr and "failed (exit 7)" in proc.stderr
    assert "ERROR: fake failure of ./tether_msgs" in proc.stderr  # the tail of the tool's output
    assert f"full log: {scratch / '.venv' / 'setup.log'}" in proc.stderr
    assert len(proc.stderr.splitlines()) < 40
    assert "[setup] project" not in proc.stdout  # the run stopped at the failed step
    assert (scratch / ".venv" / ".setup-stamp.tether_msgs").read_text() == stamp
    assert not (scratch / ".venv" / ".setup-stamp").exists()
    # SETUP_FORCE redoes every step, and succeeds once the tool does
    forced = _setup(scratch, SETUP_FORCE="1")
    assert forced.returncode == 0, forced.stderr
    assert "up to date" not in forced.stdout
    steps = [x.split(" ... ")[0] for x in forced.stdout.splitlines() if " ... " in x]
    assert steps == ["[setup] pip upgrade", "[setup] requirements",
                     "[setup] tether_msgs (rosidl build, about half a minute)", "[setup] project"]
