"""Python and the CLI's --json give the same numbers, to the last bit, on the same inputs."""

import math

import numpy as np
import pytest

import armcal

ERRORS = {"dl": [1.5, -0.6, -0.4, 0.7], "dq": [0.5, -0.5, 0.7, -0.3]}


def assert_same(py, js, where="result"):
    """Deep, exact equality of a Python result and a parsed JSON document: the same keys,
    and every number bit for bit (numpy arrays element by element; null rows as NaN)."""
    if isinstance(js, dict):
        assert isinstance(py, dict), f"{where}: {type(py)} is not a dict"
        assert set(py) == set(js), f"{where}: keys differ: {set(py) ^ set(js)}"
        for k in js:
            assert_same(py[k], js[k], f"{where}.{k}")
    elif isinstance(py, np.ndarray):
        expected = np.array([[math.nan] * py.shape[1] if r is None else r for r in js] if py.ndim == 2 else js, dtype=float)
        assert py.dtype == np.float64, f"{where}: dtype {py.dtype}"
        assert py.shape == expected.shape, f"{where}: shape {py.shape} != {expected.shape}"
        same = (py == expected) | (np.isnan(py) & np.isnan(expected))
        assert same.all(), f"{where}: {py} != {expected}"
    elif isinstance(js, list):
        assert isinstance(py, list) and len(py) == len(js), f"{where}: {py!r} != {js!r}"
        for i, (a, b) in enumerate(zip(py, js)):
            assert_same(a, b, f"{where}[{i}]")
    elif isinstance(js, float) or isinstance(py, float):
        assert float(py).hex() == float(js).hex(), f"{where}: {py!r} != {js!r}"
    else:
        assert py == js and type(py) is type(js), f"{where}: {py!r} != {js!r}"


@pytest.fixture(scope="module")
def files(tmp_path_factory, cli, examples):
    """A plan, measurements and an identified errors file made by the CLI."""
    d = tmp_path_factory.mktemp("cli")
    robot = str(examples / "paper-4link.toml")
    cli.run("plan", "--robot", robot, "--points", "8", "--output", str(d / "plan.csv"))
    cli.run("synth", "--robot", robot, "--plan", str(d / "plan.csv"), "--errors",
            str(examples / "paper-errors.toml"), "--seed", "7", "--output", str(d / "meas.csv"))
    cli.run("identify", "--robot", robot, "--data", str(d / "meas.csv"), "--output", str(d / "err.toml"))
    (d / "targets.csv").write_text("x,y\n300,200\n-100,350\n0,420\n")
    return d


def test_assert_same_can_fail():
    """The comparison itself notices a one-ulp difference, a missing key and a shape."""
    with pytest.raises(AssertionError):
        assert_same({"a": 1.0}, {"a": np.nextafter(1.0, 2.0)})
    with pytest.raises(AssertionError):
        assert_same({"a": 1.0}, {"a": 1.0, "b": None})
    with pytest.raises(AssertionError):
        assert_same({"a": np.zeros((2, 2))}, {"a": [[0.0, 0.0]]})


@pytest.mark.parametrize("robot,m,extra", [
    ("paper-4link.toml", 8, []),
    ("paper-4link.toml", 7, ["--method", "optimize", "--starts", "3"]),
    ("scara-60deg.toml", 12, []),
])
def test_plan(cli, examples, robot, m, extra):
    js = cli.json("plan", "--robot", str(examples / robot), "--points", str(m), *extra)
    arm = armcal.Arm.from_toml(examples / robot)
    kw = {"method": "optimize", "starts": 3} if extra else {}
    py = armcal.plan(arm, m=m, **kw)
    assert py["poses"].shape == (m, arm.n)
    assert_same(py, js)


def test_plan_for_a_target_accuracy(cli, examples):
    robot = examples / "paper-4link.toml"
    js = cli.json("plan", "--robot", str(robot), "--target-dl-std", "0.05")
    py = armcal.plan(armcal.Arm.from_toml(robot), target_dl_std=0.05)
    assert_same(py, js)


def test_evaluate(cli, examples, files):
    robot = examples / "paper-4link.toml"
    js = cli.json("evaluate", "--robot", str(robot), "--plan", str(files / "plan.csv"), "--sigma", "0.05")
    arm = armcal.Arm.from_toml(robot)
    poses = np.loadtxt(files / "plan.csv", delimiter=",", skiprows=1)
    assert_same(armcal.evaluate(arm, poses, sigma=0.05), js)
    assert_same(armcal.evaluate(arm, files / "plan.csv", sigma=0.05), js)


