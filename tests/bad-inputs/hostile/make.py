#!/usr/bin/env python3
"""Writes the corpus of hostile inputs (issue 24) and its manifest cases.toml.

Run from this folder: python3 make.py. Each case runs one command line from this
folder (a copy of it, in the tests), and states:
- `args`: the CLI's arguments after `armcal`;
- `exit` and `message`: the expected exit code and a fragment of stderr;
- `py`: the same input through the Python package, an expression over `armcal`,
  `np` (numpy) and `d` (the folder), which must raise `armcal.InputError` (or the
  `py_error` named) with `py_message` (default: `message`) in its text;
- `setup`: "fifo" makes the case's FIFO first (a FIFO cannot be committed to git).

Read by crates/armcal-cli/tests/suite/bad_inputs.rs (its `hostile` module) and
crates/armcal-py/tests/test_hostile.py.
"""
import os

HERE = os.path.dirname(os.path.abspath(__file__))
cases = []


def write(name, text):
    with open(os.path.join(HERE, name), "w") as f:
        f.write(text)


def case(name, args, exit_code, message, py=None, py_message=None, py_error=None, setup=None):
    cases.append(dict(name=name, args=args, exit=exit_code, message=message, py=py,
                      py_message=py_message, py_error=py_error, setup=setup))


HEAD = """<?xml version="1.0"?>
<!-- A 3-joint arm for armcal's hostile-input corpus: kinematics only. -->
<robot name="arm3" xmlns:xacro="http://www.ros.org/wiki/xacro">
"""
LINKS = """  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3">{visual}</link>
  <link name="tool0"/>
"""
JOINTS = """  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="{x1} 0 0.3" {rot1}/><axis xyz="0 0 1"/>
    <limit lower="{lower}" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="{tool_joint}" type="fixed">
    <parent link="link3"/><child link="tool0"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
"""


def urdf(visual="", x1="0", rot1='rpy="0 0 0"', lower="-3", tool_joint="tool_joint", extra=""):
    return (HEAD + LINKS.format(visual=visual)
            + JOINTS.format(x1=x1, rot1=rot1, lower=lower, tool_joint=tool_joint) + extra + "</robot>\n")


def robot(urdf_name, extra=""):
    return (f'urdf = "{urdf_name}"\nbase_link = "base_link"\ntip_link = "tool0"\nsigma = 0.05\n'
            f'{extra}[measure]\nkind = "position"\nmarkers = [[0.0, 30.0, 20.0]]\n')


write("arm.urdf", urdf())
write("arm.toml", robot("arm.urdf"))
plan = "q1,q2,q3\n" + "".join(f"{a},{b},{c}\n" for a, b, c in [
    (0, 10, 20), (40, -30, 60), (-70, 45, -35), (100, -60, 15), (-120, 20, 80), (150, 70, -50),
    (-20, -80, 30), (65, 35, 95), (-155, -15, -75), (10, 85, 5), (120, -45, -20), (-95, 5, 40)])
write("plan.csv", plan)
write("errors.toml", "[errors]\nd_px_base = 0.4\nd_pz_j2 = 0.2\n")
P = "d + '/plan.csv'"
ARM = "armcal.Arm.from_toml(d + '/{}')"

# 1. No identifiable parameter; an origin of 1e300 m.
write("one.urdf", HEAD + """  <link name="base_link"/>
  <link name="link1"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>
""")
write("one.toml", 'urdf = "one.urdf"\nerrors = "offsets"\nsigma = 0.05\n[measure]\nkind = "position"\nmarkers = [[0.0, 0.0, 10.0]]\n')
write("one_plan.csv", "q1\n0\n30\n60\n90\n")
case("nothing_identifiable", ["evaluate", "--robot", "one.toml", "--plan", "one_plan.csv"], 2,
     "no parameter of this robot", py="armcal.evaluate(" + ARM.format("one.toml") + ", d + '/one_plan.csv')")
write("far.urdf", urdf(x1="1e300"))
write("far.toml", robot("far.urdf"))
case("origin_1e300", ["evaluate", "--robot", "far.toml", "--plan", "plan.csv"], 2,
     "origin xyz = 1e300 is beyond the bound", py=ARM.format("far.toml"))

