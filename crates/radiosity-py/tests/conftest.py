"""Shared fixtures: the repository, the command-line binary the Python results are
compared with, and small solved Cornell boxes (kept small so that the suite stays within
seconds on two cores)."""

import os
import pathlib
import subprocess
import warnings

import pytest

import radiosity as rad

REPO = pathlib.Path(__file__).resolve().parents[3]

#: Elements of the Cornell box in the comparisons with the command line: small enough for
#: seconds, large enough for every object to have many elements.
SMALL = 300


@pytest.fixture(scope="session")
def cli():
    """The `radiosity` binary: $RADIOSITY_CLI, else the workspace's debug or release
    build. Fails (does not skip) when there is none: the comparisons are the point."""
    env = os.environ.get("RADIOSITY_CLI")
    candidates = [pathlib.Path(env)] if env else [
        REPO / "target" / "debug" / "radiosity",
        REPO / "target" / "release" / "radiosity",
    ]
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    pytest.fail(
        "no radiosity binary: build it first (cargo build -p radiosity-cli) or set "
        "RADIOSITY_CLI; looked at " + ", ".join(str(c) for c in candidates)
    )


def run_cli(cli, *args, cwd=None, check=True):
    """Run the binary; returns the completed process (text output)."""
    p = subprocess.run(
        [str(cli), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=600
    )
    if check and p.returncode != 0:
        raise AssertionError(f"radiosity {' '.join(map(str, args))} failed:\n{p.stderr}")
    return p


@pytest.fixture(scope="session")
def cornell():
    """The built-in Cornell box (its warning about the split red wall silenced)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rad.RadiosityWarning)
        return rad.cornell_box()


@pytest.fixture(scope="session")
def small(cornell):
    """The Cornell box solved at SMALL elements, with the CLI's other defaults."""
    return rad.solve(cornell, elements=SMALL)