def test_synth(cli, examples, files):
    robot = examples / "paper-4link.toml"
    js = cli.json("synth", "--robot", str(robot), "--plan", str(files / "plan.csv"),
                  "--errors", str(examples / "paper-errors.toml"), "--seed", "7")
    arm = armcal.Arm.from_toml(robot)
    poses = np.loadtxt(files / "plan.csv", delimiter=",", skiprows=1)
    meas = armcal.synth(arm, poses, errors=ERRORS, seed=7)
    assert meas.shape == (8, 6)
    assert_same(meas, js["measurements"])
    assert_same(armcal.synth(arm, poses, errors=examples / "paper-errors.toml", seed=7), js["measurements"])


@pytest.mark.parametrize("extra,kw", [
    ([], {}),
    (["--method", "iterative"], {"method": "iterative"}),
    (["--robust", "tukey"], {"robust": "tukey"}),
])
def test_identify(cli, examples, files, extra, kw):
    robot = examples / "paper-4link.toml"
    js = cli.json("identify", "--robot", str(robot), "--data", str(files / "meas.csv"), *extra)
    arm = armcal.Arm.from_toml(robot)
    data = np.loadtxt(files / "meas.csv", delimiter=",", skiprows=1)
    assert_same(armcal.identify(arm, data, **kw), js)
    assert_same(armcal.identify(arm, (data[:, :4], data[:, 4:]), **kw), js)


def test_identify_with_validation(cli, examples, files):
    robot = examples / "paper-4link.toml"
    js = cli.json("identify", "--robot", str(robot), "--data", str(files / "meas.csv"),
                  "--validate", str(files / "meas.csv"))
    arm = armcal.Arm.from_toml(robot)
    assert_same(armcal.identify(arm, files / "meas.csv", validate=files / "meas.csv"), js)


def test_simulate(cli, examples, files):
    robot = examples / "paper-4link.toml"
    js = cli.json("simulate", "--robot", str(robot), "--plan", str(files / "plan.csv"),
                  "--errors", str(examples / "paper-errors.toml"), "--trials", "400", "--seed", "5")
    arm = armcal.Arm.from_toml(robot)
    poses = np.loadtxt(files / "plan.csv", delimiter=",", skiprows=1)
    assert_same(armcal.simulate(arm, poses, errors=ERRORS, trials=400, seed=5), js)


def test_compensate(cli, examples, files):
    robot = examples / "paper-4link.toml"
    js = cli.json("compensate", "--robot", str(robot), "--errors", str(files / "err.toml"),
                  "--targets", str(files / "targets.csv"))
    arm = armcal.Arm.from_toml(robot)
    targets = np.loadtxt(files / "targets.csv", delimiter=",", skiprows=1)
    py = armcal.compensate(arm, errors=files / "err.toml", targets=targets)
    assert py["q"].shape == (3, 4)
    assert_same(py, js)


def test_unreachable_target_keeps_the_result(cli, examples, files):
    robot = examples / "paper-4link.toml"
    (files / "far.csv").write_text("x,y\n300,200\n5000,0\n")
    r = cli.run("compensate", "--robot", str(robot), "--errors", str(files / "err.toml"),
                "--targets", str(files / "far.csv"), "--json", check=False)
    assert r.returncode == 1
    import json
    js = json.loads(r.stdout)
    arm = armcal.Arm.from_toml(robot)
    with pytest.raises(armcal.UnusableResultError, match="1 of 2 targets unreachable: row 2") as e:
        armcal.compensate(arm, errors=files / "err.toml", targets=[[300, 200], [5000, 0]])
    assert_same(e.value.result, js)
    assert np.isnan(e.value.result["q"][1]).all()


def plain(v):
    """A result with its numpy arrays as lists: what json.loads of the CLI would give."""
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, np.ndarray):
        return v.tolist()
    return v


def test_the_same_seed_gives_the_same_result_in_python():
    arm = armcal.Arm(lengths=[260, 180, 120, 100], sigma=0.1)
    p = armcal.plan(arm, m=9, method="random", seed=3)
    a = armcal.simulate(arm, p["poses"], errors=ERRORS, trials=300, seed=11)
    b = armcal.simulate(arm, p["poses"], errors=ERRORS, trials=300, seed=11)
    c = armcal.simulate(arm, p["poses"], errors=ERRORS, trials=300, seed=12)
    assert_same(a, plain(b))
    assert not np.array_equal(a["dl_std"], c["dl_std"])
