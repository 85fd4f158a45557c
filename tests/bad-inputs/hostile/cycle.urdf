<?xml version="1.0"?>
<!-- A 3-joint arm for armcal's hostile-input corpus: kinematics only. -->
<robot name="arm3" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="a"/>
  <link name="b"/>
  <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="ba" type="revolute"><parent link="b"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
