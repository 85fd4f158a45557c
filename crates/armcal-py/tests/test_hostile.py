"""The hostile-input corpus (tests/bad-inputs/hostile, issue 24) through the Python
package: every case raises armcal.InputError (or the error it names) with the CLI's
message, never a panic, a crash or a bare TypeError; no file is written or changed.

Each case runs in its own interpreter, so that a crash (the deep URDF once segfaulted
Python) fails the case instead of the whole session."""

import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    tomllib = None

import armcal

CORPUS = pathlib.Path(__file__).resolve().parents[3] / "tests" / "bad-inputs" / "hostile"

RUNNER = r"""
import json, sys
import numpy as np
import armcal
d = sys.argv[1]
try:
    eval(sys.argv[2])
    print(json.dumps({"raised": None}))
except BaseException as e:
    print(json.dumps({"raised": type(e).__name__, "message": str(e),
                      "input_error": isinstance(e, armcal.InputError)}))
"""


def cases():
    if tomllib is None:
        return []
    with open(CORPUS / "cases.toml", "rb") as f:
        return [c for c in tomllib.load(f)["case"] if "py" in c]


def snapshot(d):
    return {p.name: p.read_bytes() for p in sorted(d.iterdir()) if p.is_file()}


@pytest.mark.skipif(tomllib is None, reason="tomllib needs Python 3.11")
@pytest.mark.parametrize("case", cases(), ids=lambda c: c["name"])
def test_hostile_input(case, tmp_path):
    for p in CORPUS.iterdir():
        shutil.copy(p, tmp_path / p.name)
    if case.get("setup") == "fifo":
        os.mkfifo(tmp_path / "fifo.urdf")
    before = snapshot(tmp_path)
    run = subprocess.run(
        [sys.executable, "-c", RUNNER, str(tmp_path), case["py"]],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, f"the interpreter died ({run.returncode}): {run.stderr[-2000:]}"
    got = json.loads(run.stdout.strip().splitlines()[-1])
    expected = case.get("py_error", "InputError")
    assert got["raised"] == expected, got
    if expected == "InputError":
        assert got["input_error"]
    fragment = case.get("py_message", case["message"])
    assert fragment in got["message"], got["message"]
    assert "PanicException" not in got["message"]
    assert snapshot(tmp_path) == before


def test_an_output_that_is_an_input_is_refused(tmp_path):
    for f in ("arm.urdf", "arm.toml", "plan.csv", "errors.toml"):
        shutil.copy(CORPUS / f, tmp_path / f)
    arm = armcal.Arm.from_toml(tmp_path / "arm.toml")
    data = armcal.synth(arm, tmp_path / "plan.csv", tmp_path / "errors.toml", output=tmp_path / "meas.csv")
    before = snapshot(tmp_path)
    for call in (
        lambda: armcal.identify(arm, data, urdf_out=tmp_path / "arm.urdf"),
        lambda: armcal.identify(arm, tmp_path / "meas.csv", output=tmp_path / "meas.csv"),
        lambda: armcal.identify(arm, data, output=tmp_path / "arm.toml"),
        lambda: armcal.synth(arm, tmp_path / "plan.csv", tmp_path / "errors.toml", output=tmp_path / "plan.csv"),
        lambda: armcal.plan(arm, 12, output=tmp_path / "arm.toml"),
    ):
        with pytest.raises(armcal.InputError, match="writing it would destroy the input"):
            call()
    assert snapshot(tmp_path) == before


def test_whole_number_keywords_take_none_as_their_default():
    arm = armcal.Arm.from_toml(CORPUS / "arm.toml")
    a = armcal.plan(arm, 12, method="random")
    b = armcal.plan(arm, 12, method="random", seed=None, starts=None)
    c = armcal.plan(arm, 12, method="random", seed=1, starts=10)
    assert (a["poses"] == b["poses"]).all() and (a["poses"] == c["poses"]).all()
    import numpy as np

    assert armcal.plan(arm, np.int64(12), method="random")["m"] == 12
