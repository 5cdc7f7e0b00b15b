"""Shared fixtures: the CLI binary (the independent route every Python
result is compared with) and its reference outputs."""

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# Keys of the CLI's JSON documents that are wall times or run bookkeeping,
# not results: excluded from the equality checks.
TIMING_KEYS = {"elapsed_s", "ism_elapsed_s", "surrogate_elapsed_s", "timings"}

# Samples per variable of the case-2 ISM that the Python, Dask and CLI
# routes are compared on (case 2 has one variable).
ISM_SAMPLES = 11


def cli_path() -> Path:
    p = os.environ.get("DUALRUB_CLI")
    if p:
        return Path(p)
    for prof in ("release", "debug"):
        q = REPO / "target" / prof / "dualrub"
        if q.exists():
            return q
    raise RuntimeError(
        "the dualrub CLI is needed: `cargo build --release -p dualrub` or set DUALRUB_CLI"
    )


def run_cli(*args, check=True):
    r = subprocess.run([str(cli_path()), *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"dualrub {' '.join(map(str, args))} failed: {r.stderr}")
    return r


def strip(doc, drop=()):
    """A JSON document without its timing keys (recursively) and `drop`."""
    if isinstance(doc, dict):
        return {k: strip(v, drop) for k, v in doc.items() if k not in TIMING_KEYS and k not in drop}
    if isinstance(doc, list):
        return [strip(v, drop) for v in doc]
    return doc


@pytest.fixture(scope="session")
def cli_ism_case2(tmp_path_factory):
    """`dualrub ism --case 2 --samples ISM_SAMPLES` output directory.

    11 samples, not the CLI's default 21: the equality checks of the
    Python and Dask routes against the CLI do not depend on the count,
    and each 21-sample ISM cost CI about 7 s (five of them ran)."""
    d = tmp_path_factory.mktemp("cli_ism2")
    run_cli("ism", "--case", "2", "--samples", ISM_SAMPLES, "--out", d, "--no-plots", "--no-checkpoint")
    return json.loads((d / "ism.json").read_text())


@pytest.fixture(scope="session")
def cli_uq_case2(tmp_path_factory):
    """`dualrub uq --case 2 --budget 40` output directory (the budget the
    default was before it became at least 120: the routes' equality does
    not depend on it, and the run splits the box once)."""
    d = tmp_path_factory.mktemp("cli_uq2")
    run_cli("uq", "--case", "2", "--budget", "40", "--out", d, "--no-plots")
    return d