# 2. Deep XML (1,000 levels: ten times the limit; 20,000 overflowed the stack).
write("deep.urdf", urdf(visual="<visual>" + "<a>" * 1000 + "</a>" * 1000 + "</visual>"))
write("deep.toml", robot("deep.urdf"))
case("deep_xml", ["plan", "--robot", "deep.toml", "--points", "12"], 2,
     "deep.urdf:7: elements nest deeper than 100 levels", py=ARM.format("deep.toml"))

# 3. Huge counts.
case("trials_huge", ["simulate", "--robot", "arm.toml", "--plan", "plan.csv", "--errors", "errors.toml",
                     "--trials", "1000000000000000"], 2, "`trials` = 1e15 is out of range: between 2 and 100000000",
     py=f"armcal.simulate({ARM.format('arm.toml')}, {P}, d + '/errors.toml', trials=10**15)",
     py_message="100000000")
case("points_huge", ["plan", "--robot", "arm.toml", "--points", "1000000000000", "--method", "random"], 2,
     "`points` = 1e12 is out of range",
     py=f"armcal.plan({ARM.format('arm.toml')}, 10**12, method='random')")
write("markers.toml", robot("arm.urdf").replace("markers = [[0.0, 30.0, 20.0]]",
                                                "markers = [" + ", ".join(["[0.0, 30.0, 20.0]"] * 1000) + "]"))
case("markers_1000", ["plan", "--robot", "markers.toml", "--points", "12"], 2,
     "1000 markers; armcal reads at most 64", py=ARM.format("markers.toml"))
chain = "".join(f'  <link name="c{k}"/>\n' for k in range(101))
chain += "".join(f"""  <joint name="c{k}" type="revolute"><parent link="c{k}"/><child link="c{k + 1}"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
""" for k in range(100))
write("joints100.urdf", HEAD + chain + "</robot>\n")
write("joints100.toml", 'urdf = "joints100.urdf"\nsigma = 0.05\n')
case("joints_100", ["plan", "--robot", "joints100.toml", "--points", "12"], 2,
     "100 moving joints in the chain: armcal reads at most 64", py=ARM.format("joints100.toml"))

# 4. Broken trees; 16. their messages.
write("two_parents.urdf", urdf(extra="""  <link name="extra"/>
  <joint name="again" type="fixed"><parent link="extra"/><child link="link2"/></joint>
"""))
write("two_parents.toml", robot("two_parents.urdf"))
case("two_parents", ["plan", "--robot", "two_parents.toml", "--points", "12"], 2,
     "link `link2` is the child of two joints, `j2` and `again`", py=ARM.format("two_parents.toml"))
write("dup_joint.urdf", urdf(tool_joint="j2"))
write("dup_joint.toml", robot("dup_joint.urdf"))
case("duplicate_joint", ["plan", "--robot", "dup_joint.toml", "--points", "12"], 2,
     "two joints are named `j2`", py=ARM.format("dup_joint.toml"))
write("dup_link.urdf", urdf(extra='  <link name="link2"/>\n'))
write("dup_link.toml", robot("dup_link.urdf"))
case("duplicate_link", ["plan", "--robot", "dup_link.toml", "--points", "12"], 2,
     "two links are named `link2`", py=ARM.format("dup_link.toml"))
write("cycle.urdf", HEAD + """  <link name="a"/>
  <link name="b"/>
  <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="ba" type="revolute"><parent link="b"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
""")
write("cycle.toml", 'urdf = "cycle.urdf"\nsigma = 0.05\n')
case("cycle", ["plan", "--robot", "cycle.toml", "--points", "12"], 2,
     "the joints form a cycle", py=ARM.format("cycle.toml"))

# 5. Fixed-size arrays of another length.
write("marker4.toml", robot("arm.urdf").replace("[[0.0, 30.0, 20.0]]", "[[10, 20, 30, 99999]]"))
case("marker_four_numbers", ["plan", "--robot", "marker4.toml", "--points", "12"], 2,
     "expected a list of 3 numbers, found 4", py=ARM.format("marker4.toml"))
