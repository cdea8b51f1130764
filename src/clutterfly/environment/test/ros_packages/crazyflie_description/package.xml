<?xml version="1.0"?>
<package format="2">
  <name>crazyflie_description</name>
  <version>0.0.1</version>
  <description>Test fixture laid out like crazyflie_description: a box drawing of the Crazyflie 2.</description>
  <maintainer email="clutterfly@example.com">clutterfly</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
