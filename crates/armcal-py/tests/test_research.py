"""Python as a research instrument (issue 26): kinematics and information accessors,
estimable truths, results to JSON and errors files and back, tables by column name,
pickling and progress. Every number comes from the library; these tests hold the
bindings to it and to the CLI."""

import json
import pickle

import numpy as np
import pytest

import armcal


@pytest.fixture(scope="module")
def ur5(examples):
    return armcal.Arm.from_toml(examples / "ur5.toml")


@pytest.fixture(scope="module")
def ur5_pose(examples):
    return armcal.Arm.from_toml(examples / "ur5-pose.toml")


@pytest.fixture(scope="module")
def planar():
    return armcal.Arm(lengths=[260.0, 180.0, 120.0], joint_min=[-170] * 3, joint_max=[170] * 3, sigma=0.05)


def poses(arm, m, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(arm.joint_min), np.array(arm.joint_max)
    return lo + (hi - lo) * rng.uniform(0.1, 0.9, size=(m, arm.n))


def truth(arm, seed, scale=1.0):
    rng = np.random.default_rng(seed)
    return {
        name: scale * (rng.uniform(-0.05, 0.05) if ("phi" in name or name.startswith("dq") or name.startswith("d_q")) else rng.uniform(-0.5, 0.5))
        for name in arm.parameter_names
    }


def test_arm_attributes_are_the_robot_files(ur5, planar):
    assert ur5.kind == "spatial" and planar.kind == "planar"
    assert ur5.joint_names[0] == "shoulder_pan_joint" and planar.joint_names == ["q1", "q2", "q3"]
    assert ur5.unit == "mm" and ur5.markers == [[0.0, 60.0, 40.0]]
    assert ur5.lengths is None and hasattr(ur5, "lengths")
    assert len(ur5.parameter_names) == 45


@pytest.mark.parametrize("name", ["ur5", "ur5_pose", "planar"])
def test_fk_is_noise_free_synth_bit_for_bit(name, request):
    arm = request.getfixturevalue(name)
    q = poses(arm, 7, 1)
    e = truth(arm, 2)
    y = armcal.synth(arm, q, e, sigma=0)
    np.testing.assert_array_equal(arm.fk(q, e), y[:, arm.n:])
    np.testing.assert_array_equal(arm.fk(q[0]), armcal.synth(arm, q[:1], {}, sigma=0)[:, arm.n:])


@pytest.mark.parametrize("name", ["ur5", "ur5_pose", "planar"])
def test_jacobian_matches_central_differences_of_fk(name, request):
    arm = request.getfixturevalue(name)
    q = poses(arm, 3, 3)
    e = truth(arm, 4, 0.2)
    j = arm.jacobian(q, e)
    d = arm.fk(q).shape[1]
    assert j.shape == (3 * d, len(arm.parameter_names))
    h = 1e-5
    for c, p in enumerate(arm.parameter_names):
        up, down = dict(e), dict(e)
        up[p] += h
        down[p] -= h
        fd = (arm.fk(q, up) - arm.fk(q, down)).reshape(-1) / (2 * h)
        np.testing.assert_allclose(j[:, c], fd, atol=1e-5 * (1 + np.abs(fd).max()), err_msg=p)


def test_information_is_the_whitened_gram_of_the_jacobian(ur5):
    q = poses(ur5, 20, 5)
    j = ur5.jacobian(q)
    m = armcal.information(ur5, q)
    np.testing.assert_allclose(m, j.T @ j / ur5.sigma**2, rtol=1e-10, atol=1e-12 * np.abs(m).max())


def test_covariance_diagonal_is_the_squared_std(ur5):
    q = poses(ur5, 40, 6)
    data = armcal.synth(ur5, q, truth(ur5, 7), seed=3)
    r = armcal.identify(ur5, data)
    std = np.array([p["std"] for p in r["parameters"]])
    np.testing.assert_allclose(np.sqrt(np.diag(r["covariance"])), std, rtol=1e-12)


def test_a_noise_free_estimate_is_the_estimable_truth(ur5):
    q = poses(ur5, 60, 8)
    t = truth(ur5, 9, 0.01)
    r = armcal.identify(ur5, armcal.synth(ur5, q, t, sigma=0))
    target = armcal.estimable(ur5, t)
    held = {f["name"] for f in r["fixed"]}
    for p in r["parameters"]:
        assert abs(p["estimate"] - target[p["name"]]) < 1e-6, p["name"]
    assert all(target[h] == 0.0 for h in held)
    # Raw differences are far larger: the comparison needs the projection.
    assert max(abs(p["estimate"] - t[p["name"]]) for p in r["parameters"]) > 1e-3


def test_pickle_round_trip(ur5, planar):
    for arm in (ur5, planar):
        back = pickle.loads(pickle.dumps(arm))
        q = poses(arm, 4, 10)
        np.testing.assert_array_equal(back.fk(q), arm.fk(q))
        assert back.parameter_names == arm.parameter_names


def test_json_round_trip_equals_the_cli(ur5, cli, examples, tmp_path):
    plan = tmp_path / "plan.csv"
    cli.run("plan", "--robot", str(examples / "ur5.toml"), "--points", "30", "--method", "random", "--no-certificate", "-o", str(plan))
    data = tmp_path / "meas.csv"
    cli.run("synth", "--robot", str(examples / "ur5.toml"), "--plan", str(plan), "--errors", str(examples / "ur5-errors.toml"), "-o", str(data))
    r = armcal.identify(ur5, str(data))
    assert json.loads(armcal.to_json(r)) == cli.json("identify", "--robot", str(examples / "ur5.toml"), "--data", str(data))
    with pytest.raises(TypeError):
        json.dumps(r)  # numpy arrays: what to_json is for
    # Saved and loaded, the errors compensate as the result does.
    path = tmp_path / "est.toml"
    armcal.save_errors(r, path)
    assert "sigma_hat" in path.read_text() and "[covariance]" in path.read_text()
    back = armcal.load_errors(path)
    targets = [[400.0, 100.0, 300.0]]
    a, b = armcal.compensate(ur5, r, targets), armcal.compensate(ur5, back, targets)
    np.testing.assert_allclose(a["q"], b["q"], atol=1e-9)
    assert a["commands"][0]["predicted_std"] == pytest.approx(b["commands"][0]["predicted_std"], rel=1e-9)
    np.testing.assert_array_equal(armcal.synth(ur5, str(plan), r, sigma=0), armcal.synth(ur5, str(plan), back, sigma=0))


def test_planar_errors_files_need_their_arm(planar, tmp_path):
    q = poses(planar, 12, 11)
    r = armcal.identify(planar, armcal.synth(planar, q, {"dl": [0.1, -0.2, 0.3], "dq": [0.02, -0.01, 0.03]}, seed=2))
    with pytest.raises(armcal.InputError, match="arm="):
        armcal.save_errors(r, tmp_path / "e.toml")
    armcal.save_errors(r, tmp_path / "e.toml", arm=planar)
    back = armcal.load_errors(tmp_path / "e.toml", arm=planar)
    np.testing.assert_allclose(
        [p["estimate"] for p in back["parameters"]],
        [next(x["estimate"] for x in r["parameters"] if x["name"] == p["name"]) for p in back["parameters"]],
        rtol=1e-12,
    )


class Frame:
    """The two things armcal reads of a DataFrame: `.columns` and its values."""

    def __init__(self, columns, values):
        self.columns = list(columns)
        self.values = np.asarray(values, dtype=float)

    def __array__(self, dtype=None, copy=None):
        return self.values if dtype is None else self.values.astype(dtype)


def test_a_table_is_read_by_column_name(ur5):
    q = poses(ur5, 30, 12)
    y = armcal.synth(ur5, q, truth(ur5, 13), seed=4)
    header = [f"q{j}" for j in range(1, 7)] + ["x1", "y1", "z1"]
    ordered = armcal.identify(ur5, Frame(header, y))
    order = [8, 7, 6, 5, 4, 3, 2, 1, 0]
    rev = armcal.identify(ur5, Frame([header[i] for i in order], y[:, order]))
    assert armcal.to_json(rev) == armcal.to_json(ordered)
    names = ur5.joint_names + ["x1", "y1", "z1"]
    assert armcal.to_json(armcal.identify(ur5, Frame(names, y))) == armcal.to_json(ordered)
    with pytest.raises(armcal.InputError, match="the column `z1` is missing"):
        armcal.identify(ur5, Frame(header[:-1] + ["w1"], y))
    with pytest.raises(armcal.InputError, match="unknown column `extra`"):
        armcal.identify(ur5, Frame(header + ["extra"], np.hstack([y, y[:, :1]])))


def test_progress_is_called_and_can_stop_the_work(ur5):
    q = poses(ur5, 30, 14)
    seen = []
    armcal.simulate(ur5, q, truth(ur5, 15), trials=400, progress=lambda d, t: seen.append((d, t)))
    assert seen and seen[-1] == (400, 400) and all(t == 400 for _, t in seen)

    stages = []
    armcal.identify(ur5, armcal.synth(ur5, q, truth(ur5, 15), seed=1), progress=lambda d, t: stages.append((d, t)))
    assert stages and stages[-1] == (5, 5)

    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        armcal.simulate(ur5, q, truth(ur5, 15), trials=10**6, progress=stop)


def test_plan_tells_the_progress_of_the_design_itself(ur5):
    # A spatial arm's design: the exchange, the refinement and the reference design.
    seen = []
    armcal.plan(ur5, 30, starts=2, progress=lambda d, t: seen.append((d, t)))
    done = [d for d, _ in seen]
    assert all(t == 1000 for _, t in seen) and seen[-1] == (1000, 1000)
    assert done == sorted(done), "the progress never goes back"
    assert any(0 < d < 1000 for d in done), f"only the end was told: {seen}"

    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        armcal.plan(ur5, 30, progress=stop)


@pytest.mark.parametrize("name", ["notebook.py", "spatial_notebook.py"])
def test_the_examples_run(name, examples, tmp_path):
    import subprocess
    import sys

    pytest.importorskip("matplotlib")
    r = subprocess.run([sys.executable, str(examples / name), str(tmp_path / "fig.png")], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    if name == "spatial_notebook.py":
        assert (tmp_path / "fig.png").stat().st_size > 1000
        assert "worst |estimate − estimable truth|" in r.stdout


def test_a_mistyped_parameter_name_gets_the_nearest(ur5):
    with pytest.raises(armcal.InputError, match="did you mean `d_pz_elbow_joint`"):
        armcal.synth(ur5, poses(ur5, 3, 1), {"d_pz_elbow": 0.1})
