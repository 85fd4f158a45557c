<?xml version="1.0"?>
<!-- A 3-joint arm for armcal's hostile-input corpus: kinematics only. -->
<robot name="arm3" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="c0"/>
  <link name="c1"/>
  <link name="c2"/>
  <link name="c3"/>
  <link name="c4"/>
  <link name="c5"/>
  <link name="c6"/>
  <link name="c7"/>
  <link name="c8"/>
  <link name="c9"/>
  <link name="c10"/>
  <link name="c11"/>
  <link name="c12"/>
  <link name="c13"/>
  <link name="c14"/>
  <link name="c15"/>
  <link name="c16"/>
  <link name="c17"/>
  <link name="c18"/>
  <link name="c19"/>
  <link name="c20"/>
  <link name="c21"/>
  <link name="c22"/>
  <link name="c23"/>
  <link name="c24"/>
  <link name="c25"/>
  <link name="c26"/>
  <link name="c27"/>
  <link name="c28"/>
  <link name="c29"/>
  <link name="c30"/>
  <link name="c31"/>
  <link name="c32"/>
  <link name="c33"/>
  <link name="c34"/>
  <link name="c35"/>
  <link name="c36"/>
  <link name="c37"/>
  <link name="c38"/>
  <link name="c39"/>
  <link name="c40"/>
  <link name="c41"/>
  <link name="c42"/>
  <link name="c43"/>
  <link name="c44"/>
  <link name="c45"/>
  <link name="c46"/>
  <link name="c47"/>
  <link name="c48"/>
  <link name="c49"/>
  <link name="c50"/>
  <link name="c51"/>
  <link name="c52"/>
  <link name="c53"/>
  <link name="c54"/>
  <link name="c55"/>
  <link name="c56"/>
  <link name="c57"/>
  <link name="c58"/>
  <link name="c59"/>
  <link name="c60"/>
  <link name="c61"/>
  <link name="c62"/>
  <link name="c63"/>
  <link name="c64"/>
  <link name="c65"/>
  <link name="c66"/>
  <link name="c67"/>
  <link name="c68"/>
  <link name="c69"/>
  <link name="c70"/>
  <link name="c71"/>
  <link name="c72"/>
  <link name="c73"/>
  <link name="c74"/>
  <link name="c75"/>
  <link name="c76"/>
  <link name="c77"/>
  <link name="c78"/>
  <link name="c79"/>
  <link name="c80"/>
  <link name="c81"/>
  <link name="c82"/>
  <link name="c83"/>
  <link name="c84"/>
  <link name="c85"/>
  <link name="c86"/>
  <link name="c87"/>
  <link name="c88"/>
  <link name="c89"/>
  <link name="c90"/>
  <link name="c91"/>
  <link name="c92"/>
  <link name="c93"/>
  <link name="c94"/>
  <link name="c95"/>
  <link name="c96"/>
  <link name="c97"/>
  <link name="c98"/>
  <link name="c99"/>
  <link name="c100"/>
  <joint name="c0" type="revolute"><parent link="c0"/><child link="c1"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c1" type="revolute"><parent link="c1"/><child link="c2"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c2" type="revolute"><parent link="c2"/><child link="c3"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c3" type="revolute"><parent link="c3"/><child link="c4"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c4" type="revolute"><parent link="c4"/><child link="c5"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c5" type="revolute"><parent link="c5"/><child link="c6"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c6" type="revolute"><parent link="c6"/><child link="c7"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c7" type="revolute"><parent link="c7"/><child link="c8"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c8" type="revolute"><parent link="c8"/><child link="c9"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c9" type="revolute"><parent link="c9"/><child link="c10"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c10" type="revolute"><parent link="c10"/><child link="c11"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c11" type="revolute"><parent link="c11"/><child link="c12"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c12" type="revolute"><parent link="c12"/><child link="c13"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c13" type="revolute"><parent link="c13"/><child link="c14"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c14" type="revolute"><parent link="c14"/><child link="c15"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c15" type="revolute"><parent link="c15"/><child link="c16"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c16" type="revolute"><parent link="c16"/><child link="c17"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c17" type="revolute"><parent link="c17"/><child link="c18"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c18" type="revolute"><parent link="c18"/><child link="c19"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c19" type="revolute"><parent link="c19"/><child link="c20"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c20" type="revolute"><parent link="c20"/><child link="c21"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c21" type="revolute"><parent link="c21"/><child link="c22"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c22" type="revolute"><parent link="c22"/><child link="c23"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c23" type="revolute"><parent link="c23"/><child link="c24"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c24" type="revolute"><parent link="c24"/><child link="c25"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c25" type="revolute"><parent link="c25"/><child link="c26"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c26" type="revolute"><parent link="c26"/><child link="c27"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c27" type="revolute"><parent link="c27"/><child link="c28"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c28" type="revolute"><parent link="c28"/><child link="c29"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c29" type="revolute"><parent link="c29"/><child link="c30"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c30" type="revolute"><parent link="c30"/><child link="c31"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c31" type="revolute"><parent link="c31"/><child link="c32"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c32" type="revolute"><parent link="c32"/><child link="c33"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c33" type="revolute"><parent link="c33"/><child link="c34"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c34" type="revolute"><parent link="c34"/><child link="c35"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c35" type="revolute"><parent link="c35"/><child link="c36"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c36" type="revolute"><parent link="c36"/><child link="c37"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c37" type="revolute"><parent link="c37"/><child link="c38"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c38" type="revolute"><parent link="c38"/><child link="c39"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c39" type="revolute"><parent link="c39"/><child link="c40"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c40" type="revolute"><parent link="c40"/><child link="c41"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c41" type="revolute"><parent link="c41"/><child link="c42"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c42" type="revolute"><parent link="c42"/><child link="c43"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c43" type="revolute"><parent link="c43"/><child link="c44"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c44" type="revolute"><parent link="c44"/><child link="c45"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c45" type="revolute"><parent link="c45"/><child link="c46"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c46" type="revolute"><parent link="c46"/><child link="c47"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c47" type="revolute"><parent link="c47"/><child link="c48"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c48" type="revolute"><parent link="c48"/><child link="c49"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c49" type="revolute"><parent link="c49"/><child link="c50"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c50" type="revolute"><parent link="c50"/><child link="c51"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c51" type="revolute"><parent link="c51"/><child link="c52"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c52" type="revolute"><parent link="c52"/><child link="c53"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c53" type="revolute"><parent link="c53"/><child link="c54"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c54" type="revolute"><parent link="c54"/><child link="c55"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c55" type="revolute"><parent link="c55"/><child link="c56"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c56" type="revolute"><parent link="c56"/><child link="c57"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c57" type="revolute"><parent link="c57"/><child link="c58"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c58" type="revolute"><parent link="c58"/><child link="c59"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c59" type="revolute"><parent link="c59"/><child link="c60"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c60" type="revolute"><parent link="c60"/><child link="c61"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c61" type="revolute"><parent link="c61"/><child link="c62"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c62" type="revolute"><parent link="c62"/><child link="c63"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c63" type="revolute"><parent link="c63"/><child link="c64"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c64" type="revolute"><parent link="c64"/><child link="c65"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c65" type="revolute"><parent link="c65"/><child link="c66"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c66" type="revolute"><parent link="c66"/><child link="c67"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c67" type="revolute"><parent link="c67"/><child link="c68"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c68" type="revolute"><parent link="c68"/><child link="c69"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c69" type="revolute"><parent link="c69"/><child link="c70"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c70" type="revolute"><parent link="c70"/><child link="c71"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c71" type="revolute"><parent link="c71"/><child link="c72"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c72" type="revolute"><parent link="c72"/><child link="c73"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c73" type="revolute"><parent link="c73"/><child link="c74"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c74" type="revolute"><parent link="c74"/><child link="c75"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c75" type="revolute"><parent link="c75"/><child link="c76"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c76" type="revolute"><parent link="c76"/><child link="c77"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c77" type="revolute"><parent link="c77"/><child link="c78"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c78" type="revolute"><parent link="c78"/><child link="c79"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c79" type="revolute"><parent link="c79"/><child link="c80"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c80" type="revolute"><parent link="c80"/><child link="c81"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c81" type="revolute"><parent link="c81"/><child link="c82"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c82" type="revolute"><parent link="c82"/><child link="c83"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c83" type="revolute"><parent link="c83"/><child link="c84"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c84" type="revolute"><parent link="c84"/><child link="c85"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c85" type="revolute"><parent link="c85"/><child link="c86"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c86" type="revolute"><parent link="c86"/><child link="c87"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c87" type="revolute"><parent link="c87"/><child link="c88"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c88" type="revolute"><parent link="c88"/><child link="c89"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c89" type="revolute"><parent link="c89"/><child link="c90"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c90" type="revolute"><parent link="c90"/><child link="c91"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c91" type="revolute"><parent link="c91"/><child link="c92"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c92" type="revolute"><parent link="c92"/><child link="c93"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c93" type="revolute"><parent link="c93"/><child link="c94"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c94" type="revolute"><parent link="c94"/><child link="c95"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c95" type="revolute"><parent link="c95"/><child link="c96"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c96" type="revolute"><parent link="c96"/><child link="c97"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c97" type="revolute"><parent link="c97"/><child link="c98"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c98" type="revolute"><parent link="c98"/><child link="c99"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c99" type="revolute"><parent link="c99"/><child link="c100"/>
    <origin xyz="0.01 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
