#!/usr/bin/env python3
"""Writes the corpus of malformed inputs and its manifest cases.toml (issue 7).

Run from this folder: python3 make_corpus.py. Each case: file, role (robot, plan,
plan_limited, data, errors: see crates/armcal-cli/tests/suite/bad_inputs.rs), expected exit
code and a fragment of the expected stderr message.
"""
import os

cases = []


def case(name, role, exit_code, msg, content):
    if content is not None:
        os.makedirs(os.path.dirname(name) or ".", exist_ok=True)
        with open(name, "wb") as f:
            f.write(content if isinstance(content, bytes) else content.encode())
    cases.append((name, role, exit_code, msg))


R4 = "lengths = [260.0, 180.0, 120.0, 100.0]\n"
# Robot files.
case("robot/empty.toml", "robot", 2, "missing field `lengths`", "")
case("robot/unknown_key.toml", "robot", 2, "unknown field `sigmaa`", R4 + "sigmaa = 0.1\n")
case("robot/unknown_region_key.toml", "robot", 2, "unknown field `z`", R4 + "[region]\nx = [0.0, 1.0]\ny = [0.0, 1.0]\nz = [0.0, 1.0]\n")
case("robot/duplicate_key.toml", "robot", 2, "duplicate key", R4 + "lengths = [1.0]\n")
case("robot/negative_length.toml", "robot", 2, "link 2: length -180", "lengths = [260.0, -180.0]\n")
case("robot/zero_length.toml", "robot", 2, "link 1: length 0", "lengths = [0.0, 1.0]\n")
case("robot/nan_length.toml", "robot", 2, "link 1: length NaN", "lengths = [nan, 1.0]\n")
case("robot/inf_length.toml", "robot", 2, "link 2: length inf", "lengths = [1.0, inf]\n")
case("robot/no_links.toml", "robot", 2, "the arm has no links", "lengths = []\n")
case("robot/string_length.toml", "robot", 2, "invalid type", 'lengths = ["long"]\n')
case("robot/limits_wrong_count.toml", "robot", 2, "`joint_min` has 3 entries but the arm has 4", R4 + "joint_min = [-10, -10, -10]\n")
case("robot/min_gt_max.toml", "robot", 2, "joint 2: joint_min (50°) is greater than joint_max (10°)",
     R4 + "joint_min = [-10, 50, -10, -10]\njoint_max = [10, 10, 10, 10]\n")
case("robot/negative_sigma.toml", "robot", 2, "`sigma` = -0.1", R4 + "sigma = -0.1\n")
case("robot/empty_region.toml", "robot", 2, "region `x`", R4 + "[region]\nx = [5.0, 5.0]\ny = [0.0, 1.0]\n")
case("robot/bad_syntax.toml", "robot", 2, "bad_syntax.toml:2:", R4 + "sigma = = 0.1\n")
case("robot/bool_as_string.toml", "robot", 2, "invalid type", R4 + 'base_offset = "yes"\n')
case("robot/huge_n.toml", "robot", 2, "100000 links; armcal supports at most 1000", "lengths = [" + ", ".join(["1.0"] * 100000) + "]\n")
case("robot/latin1.toml", "robot", 2, "not valid UTF-8", b'name = "bras \xe9l\xe9gant"\n' + R4.encode())
case("robot/bom.toml", "robot", 0, "", b"\xef\xbb\xbf" + R4.encode() + b"sigma = 0.1\n")
case("robot/directory", "robot", 2, "is a directory", None)
case("robot/noise_not_pd.toml", "robot", 2, "[noise]: `covariance` must be a symmetric positive definite 2×2 matrix",
     R4 + "[noise]\ncovariance = [[0.01, 0.02], [0.02, 0.01]]\n")
case("robot/noise_unknown_key.toml", "robot", 2, "unknown field `sigmas`", R4 + "sigma = 0.1\n[noise]\nsigmas = [1]\n")
case("robot/noise_joint_count.toml", "robot", 2, "`joint_sigma` has 2 entries but the arm has 4", R4 + "sigma = 0.1\n[noise]\njoint_sigma = [0.1, 0.1]\n")
case("robot/region_three_numbers.toml", "robot", 2, "`region.x`: expected a list of 2 numbers, found 3",
     R4 + "[region]\nx = [-2000.0, 2000.0, -5.0]\ny = [0.0, 1.0]\n")
# Plan files, for the 4-link robot.
case("plan/empty.csv", "plan", 2, "the file is empty; expected a header row `q1,q2,q3,q4`", "")
case("plan/header_only.csv", "plan", 2, "the plan has no poses", "q1,q2,q3,q4\n")
case("plan/wrong_header.csv", "plan", 2, "wrong_header.csv:1: column `q1` is not in the header; expected `q1,q2,q3,q4`", "a,b,c,d\n0,1,2,3\n")
case("plan/too_few_columns_header.csv", "plan", 2, "column `q4` is not in the header", "q1,q2,q3\n0,1,2\n")
case("plan/ragged.csv", "plan", 2, "ragged.csv:3: 3 fields, expected 4", "q1,q2,q3,q4\n0,90,90,90\n0,90,90\n")
case("plan/non_numeric.csv", "plan", 2, "non_numeric.csv:2: column 2 (`q2`): `ninety` is not a number", "q1,q2,q3,q4\n0,ninety,90,90\n")
case("plan/nan.csv", "plan", 2, "column 3 (`q3`): `NaN` is not a finite number", "q1,q2,q3,q4\n0,90,NaN,90\n")
case("plan/inf.csv", "plan", 2, "column 4 (`q4`): `inf` is not a finite number", "q1,q2,q3,q4\n0,90,90,inf\n")
case("plan/huge.csv", "plan", 2, "not a plausible joint angle", "q1,q2,q3,q4\n0,1e308,90,90\n")
case("plan/latin1.csv", "plan", 2, "latin1.csv:2: the file is not valid UTF-8", b"q1,q2,q3,q4\n0,90,90,90 # \xb0\n")
case("plan/too_few_poses.csv", "plan", 1, "3 poses identify at most 6 of the 8 parameters of a 4-link arm; at least 4 poses are needed",
     "q1,q2,q3,q4\n0,0,0,0\n0,120,120,120\n0,240,240,240\n")