write("region3.toml", robot("arm.urdf", '[region]\nx = [-2000, 2000, -5]\ny = [-2000, 2000]\nz = [-2000, 2000]\n'))
case("region_three_numbers", ["plan", "--robot", "region3.toml", "--points", "12"], 2,
     "expected a list of 2 numbers, found 3", py=ARM.format("region3.toml"))
write("planar.toml", "lengths = [260.0, 180.0, 120.0]\nsigma = 0.1\nbase_offset = true\n")
write("planar_plan.csv", "q1,q2,q3\n0,90,90\n0,90,-90\n30,-90,90\n60,-90,-90\n90,0,45\n120,45,-45\n")
write("planar_base3.toml", "dl = [0.5, -0.5, 0.2]\ndq = [0.1, 0.2, -0.1]\nbase = [1, 2, 3]\n")
case("errors_base_three_numbers", ["synth", "--robot", "planar.toml", "--plan", "planar_plan.csv",
                                   "--errors", "planar_base3.toml"], 2, "expected a list of 2 numbers, found 3",
     py="armcal.synth(armcal.Arm.from_toml(d + '/planar.toml'), d + '/planar_plan.csv', d + '/planar_base3.toml')")

# 6. Quaternions that are not rotations.
for name, q in [("quat_nan", "nan 0 0 1"), ("quat_zero", "0 0 0 0")]:
    write(f"{name}.urdf", urdf(rot1=f'quat_xyzw="{q}"').replace('<robot name="arm3"', '<robot name="arm3" version="1.1"'))
    write(f"{name}.toml", robot(f"{name}.urdf"))
    case(name, ["plan", "--robot", f"{name}.toml", "--points", "12"], 2,
         f"`quat_xyzw=\"{q}\"` is not a unit quaternion", py=ARM.format(f"{name}.toml"))

# 7. Absurd numbers, refused where they are written.
write("limits_1e300.toml", robot("arm.urdf", "joint_min = [-1e300, -170, -170]\n"))
case("joint_limit_1e300_in_robot_file", ["plan", "--robot", "limits_1e300.toml", "--points", "12"], 2,
     "limits_1e300.toml:5:13: `joint_min`[1] = -1e300 is beyond the bound ±3600°", py=ARM.format("limits_1e300.toml"))
write("urdf_limit_1e300.urdf", urdf(lower="-1e300"))
write("urdf_limit_1e300.toml", robot("urdf_limit_1e300.urdf"))
case("joint_limit_1e300_in_urdf", ["plan", "--robot", "urdf_limit_1e300.toml", "--points", "12"], 2,
     "joint `j1`: a joint limit (the URDF's, or joint_min/joint_max) = -5.7", py=ARM.format("urdf_limit_1e300.toml"))
write("errors_1e300.toml", "[errors]\nd_px_base = 1e300\n")
case("errors_1e300", ["synth", "--robot", "arm.toml", "--plan", "plan.csv", "--errors", "errors_1e300.toml"], 2,
     "`d_px_base` = 1e300 is impossible for this arm: |d_px_base| must be at most 1000000 mm",
     py=f"armcal.synth({ARM.format('arm.toml')}, {P}, {{'d_px_base': 1e300}})")

# 11. Hostile URDF paths.
write("fifo.toml", robot("fifo.urdf"))
case("fifo_urdf", ["plan", "--robot", "fifo.toml", "--points", "12"], 2,
     "fifo.urdf: is a FIFO (named pipe), not a regular file", py=ARM.format("fifo.toml"), setup="fifo")
write("zero.toml", robot("/dev/zero"))
case("dev_zero_urdf", ["plan", "--robot", "zero.toml", "--points", "12"], 2,
     "/dev/zero: is a character device, not a regular file", py=ARM.format("zero.toml"))

# 12, 17. Sigma out of range.
for s, shown in [("-1", "-1"), ("1e300", "1e300"), ("0", "0"), ("inf", "inf"), ("nan", "NaN")]:
    flag = f"--sigma={s}"
    args = ["evaluate", "--robot", "arm.toml", "--plan", "plan.csv", flag]
    py = f"armcal.evaluate({ARM.format('arm.toml')}, {P}, sigma=float('{s}'))"
    # The CLI's parser refuses what is not finite and positive; the library the rest.
    message = "is out of range" if s in ("-1", "0", "inf", "nan") else f"sigma = {shown} is out of range"
    case(f"evaluate_sigma_{s}", args, 2, message, py=py, py_message="sigma = ")
