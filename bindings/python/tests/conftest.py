"""Shared fixtures: the built-in VFD panel, the case study, the 50-step
plan, and the Rust CLI binary (built with cargo) for cross-checks."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent.parent
sys.path.insert(0, str(HERE.parent / "bench"))

import panelshield as ps  # noqa: E402
from plans import CASE_STUDY_GOAL, CASE_STUDY_INSTRUCTION, case_study_plan, fifty_step_plan  # noqa: E402,F401


@pytest.fixture(scope="session")
def vfd() -> ps.Panel:
    return ps.Panel.builtin("vfd")


@pytest.fixture(scope="session")
def shield(vfd) -> ps.Shield:
    return ps.Shield(vfd)


@pytest.fixture()
def case_plan():
    return case_study_plan()


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `panelshield` CLI: $PANELSHIELD_CLI, or built by cargo (debug)."""
    env = os.environ.get("PANELSHIELD_CLI")
    if env:
        return Path(env)
    subprocess.run(
        ["cargo", "build", "--quiet", "--bin", "panelshield"],
        cwd=REPO,
        check=True,
    )
    exe = REPO / "target" / "debug" / "panelshield"
    assert exe.exists(), exe
    return exe


def run_cli(cli: Path, *args: str, stdin: str | None = None):
    """Run the CLI with `--format json`; (exit code, parsed stdout or None, stderr)."""
    p = subprocess.run(
        [str(cli), "--format", "json", *args],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=120,
    )
    out = json.loads(p.stdout) if p.stdout.strip() else None
    return p.returncode, out, p.stderr