case("plan/identical_poses.csv", "plan", 1, "identify only 2 of the 8 parameters", "q1,q2,q3,q4\n" + "0,30,30,30\n" * 10)
case("plan/bom.csv", "plan", 0, "", b"\xef\xbb\xbfq1,q2,q3,q4\n0,90,90,90\n0,90,-90,90\n0,-90,90,-90\n0,-90,-90,-90\n")
case("plan/crlf_trailing_spaces.csv", "plan", 0, "",
     "q1, q2, q3, q4 \r\n0, 90, 90, 90  \r\n0,90,-90,90\r\n\r\n# note\r\n0,-90,90,-90\r\n0 ,-90 ,-90 ,-90\r\n")
case("plan/directory", "plan", 2, "is a directory", None)
case("plan/not_a_directory.csv/x", "plan", 2, "Not a directory", None)
case("plan/missing.csv", "plan", 2, "No such file or directory", None)
case("plan/outside_limits.csv", "plan_limited", 2,
     "outside_limits.csv:3: column 2 (`q2`): pose 2: q2 = 120° is outside the joint limits [-90°, 90°]",
     "q1,q2,q3,q4\n0,90,90,90\n0,120,90,90\n")
# Measurement files.
case("data/header_only.csv", "data", 2, "the plan has no poses", "q1,q2,q3,q4,x,y\n")
case("data/plan_header.csv", "data", 2, "column `x` is not in the header; expected `q1,q2,q3,q4,x,y`", "q1,q2,q3,q4\n0,0,0,0\n")
case("data/nan_x.csv", "data", 2, "nan_x.csv:2: column 5 (`x`): `nan` is not a finite number", "q1,q2,q3,q4,x,y\n0,0,0,0,nan,0\n")
case("data/huge_y.csv", "data", 2, "column 6 (`y`): `1e308` is not a plausible coordinate", "q1,q2,q3,q4,x,y\n0,0,0,0,660,1e308\n")
case("data/too_few_poses.csv", "data", 1, "at least 4 poses are needed", "q1,q2,q3,q4,x,y\n0,0,0,0,660,0\n0,90,90,90,-80,80\n")
case("data/near_1e12.csv", "data", 1, "implausible",
     "q1,q2,q3,q4,x,y\n" + "".join(f"0,{a},{a},{a},1e12,{1e12 + a}\n" for a in [0, 45, 90, 135, 180, 225, 270, 315]))
case("data/wrong_unit.csv", "data", 1, "implausible",
     "q1,q2,q3,q4,x,y\n" + "".join(f"0,{a},{a},{a},{x},{y}\n" for a, x, y in
                                 [(0, 0.66, 0.0), (90, 0.08, 0.0), (180, 0.2, 0.0), (270, 0.08, -0.0),
                                  (45, 0.4, 0.3), (135, 0.1, 0.1), (225, 0.1, -0.1), (315, 0.4, -0.3)]))
case("data/latin1.csv", "data", 2, "not valid UTF-8", b"q1,q2,q3,q4,x,y\n\xe9,0,0,0,1,1\n")
# Errors files.
case("errors/wrong_n.toml", "errors", 2, "`dl` has 3 entries but the arm has 4", "dl = [1.0, 2.0, 3.0]\ndq = [0.0, 0.0, 0.0, 0.0]\n")
case("errors/unknown_key.toml", "errors", 2, "unknown field `dz`", "dl = [0.0, 0.0, 0.0, 0.0]\ndq = [0.0, 0.0, 0.0, 0.0]\ndz = [1]\n")
case("errors/nan.toml", "errors", 2, "`dq` holds a value that is not finite", "dl = [0.0, 0.0, 0.0, 0.0]\ndq = [nan, 0.0, 0.0, 0.0]\n")
case("errors/empty.toml", "errors", 2, "missing field `dl`", "")
case("errors/base_three_numbers.toml", "errors", 2, "`base`: expected a list of 2 numbers, found 3",
     "dl = [0.0, 0.0, 0.0, 0.0]\ndq = [0.0, 0.0, 0.0, 0.0]\nbase = [1.0, 2.0, 3.0]\n")

for d in ["robot/directory", "plan/directory"]:
    os.makedirs(d, exist_ok=True)
    open(os.path.join(d, ".keep"), "w").close()
with open("plan/not_a_directory.csv", "w") as f:
    f.write("q1,q2,q3,q4\n")

with open("cases.toml", "w") as f:
    f.write("# Written by make_corpus.py: the corpus of malformed inputs (issue 7).\n")
    f.write("# role: robot, plan, plan_limited, data, errors (see crates/armcal-cli/tests/suite/bad_inputs.rs)\n\n")
    for (n, r, e, m) in cases:
        m2 = m.replace("\\", "\\\\").replace('"', '\\"')
        f.write(f'[[case]]\nfile = "{n}"\nrole = "{r}"\nexit = {e}\nmessage = "{m2}"\n\n')
print(f"{len(cases)} cases")
