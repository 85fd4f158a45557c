<?xml version="1.0"?>
<!-- A 2R arm on a wall: both joints turn about the base +y axis, so the arm moves in
     the vertical (x, z) plane, with links of 400 and 300 mm along +x at zero. armcal
     reads it as the planar arm of model (1) in that plane: the measurement files'
     x and y columns hold the base x and z, and θ = −q (a turn about +y is clockwise
     seen from +y, the plane's normal being −y). -->
<robot name="wall2">
  <link name="wall"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="hand"/>
  <joint name="shoulder" type="revolute">
    <parent link="wall"/>
    <child link="upper"/>
    <origin xyz="0 0.15 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/>
    <child link="fore"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="2"/>
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="fore"/>
    <child link="hand"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
</robot>
