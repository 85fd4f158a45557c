<?xml version="1.0"?>
<!-- A SCARA-like planar 3R arm: links of 260, 180 and 120 mm at three heights, the
     elbow's frame mounted upside down (rolled by π, so its axis is written as −z).
     Every joint turns about the base z axis and every link lies along +x at zero,
     so armcal reads it as the planar arm of model (1). -->
<robot name="planar3">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="flange"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.35" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="50" velocity="3"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.26 0 -0.04" rpy="3.141592653589793 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="3"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.18 0 0.03" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="link3"/>
    <child link="flange"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
