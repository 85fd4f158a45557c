"""Exceptions: the CLI's exit codes become InputError / UnusableResultError / OSError, with
the CLI's messages; bad numpy input is an InputError, never a crash."""

import numpy as np
import pytest

import armcal

ERRORS = {"dl": [1.5, -0.6, -0.4, 0.7], "dq": [0.5, -0.5, 0.7, -0.3]}


@pytest.fixture(scope="module")
def arm(examples):
    return armcal.Arm.from_toml(examples / "paper-4link.toml")


def test_exception_classes():
    assert issubclass(armcal.InputError, ValueError)
    assert issubclass(armcal.UnusableResultError, Exception)
    assert not issubclass(armcal.UnusableResultError, ValueError)


def test_bad_robot_file_has_the_cli_message(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('lengths = [260.0, -1.0]\nsigma = 0.1\ncolour = "red"\n')
    code, msg = cli.error("plan", "--robot", str(bad), "--points", "4")
    assert code == 2
    with pytest.raises(armcal.InputError) as e:
        armcal.Arm.from_toml(bad)
    assert str(e.value) == msg
    assert "colour" in msg and "bad.toml:3" in msg


def test_missing_file_is_file_not_found(cli, tmp_path):
    missing = tmp_path / "none.toml"
    code, msg = cli.error("plan", "--robot", str(missing), "--points", "4")
    assert code == 2
    with pytest.raises(FileNotFoundError) as e:
        armcal.Arm.from_toml(missing)
    assert str(e.value) == msg


def test_unidentifiable_plan_has_the_cli_message(cli, examples, arm):
    code, msg = cli.error("plan", "--robot", str(examples / "paper-4link.toml"), "--points", "2")
    assert code == 1
    with pytest.raises(armcal.UnusableResultError) as e:
        armcal.plan(arm, m=2)
    assert str(e.value) == msg
    assert "at least 4 poses" in msg


def test_evaluate_does_not_raise_for_an_unidentifiable_plan(cli, examples, arm, tmp_path):
    plan = tmp_path / "p.csv"
    plan.write_text("q1,q2,q3,q4\n0,0,0,0\n10,20,30,40\n")
    r = cli.run("evaluate", "--robot", str(examples / "paper-4link.toml"), "--plan", str(plan), "--json", check=False)
    assert r.returncode == 1
    e = armcal.evaluate(arm, np.array([[0, 0, 0, 0], [10, 20, 30, 40]]))
    assert e["identifiable"] is False
    assert e["reason"] and "identify at most" in e["reason"]
    assert e["predicted"] is None


def test_identify_of_too_few_poses_is_unusable(arm):
    meas = armcal.synth(arm, np.array([[0, 90, 90, 90], [0, -90, 90, -90]]), errors=ERRORS, sigma=0.1)
    with pytest.raises(armcal.UnusableResultError, match="at least 4 poses"):
        armcal.identify(arm, meas)


@pytest.mark.parametrize("poses,what", [
    (np.zeros((3, 3)), "shape (3, 3)"),
    (np.zeros(4), "shape (4)"),
    (np.zeros((2, 2, 4)), "shape (2, 2, 4)"),
    (np.zeros((0, 4)), "no rows"),
    (np.array([["0", "1", "2", "3"]]), "dtype"),
    (np.array([[0, 1, 2, 3j]]), "dtype complex128"),
    (np.array([[None, 1, 2, 3]], dtype=object), "dtype object"),
    (np.array([[0.0, np.nan, 0.0, 0.0]]), "row 1, column 2 (`q2`)"),
    (np.array([[0.0, 1.0, 2.0, 3.0], [0.0, 0.0, np.inf, 0.0]]), "row 2, column 3 (`q3`)"),
    ([[0, 1, 2]], "shape (1, 3)"),
    ("not an array", "No such file"),
    ([[0, 1e9, 0, 0]], "plausible joint angle"),
])
def test_bad_poses(arm, poses, what):
    with pytest.raises((armcal.InputError, FileNotFoundError), match=None) as e:
        armcal.evaluate(arm, poses)
    assert what in str(e.value)


def test_integer_and_list_poses_are_accepted(arm):
    a = armcal.evaluate(arm, [[0, 90, 90, 90], [0, -90, -90, 90], [0, 90, -90, -90], [0, -90, 90, -90]])
    b = armcal.evaluate(arm, np.array([[0, 90, 90, 90], [0, -90, -90, 90], [0, 90, -90, -90], [0, -90, 90, -90]], dtype=np.int32))
    assert a["d_efficiency"] == b["d_efficiency"]


def test_poses_outside_the_limits(examples):
    scara = armcal.Arm.from_toml(examples / "scara-60deg.toml")
    with pytest.raises(armcal.InputError, match="outside the joint limits"):
        armcal.evaluate(scara, [[0, 90, 0, 0]] * 8)


@pytest.mark.parametrize("data,what", [
    (np.zeros((5, 4)), "expected (m, 6)"),
    ((np.zeros((5, 4)), np.zeros((4, 2))), "5 rows of joint angles but 4 rows of positions"),
    ((np.zeros((5, 4)), np.zeros((5, 3))), "data[1] (observations)"),
    (np.array([[0, 0, 0, 0, np.nan, 0.0]]), "column 5 (`x`)"),
])
def test_bad_measurements(arm, data, what):
    with pytest.raises(armcal.InputError) as e:
        armcal.identify(arm, data)
    assert what in str(e.value)


@pytest.mark.parametrize("errors,what", [
    ({"dl": [0, 0, 0]}, "errors[\"dl\"]: an array of shape (3)"),
    ({"dl": [0, 0, 0, 0]}, "the key `dq` is missing"),
    ({"dl": [0, 0, 0, 0], "dq": [0, 0, 0, 0], "bsae": [1, 2]}, "unknown key `bsae`"),
    ({"dl": [200, 0, 0, 0], "dq": [0, 0, 0, 0]}, "impossible for this arm"),
    ({"dl": [0, 0, 0, 0], "dq": [0, 0, 0, np.nan]}, "`dq[4]` = NaN"),
    ([1, 2], "give a dict"),
])
def test_bad_errors(arm, errors, what):
    with pytest.raises(armcal.InputError) as e:
        armcal.synth(arm, np.zeros((4, 4)), errors=errors)
    assert what in str(e.value)


@pytest.mark.parametrize("kw,what", [
    ({"lengths": [1.0, -2.0]}, "link 2: length -2"),
    ({"lengths": []}, "no links"),
    ({"lengths": [1.0, 2.0], "joint_min": [0.0]}, "joint_min"),
    ({"lengths": [1.0, 2.0], "joint_min": [0, 10], "joint_max": [0, 5]}, "greater than joint_max"),
    ({"lengths": [1.0, 2.0], "sigma": -1.0}, "sigma"),
    ({"lengths": [1.0, 2.0], "region": {"x": [0, 1]}}, "`y` is missing"),
    ({"lengths": "abc"}, "lengths"),
])
def test_bad_arm_keywords(kw, what):
    with pytest.raises(armcal.InputError) as e:
        armcal.Arm(**kw)
    assert what in str(e.value)


@pytest.mark.parametrize("kw,what", [
    ({"m": 0}, "m = 0 is out of range"),
    ({"m": 8, "points": 9}, "give one of them"),
    ({"m": 8, "method": "best"}, "`best` is not one of"),
    ({"m": 8, "criterion": "z"}, "`z` is not one of"),
    ({}, "give --points M"),
    ({"m": 8, "criterion": "test"}, "needs --test-poses"),
    ({"target_dl_std": -1.0}, "target_dl_std"),
])
def test_bad_plan_keywords(arm, kw, what):
    with pytest.raises(armcal.InputError) as e:
        armcal.plan(arm, **kw)
    assert what in str(e.value)


def test_sigma_is_needed_for_simulate():
    arm = armcal.Arm(lengths=[1.0, 1.0])
    with pytest.raises(armcal.InputError, match="no measurement sigma"):
        armcal.simulate(arm, [[0, 90], [0, -90], [90, 90]], errors={"dl": [0, 0], "dq": [0, 0]}, trials=10)


def test_repr_shows_the_arm(examples):
    a = armcal.Arm(lengths=[260, 180], joint_min=[-90, -60], joint_max=[90, 60], sigma=0.1, name="two")
    assert repr(a) == "Arm(name='two', lengths=[260.0, 180.0], joint_min=[-90.0, -60.0], joint_max=[90.0, 60.0], base_offset=False, sigma=0.1)"
    assert a.n == 2 and a.joint_max == [90.0, 60.0]
    p = armcal.Arm.from_toml(examples / "paper-4link.toml")
    assert repr(p).startswith("Arm(name='paper-4link', lengths=[260.0, 180.0, 120.0, 100.0]")


def test_outputs_are_written_only_on_success(arm, tmp_path):
    out = tmp_path / "plan.csv"
    svg = tmp_path / "plan.svg"
    with pytest.raises(armcal.UnusableResultError):
        armcal.plan(arm, m=2, output=out, svg=svg)
    assert list(tmp_path.iterdir()) == []
    p = armcal.plan(arm, m=8, output=out, svg=svg)
    assert out.read_text().splitlines()[0] == "q1,q2,q3,q4"
    assert len(out.read_text().splitlines()) == 9
    assert svg.read_text().lstrip().startswith("<svg")
    back = np.loadtxt(out, delimiter=",", skiprows=1)
    assert np.allclose(back, p["poses"], atol=1e-9)
