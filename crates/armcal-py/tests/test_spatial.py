"""Spatial arms from URDF in Python: the same numbers as the CLI, the keys of docs/formats.md, and
noise-free recovery through numpy arrays."""

import numpy as np
import pytest

import armcal

from conftest import EXAMPLES


@pytest.fixture(scope="module")
def ur5():
    return armcal.Arm.from_toml(EXAMPLES / "ur5.toml")


def test_spatial_arm_reads(ur5):
    assert ur5.model == "spatial"
    assert ur5.n == 6
    assert len(ur5.parameters) == 45 and ur5.parameter_names == ur5.parameters
    assert ur5.joint_min == [-170.0] * 6
    # Every attribute reads on every arm (variable explorers list them all).
    assert ur5.lengths is None and hasattr(ur5, "lengths")
    assert ur5.kind == "spatial" and ur5.unit == "mm" and len(ur5.joint_names) == 6
    assert ur5.markers == [[0.0, 60.0, 40.0]]


def test_pool_plan_matches_cli(ur5, cli, tmp_path):
    pool = armcal.plan(ur5, 60, method="random", certificate=False, seed=3)["poses"]
    assert pool.shape == (60, 6)
    np.savetxt(tmp_path / "pool.csv", pool, delimiter=",", header="q1,q2,q3,q4,q5,q6", comments="")
    py = armcal.plan(ur5, 30, candidates=pool, starts=2)
    doc = cli.json("plan", "--robot", str(EXAMPLES / "ur5.toml"), "--points", "30", "--starts", "2",
                   "--candidates", str(tmp_path / "pool.csv"))
    assert py["efficiency_bound_kind"] == doc["efficiency_bound_kind"] == "certified"
    assert py["p"] == doc["p"] == 27
    np.testing.assert_allclose(py["poses"], np.array(doc["poses"]), rtol=0, atol=1e-8)
    assert py["d_efficiency"] == pytest.approx(doc["d_efficiency"], rel=1e-12)


def test_noise_free_recovery_through_arrays(ur5, tmp_path):
    poses = armcal.plan(ur5, 40, method="random", certificate=False, seed=5)["poses"]
    errors = {"d_px_base": 0.4, "d_phix_shoulder_lift_joint": 0.02, "d_pz_elbow_joint": -0.3,
              "d_py_marker1": 0.2}
    meas = armcal.synth(ur5, poses, errors, sigma=0.0)
    assert meas.shape == (40, 9)
    r = armcal.identify(ur5, meas, urdf_out=tmp_path / "cal.urdf")
    est = {p["name"]: p["estimate"] for p in r["parameters"]}
    for name, value in errors.items():
        assert est[name] == pytest.approx(value, abs=1e-9)
    assert r["rms_residual"] < 1e-9
    assert (tmp_path / "cal.urdf").read_text().count("armcal_marker1") >= 2
    e = armcal.evaluate(ur5, poses)
    assert e["identifiable"] and set(e["observability"]) == {"o1", "o2", "o3", "o4"}


def test_unknown_parameter_is_an_input_error(ur5):
    poses = np.zeros((30, 6))
    with pytest.raises(armcal.InputError, match="unknown parameter `d_nope`"):
        armcal.synth(ur5, poses, {"d_nope": 1.0})