case("synth_sigma_negative", ["synth", "--robot", "arm.toml", "--plan", "plan.csv", "--errors", "errors.toml",
                              "--sigma=-1"], 2, "is out of range",
     py=f"armcal.synth({ARM.format('arm.toml')}, {P}, d + '/errors.toml', sigma=-1)", py_message="sigma = -1 is out of range")

# 13. An absurd target: the same message from both.
write("targets_1e300.csv", "x,y,z\n1e300,0,0\n")
case("compensate_target_1e300", ["compensate", "--robot", "arm.toml", "--errors", "errors.toml",
                                 "--targets", "targets_1e300.csv"], 2, "is not a plausible coordinate",
     py=f"armcal.compensate({ARM.format('arm.toml')}, d + '/errors.toml', np.array([[1e300, 0.0, 0.0]]))")

# 14. Arguments of the wrong type name their parameter.
case("seed_none", ["plan", "--robot", "arm.toml", "--points", "12", "--seed", "none"], 2,
     "`none` is not a whole number",
     py=f"armcal.plan({ARM.format('arm.toml')}, 12, seed='none')", py_message="seed")
case("m_float", ["plan", "--robot", "arm.toml", "--points", "12.5"], 2, "`12.5` is not a whole number",
     py=f"armcal.plan({ARM.format('arm.toml')}, 12.5)", py_message="m = 12.5")

# 15. A tiny pool for a robot with no region.
write("pool3.csv", plan.splitlines()[0] + "\n" + "\n".join(plan.splitlines()[1:4]) + "\n")
case("tiny_pool", ["plan", "--robot", "arm.toml", "--points", "12", "--candidates", "pool3.csv"], 1,
     "no plan from the --candidates pool of 3 poses identifies the",
     py=f"armcal.plan({ARM.format('arm.toml')}, 12, candidates=d + '/pool3.csv')", py_error="UnusableResultError")

# 18. A negative seed.
case("seed_negative", ["plan", "--robot", "arm.toml", "--points", "12", "--seed", "-1"], 2,
     "-1 is out of range: give a whole number from 0",
     py=f"armcal.plan({ARM.format('arm.toml')}, 12, seed=-1)", py_message="seed = -1 is out of range")

# 19. An output error names the user's path, not the temporary file.
case("output_folder_missing", ["plan", "--robot", "arm.toml", "--points", "12", "-o", "no-such-folder/plan.csv"], 2,
     "no-such-folder/plan.csv: its folder does not exist",
     py=f"armcal.plan({ARM.format('arm.toml')}, 12, output=d + '/no-such-folder/plan.csv')",
     py_message="no-such-folder/plan.csv: its folder does not exist", py_error="FileNotFoundError")

