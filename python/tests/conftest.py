"""Shared fixtures: the repository's scenarios and the `dps` binary the records are compared
with (``DPS_BIN``, else ``target/debug/dps``; `.ci/run` sets it)."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.dps")) + sorted(
    (ROOT / "scenarios" / "suite").glob("*.dps")
)


@pytest.fixture(autouse=True)
def in_root(monkeypatch):
    """Paths in records are as given: every test runs from the repository's root."""
    monkeypatch.chdir(ROOT)


def dps_bin():
    path = os.environ.get("DPS_BIN") or str(ROOT / "target" / "debug" / "dps")
    if not os.path.exists(path):
        if os.environ.get("CI"):
            pytest.fail(f"the dps binary is not at {path} (set DPS_BIN)")
        pytest.skip(f"no dps binary at {path} to compare with (set DPS_BIN)")
    return path


def cli(*args, check=True):
    """Run `dps ARGS` from the repository's root; (exit code, stdout, stderr)."""
    out = subprocess.run(
        [dps_bin(), *map(str, args)], cwd=ROOT, capture_output=True, text=True
    )
    if check and out.returncode != 0:
        raise AssertionError(f"dps {' '.join(map(str, args))}: {out.returncode}\n{out.stderr}")
    return out.returncode, out.stdout, out.stderr


def json_lines(text):
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def without_seconds(records):
    """Eval records with their wall times left out (the only field that differs by run)."""
    return [{k: v for k, v in r.items() if k != "seconds"} for r in records]