def test_planar_urdf_chain_is_a_planar_arm(tmp_path):
    """A URDF chain that is model (1) reads as a planar arm: its lengths, the exact
    estimator on noise-free data, and a calibrated URDF that is the user's own."""
    arm = armcal.Arm.from_toml(EXAMPLES / "planar3.toml")
    assert arm.model == "planar"
    np.testing.assert_allclose(arm.lengths, [260.0, 180.0, 120.0], rtol=0, atol=1e-9)
    errors = {"dl": [0.3, -0.2, 0.1], "dq": [0.05, -0.04, 0.03]}
    poses = armcal.plan(arm, 12)["poses"]
    meas = armcal.synth(arm, poses, errors=errors, sigma=0)
    r = armcal.identify(arm, meas, urdf_out=tmp_path / "calibrated.urdf")
    assert r["model"] == "planar" and r["method"] == "exact"
    np.testing.assert_allclose(r["dl"], errors["dl"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(r["dq"], errors["dq"], rtol=0, atol=1e-9)
    urdf = (tmp_path / "calibrated.urdf").read_text()
    assert '"elbow"' in urdf and "armcal_marker1" in urdf


def test_planar_chain_mounted_upside_down_keeps_the_urdf_conventions(tmp_path):
    """The example mounted upside down (a fixed root joint rolled by pi) turns about -z:
    it is planar through the joint map theta = -q. Its files keep the URDF's readings
    and the base x, y: the same readings put the marker at (x, -y) of the upright arm,
    and the same joint offsets, in the URDF's sense, are identified from such data."""
    urdf = (EXAMPLES / "planar3.urdf").read_text().replace(
        '<link name="base"/>',
        '<link name="world"/><link name="base"/><joint name="mount" type="fixed">'
        '<parent link="world"/><child link="base"/>'
        '<origin xyz="0 0 0" rpy="3.141592653589793 0 0"/></joint>')
    (tmp_path / "planar3.urdf").write_text(urdf)
    (tmp_path / "robot.toml").write_text((EXAMPLES / "planar3.toml").read_text())
    upright = armcal.Arm.from_toml(EXAMPLES / "planar3.toml")
    mounted = armcal.Arm.from_toml(tmp_path / "robot.toml")
    assert mounted.model == "planar"
    np.testing.assert_allclose(mounted.joint_min, upright.joint_min, rtol=0, atol=1e-9)
    errors = {"dl": [0.3, -0.2, 0.1], "dq": [0.05, -0.04, 0.03]}
    poses = armcal.plan(upright, 12)["poses"]
    a = armcal.synth(upright, poses, errors=errors, sigma=0)
    b = armcal.synth(mounted, poses, errors=errors, sigma=0)
    np.testing.assert_allclose(b[:, :3], a[:, :3], rtol=0, atol=1e-9)
    np.testing.assert_allclose(b[:, 3], a[:, 3], rtol=0, atol=1e-9)
    np.testing.assert_allclose(b[:, 4], -a[:, 4], rtol=0, atol=1e-9)
    r = armcal.identify(mounted, b)
    np.testing.assert_allclose(r["dl"], errors["dl"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(r["dq"], errors["dq"], rtol=0, atol=1e-9)
    # A plan designed for the mounted arm is written as its readings, within its limits.
    q = armcal.plan(mounted, 8)["poses"]
    assert np.all(np.abs(q[:, :2]) <= np.degrees(2.6) + 1e-9)


def test_spatial_validation_on_held_out_poses(ur5):
    errors = {"d_px_base": 0.4, "d_phix_shoulder_lift_joint": 0.02, "d_pz_elbow_joint": -0.3}
    train = armcal.plan(ur5, 60, method="random", certificate=False, seed=7)["poses"]
    held = armcal.plan(ur5, 20, method="random", certificate=False, seed=8)["poses"]
    r = armcal.identify(ur5, armcal.synth(ur5, train, errors, sigma=0.0),
                        validate=armcal.synth(ur5, held, errors, sigma=0.0))
    v = r["validation"]
    assert v["m"] == 20
    assert v["calibrated"]["max"] < 1e-9 < v["nominal"]["rms"]
    assert v["improvement_percent"] == pytest.approx(100.0, abs=1e-6)


def test_every_keyword_works_for_a_spatial_arm(ur5, tmp_path):
    """What the CLI takes for a spatial arm, Python takes too: sigma and svg on plan,
    (q, xyz) pairs, an identify result as errors; too few poses raise."""
    p = armcal.plan(ur5, 30, starts=2, sigma=0.1, svg=tmp_path / "plan.svg")
    assert p["predicted"]["sigma"] == 0.1 and (tmp_path / "plan.svg").read_text().lstrip().startswith("<svg")
    with pytest.raises(armcal.UnusableResultError):
        armcal.plan(ur5, 5, method="random", certificate=False)
    errors = {"d_px_base": 0.4, "d_pz_elbow_joint": -0.3}
    meas = armcal.synth(ur5, p["poses"], errors, sigma=0.0)
    r = armcal.identify(ur5, (meas[:, :6], meas[:, 6:]))
    assert r["rms_residual"] < 1e-9 and r["covariance"].shape == (len(r["parameters"]),) * 2
    np.testing.assert_allclose(np.sqrt(np.diag(r["covariance"])), [q["std"] for q in r["parameters"]], rtol=1e-12)
    again = armcal.synth(ur5, p["poses"], r, sigma=0.0)
    np.testing.assert_allclose(again, meas, rtol=0, atol=1e-9)
    c = armcal.compensate(ur5, r, np.array([[300.0, 200.0, 400.0]]))
    assert c["unreachable"] == 0 and c["commands"][0]["residual"] < 1e-6


def test_exact_is_the_planar_estimator(ur5):
    poses = armcal.plan(ur5, 40, method="random", certificate=False, seed=5)["poses"]
    meas = armcal.synth(ur5, poses, {"d_px_base": 0.4}, sigma=0.0)
    with pytest.raises(armcal.InputError, match="planar arm's estimator"):
        armcal.identify(ur5, meas, method="exact")


def test_map_is_a_planar_arms(ur5, tmp_path):
    """evaluate(map=...) draws a planar arm's workspace: a spatial arm gets an InputError
    saying what to give instead, and no file."""
    plan = armcal.plan(ur5, 30, method="random", certificate=False)["poses"]
    with pytest.raises(armcal.InputError, match="test-poses"):
        armcal.evaluate(ur5, plan, map=tmp_path / "map.svg")
    assert not (tmp_path / "map.svg").exists()


def test_a_compliant_arm_carries_and_chooses_each_poses_payload(cli, tmp_path):
    """A compliant arm's poses end with their payload (kg): `plan(payloads=...)` chooses it
    as the CLI's `--payloads` does, and two payloads identify the stiffness k_J beside
    the lumped coefficients, noise-free."""
    text = (EXAMPLES / "lrmate200id.toml").read_text()
    text = text.replace('urdf = "lrmate200id.urdf"', f'urdf = "{EXAMPLES / "lrmate200id.urdf"}"')
    text = text.replace("\n[[coupling]]\n", '\ncompliance = ["joint_2"]\n\n[[coupling]]\n', 1)
    (tmp_path / "lr.toml").write_text(text)
    arm = armcal.Arm.from_toml(tmp_path / "lr.toml")
    assert arm.n == 6 and len(arm.joint_names) == 7 and arm.joint_names[-1] == "payload"
    assert len(arm.joint_min) == len(arm.joint_max) == 6
    assert "k_joint_2" in arm.parameter_names
    r = armcal.plan(arm, 40, payloads=[0, 7], starts=2, certificate=False)
    poses = r["poses"]
    assert poses.shape == (40, 7) and list(r["payloads"]) == [0.0, 7.0]
    assert set(poses[:, 6]) == {0.0, 7.0}
    doc = cli.json("plan", "--robot", str(tmp_path / "lr.toml"), "--points", "40", "--starts", "2",
                   "--no-certificate", "--payloads", "0,7")
    np.testing.assert_allclose(poses, np.array(doc["poses"]), rtol=0, atol=1e-8)
    assert doc["payloads"] == list(r["payloads"])
    errors = {"k_joint_2": 40.0, "c_joint_2_tip": 3.0, "c_joint_2_joint_3": 1.5, "d_q_joint_3": 0.01}
    meas = armcal.synth(arm, poses, errors, sigma=0.0)
    assert meas.shape == (40, 7 + 9)
    est = {p["name"]: p["estimate"] for p in armcal.identify(arm, meas)["parameters"]}
    for name, value in errors.items():
        assert est[name] == pytest.approx(value, abs=1e-7 * max(1.0, abs(value)))
    # Poses without their payload carry the robot file's (none here), as a CSV's do;
    # a heavier payload sags the arm further.
    q = np.array([10.0, 20.0, -30.0, 40.0, 50.0, 60.0])
    np.testing.assert_array_equal(arm.fk(q, errors), arm.fk(np.append(q, 0.0), errors))
    assert not np.allclose(arm.fk(q, errors), arm.fk(np.append(q, 7.0), errors), atol=1e-3)
