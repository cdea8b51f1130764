<?xml version="1.0"?>
<robot name="primitives">
  <link name="world"/>
  <link name="a">
    <collision><origin xyz="0.5 0.5 0.5" rpy="0 0 0.3"/><geometry><box size="0.2 0.3 0.4"/></geometry></collision>
    <collision><origin xyz="1 1 1"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="j" type="fixed"><parent link="world"/><child link="a"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="b"><collision><geometry><cylinder radius="0.02" length="1"/></geometry></collision></link>
  <joint name="k" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0.1 0.2 0.5" rpy="0.2 0 0"/></joint>
</robot>