# 20. The real-input keys of issue 23: couplings, error groups, `fixed` and `[prior]`.
for name, extra, message in [
    ("coupling_factor_1e300", '[[coupling]]\njoint = "j3"\nplus = "j2"\nfactor = 1e300\n',
     "`coupling.factor` = 1e300: give a finite, non-zero factor of at most 100 in size"),
    ("coupling_to_itself", '[[coupling]]\njoint = "j2"\nplus = "q2"\n', "`coupling`: joint j2 is coupled to itself"),
    ("coupling_unknown_joint", '[[coupling]]\njoint = "j9"\nplus = "j2"\n',
     "`coupling.joint` = \"j9\" is not a moving joint of the chain; give a URDF joint name (j1, j2, j3) or q1..q3"),
    ("coupling_singular", '[[coupling]]\njoint = "j3"\nplus = "j2"\nfactor = 1.0\n[[coupling]]\njoint = "j2"\nplus = "j3"\nfactor = 1.0\n',
     "C singular"),
    ("errors_unknown_group", 'errors = ["offsets", "wrist"]\n', "`errors`: unknown group \"wrist\""),
    ("fixed_misspelt", 'fixed = ["d_pz_j22"]\n', "did you mean `d_pz_j2`?"),
    ("prior_negative", '[prior]\nangle = -1.0\n', "`prior.angle` = -1: give a standard deviation in degrees, above 0 and at most 180"),
    ("prior_1e300", '[prior]\nlength = 1e300\n', "`prior.length` = 1e300: give a standard deviation above 0"),
    ("compliance_unknown_joint", 'compliance = ["j2", "elbow"]\n',
     "`compliance` names \"elbow\", which is not a moving joint of the chain; give URDF joint names (j1, j2, j3) or q1..q3"),
    ("compliance_twice", 'compliance = ["j2", "q2"]\n', "`compliance` names j2 twice"),
    ("compliance_word", 'compliance = "some"\n', "`compliance` = \"some\": give \"all\" or a list of joint names"),
    ("gravity_zero", 'compliance = "all"\ngravity = [0, 0, 0]\n', "`gravity` must be a finite, non-zero vector"),
    ("gravity_1e300", 'compliance = "all"\ngravity = [0, 0, -1e300]\n', "`gravity` must be a finite, non-zero vector of at most 1000"),
    ("payload_negative", 'compliance = "all"\n[payload]\nmass = -3.0\n', "`payload.mass` = -3: give a mass in kg, from 0 to 100000"),
    ("payload_alone", '[payload]\nmass = 3.0\n', "`[payload]` needs `compliance`"),
]:
    top, table = (extra, "") if not extra.startswith("[") else ("", extra)
    write(f"{name}.toml", robot("arm.urdf", top) + table)
    case(name, ["plan", "--robot", f"{name}.toml", "--points", "12"], 2, message, py=ARM.format(f"{name}.toml"))

# A payload per pose (issue 25): only compliant joints feel it; masses from 0 to 1e5 kg.
write("compliant.toml", robot("arm.urdf", 'compliance = "all"\n'))
case("payloads_rigid", ["plan", "--robot", "arm.toml", "--points", "12", "--payloads", "0,5"], 2,
     "payloads per pose need compliant joints",
     py=f"armcal.plan({ARM.format('arm.toml')}, 12, payloads=[0, 5])")
case("payloads_negative", ["plan", "--robot", "compliant.toml", "--points", "12", "--payloads", "0,-5"], 2,
     "payloads: -5 is not a mass in range",
     py=f"armcal.plan({ARM.format('compliant.toml')}, 12, payloads=[0, -5])")
write("payload_plan.csv", "q1,q2,q3,payload\n" + "".join(
    f"{a},{b},{c},{-3 if i == 4 else 2}\n" for i, (a, b, c) in enumerate([
        (0, 10, 20), (40, -30, 60), (-70, 45, -35), (100, -60, 15), (-120, 20, 80), (150, 70, -50),
        (-20, -80, 30), (65, 35, 95), (-155, -15, -75), (10, 85, 5), (120, -45, -20), (-95, 5, 40)])))
case("payload_column_negative", ["evaluate", "--robot", "compliant.toml", "--plan", "payload_plan.csv"], 2,
     "payload_plan.csv:6: column 4 (`payload`): pose 5: payload = -3 kg is not a mass from 0 to 100000 kg",
     py=f"armcal.evaluate({ARM.format('compliant.toml')}, d + '/payload_plan.csv')")


def toml_str(v):
    return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'


with open(os.path.join(HERE, "cases.toml"), "w") as f:
    f.write("# Written by make.py: the corpus of hostile inputs (issue 24); see make.py for the keys.\n")
    for c in cases:
        f.write("\n[[case]]\n")
        f.write(f"name = {toml_str(c['name'])}\n")
        f.write("args = [" + ", ".join(toml_str(a) for a in c["args"]) + "]\n")
        f.write(f"exit = {c['exit']}\n")
        f.write(f"message = {toml_str(c['message'])}\n")
        for k in ("py", "py_message", "py_error", "setup"):
            if c[k] is not None:
                f.write(f"{k} = {toml_str(c[k])}\n")
print(f"{len(cases)} cases")
