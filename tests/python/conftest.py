"""Shared helpers of the Python module's tests: the program and sources (from CTest's environment, or the ci
build tree), running the CLI, reading what a run wrote."""
import json
import os
import shlex
import subprocess
import sys

import pytest

SOURCE_DIR = os.environ.get("DLSM_SOURCE_DIR", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
BINARY = os.environ.get("DLSM_BINARY", os.path.join(SOURCE_DIR, "build", "ci", "apps", "dlsm", "dlsm"))
UNIT_TESTS = os.environ.get("DLSM_UNIT_TESTS", os.path.join(SOURCE_DIR, "build", "ci", "tests", "dlsm_unit_tests"))
if "dlsm" not in sys.modules:
    sys.path.insert(0, os.environ.get("DLSM_PYTHON_DIR", os.path.join(SOURCE_DIR, "build", "ci", "python")))

import dlsm  # noqa: E402

dlsm.set_log_level("warn")


def source(*parts):
    return os.path.join(SOURCE_DIR, *parts)


def run_cli(*args, check=True):
    """Runs `dlsm ARGS`; returns (exit code, stdout + stderr)."""
    r = subprocess.run([BINARY, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"dlsm {shlex.join(args)} exited with {r.returncode}:\n{r.stdout}")
    return r.returncode, r.stdout


def summary(out):
    with open(os.path.join(out, "summary.json")) as fh:
        return json.load(fh)


def read(path):
    with open(path, "rb") as fh:
        return fh.read()


def assert_same_run(a, b):
    """The two output directories hold bitwise the same run (as the Restart tests compare)."""
    for f in ("history.csv", "broken_bonds.csv"):
        assert read(os.path.join(a, f)) == read(os.path.join(b, f)), f
    sa, sb = summary(a), summary(b)
    assert sa["state_digest"] == sb["state_digest"]
    assert sa["monitors"] == sb["monitors"]
    assert sa["global"] == sb["global"]
    assert sa["steps"] == sb["steps"]
    assert [s.get("end") for s in sa["stages"]] == [s.get("end") for s in sb["stages"]]


@pytest.fixture
def tmp(tmp_path):
    return str(tmp_path)
