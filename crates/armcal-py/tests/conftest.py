"""Shared fixtures: the repository's examples and the CLI binary to compare against."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples"


def cli_path() -> pathlib.Path:
    """The `armcal` binary: $ARMCAL_CLI, else the workspace's debug or release build."""
    env = os.environ.get("ARMCAL_CLI")
    if env:
        return pathlib.Path(env)
    for profile in ("debug", "release"):
        p = ROOT / "target" / profile / "armcal"
        if p.exists():
            return p
    raise RuntimeError("no armcal binary: run `cargo build` first or set ARMCAL_CLI")


class Cli:
    """Runs the CLI and returns its JSON document, exit code and stderr."""

    def __init__(self, path: pathlib.Path):
        self.path = path

    def run(self, *args: str, check: bool = True) -> subprocess.CompletedProcess:
        r = subprocess.run([str(self.path), *args], capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"armcal {' '.join(args)} exited {r.returncode}: {r.stderr}")
        return r

    def json(self, *args: str) -> dict:
        return json.loads(self.run(*args, "--json").stdout)

    def error(self, *args: str) -> tuple[int, str]:
        """The exit code and the message (stderr without `armcal: error: `)."""
        r = self.run(*args, check=False)
        msg = r.stderr.strip()
        for prefix in ("armcal: error: ", "armcal: "):
            if msg.startswith(prefix):
                msg = msg[len(prefix):]
                break
        return r.returncode, msg


@pytest.fixture(scope="session")
def cli() -> Cli:
    return Cli(cli_path())


@pytest.fixture(scope="session")
def examples() -> pathlib.Path:
    return EXAMPLES
