#!/usr/bin/env python3
"""Writes crazyflie_description/, a ROS package laid out like whoenig/crazyflie_ros's
crazyflie_description (package.xml, urdf/, meshes/ with a COLLADA visual mesh), for the loader
tests. Everything here is our own: a plain-box drawing of the Crazyflie 2 (92 mm rotor to rotor)
and a collision mesh that encloses it with its propellers.

    /usr/bin/python3 src/clutterfly/environment/test/ros_packages/make_crazyflie_description.py

The real package's URDF (a xacro) has only a <visual> with
package://crazyflie_description/meshes/crazyflie2.dae; crazyflie2_visual_only.urdf is that case,
crazyflie2.urdf adds a <collision> mesh (STL) as a description meant for collision checking has.
"""
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
PKG = os.path.join(HERE, "crazyflie_description")

# Boxes (centre, half sizes) in metres: the body plate, four arms along the diagonals (drawn
# axis-aligned in the arm frame and rotated below), four motor pods.
ARM = 0.046  # rotor axis distance from the centre (92 mm rotor to rotor)
PROP = 0.0235  # propeller radius
COLLISION_RADIUS = ARM + PROP + 0.0005  # encloses the propeller tips
COLLISION_Z = (-0.012, 0.018)


def boxes():
    out = [((0.0, 0.0, 0.0), (0.016, 0.016, 0.004))]
    for k in range(4):
        a = math.pi / 4 + k * math.pi / 2
        c, s = math.cos(a), math.sin(a)
        out.append(((0.5 * ARM * c, 0.5 * ARM * s, 0.0), (0.5 * ARM * abs(c) + 0.002, 0.5 * ARM * abs(s) + 0.002, 0.002)))
        out.append(((ARM * c, ARM * s, 0.006), (0.004, 0.004, 0.008)))
    return out


def box_triangles(centre, half):
    cx, cy, cz = centre
    hx, hy, hz = half
    v = [(cx + (hx if i & 1 else -hx), cy + (hy if i & 2 else -hy), cz + (hz if i & 4 else -hz)) for i in range(8)]
    faces = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = []
    for a, b, c, d in faces:
        tris.append((v[a], v[b], v[c]))
        tris.append((v[a], v[c], v[d]))
    return tris


def write_dae(path):
    tris = [t for b in boxes() for t in box_triangles(*b)]
    positions = " ".join("%.6g %.6g %.6g" % p for t in tris for p in t)
    indices = " ".join(str(i) for i in range(3 * len(tris)))
    text = f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>
    <contributor><authoring_tool>clutterfly make_crazyflie_description.py</authoring_tool></contributor>
    <unit name="meter" meter="1"/>
    <up_axis>Z_UP</up_axis>
  </asset>
  <library_geometries>
    <geometry id="body-mesh" name="body">
      <mesh>
        <source id="body-positions">
          <float_array id="body-positions-array" count="{9 * len(tris)}">{positions}</float_array>
          <technique_common>
            <accessor source="#body-positions-array" count="{3 * len(tris)}" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="body-vertices"><input semantic="POSITION" source="#body-positions"/></vertices>
        <triangles count="{len(tris)}">
          <input semantic="VERTEX" source="#body-vertices" offset="0"/>
          <p>{indices}</p>
        </triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="Scene" name="Scene">
      <node id="body" name="body" type="NODE">
        <instance_geometry url="#body-mesh"/>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
"""
    with open(path, "w") as f:
        f.write(text)


def write_collision_stl(path, sides=8):
    # A prism whose inscribed circle is COLLISION_RADIUS: it contains the disc the propellers sweep.
    r = COLLISION_RADIUS / math.cos(math.pi / sides)
    z0, z1 = COLLISION_Z
    ring = [(r * math.cos(2 * math.pi * (k + 0.5) / sides), r * math.sin(2 * math.pi * (k + 0.5) / sides)) for k in range(sides)]
    tris = []
    for k in range(sides):
        (ax, ay), (bx, by) = ring[k], ring[(k + 1) % sides]
        tris += [((ax, ay, z0), (bx, by, z0), (bx, by, z1)), ((ax, ay, z0), (bx, by, z1), (ax, ay, z1))]
        tris += [((0, 0, z1), (ax, ay, z1), (bx, by, z1)), ((0, 0, z0), (bx, by, z0), (ax, ay, z0))]
    with open(path, "w") as f:
        f.write("solid crazyflie2_collision\n")
        for t in tris:
            f.write("facet normal 0 0 0\nouter loop\n")
            for p in t:
                f.write("vertex %.6f %.6f %.6f\n" % p)
            f.write("endloop\nendfacet\n")
        f.write("endsolid crazyflie2_collision\n")


PACKAGE_XML = """<?xml version="1.0"?>
<package format="2">
  <name>crazyflie_description</name>
  <version>0.0.1</version>
  <description>Test fixture laid out like crazyflie_description: a box drawing of the Crazyflie 2.</description>
  <maintainer email="clutterfly@example.com">clutterfly</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
"""

URDF = """<?xml version="1.0"?>
<robot name="crazyflie2">
  <link name="base_link">
    <inertial>
      <mass value="0.027"/>
      <origin xyz="0 0 0"/>
      <inertia ixx="2.3951e-5" ixy="0.0" ixz="0.0" iyy="2.3951e-5" iyz="0.0" izz="3.2347e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://crazyflie_description/meshes/crazyflie2.dae"/>
      </geometry>
    </visual>
{collision}  </link>
</robot>
"""

COLLISION = """    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://crazyflie_description/meshes/crazyflie2_collision.stl"/>
      </geometry>
    </collision>
"""


def main():
    os.makedirs(os.path.join(PKG, "meshes"), exist_ok=True)
    os.makedirs(os.path.join(PKG, "urdf"), exist_ok=True)
    with open(os.path.join(PKG, "package.xml"), "w") as f:
        f.write(PACKAGE_XML)
    with open(os.path.join(PKG, "urdf", "crazyflie2.urdf"), "w") as f:
        f.write(URDF.format(collision=COLLISION))
    with open(os.path.join(PKG, "urdf", "crazyflie2_visual_only.urdf"), "w") as f:
        f.write(URDF.format(collision=""))
    write_dae(os.path.join(PKG, "meshes", "crazyflie2.dae"))
    write_collision_stl(os.path.join(PKG, "meshes", "crazyflie2_collision.stl"))


if __name__ == "__main__":
    main()
