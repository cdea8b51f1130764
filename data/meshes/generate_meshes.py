#!/usr/bin/python3
"""Writes the mesh fixtures of data/meshes/ (docs/environment_format.md, "Meshes").

Every solid is a union of cells of a rectilinear grid; its surface is the set of cell faces
between a filled and an empty cell, outward oriented, so each mesh is closed, consistently
oriented and has no T-junctions (grid points are shared vertices).

  room.obj        a room (floor, ceiling, four walls and a dividing wall with a door opening:
                  ONE closed non-convex mesh, object 'room') and a table (top and four legs: ONE
                  closed non-convex mesh, object 'table'); z up, metres.
  ell.{obj,stl,ply,dae,glb,3mf}
                  the same asymmetric L-shaped block written in six formats: OBJ, STL and PLY in
                  metres, z up, as is; the DAE in centimetres (<unit meter="0.01"/>, Z_UP) under a
                  node that translates it; the GLB y up (glTF's convention) under a node that
                  translates it; the 3MF in millimetres (its unit attribute). Every file reads to
                  the same solid in metres, z up: x in [0, 0.4], y in [0, 0.2], z in [0, 0.3], with
                  the notch (empty) at x > 0.1, z > 0.1.
  open_box.obj    a cube without its top face (4 open edges): bad input.
  no_faces.ply    a PLY with vertices and no faces: bad input for the mesh reader.

Run from anywhere: /usr/bin/python3 data/meshes/generate_meshes.py
"""
import json
import os
import struct
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))


def cell_solid(xs, ys, zs, filled):
    """(vertices, triangles) of the boundary of a union of grid cells."""
    index = {}
    vertices = []

    def vid(i, j, k):
        key = (i, j, k)
        if key not in index:
            index[key] = len(vertices)
            vertices.append((xs[i], ys[j], zs[k]))
        return index[key]

    tris = []
    for (i, j, k) in sorted(filled):
        for axis in range(3):
            for side in (0, 1):
                n = [i, j, k]
                n[axis] += 1 if side else -1
                if tuple(n) in filled:
                    continue
                # Face corners on the plane (cell index + side) along `axis`.
                base = [i, j, k]
                base[axis] += side
                u, w = (axis + 1) % 3, (axis + 2) % 3
                corners = []
                for du, dw in ((0, 0), (1, 0), (1, 1), (0, 1)):
                    c = list(base)
                    c[u] += du
                    c[w] += dw
                    corners.append(vid(*c))
                # (u, w) is counter-clockwise seen from +axis: outward for side 1.
                if not side:
                    corners.reverse()
                tris.append((corners[0], corners[1], corners[2]))
                tris.append((corners[0], corners[2], corners[3]))
    return vertices, tris


def room():
    # Interior x in [0, 3], y in [0, 1.6], z in [0, 1.2]; walls 0.1 thick; the dividing wall
    # x in [1.4, 1.5] with a door y in [0.55, 1.05], z in [0, 0.9].
    xs = [-0.1, 0.0, 1.4, 1.5, 3.0, 3.1]
    ys = [-0.1, 0.0, 0.55, 1.05, 1.6, 1.7]
    zs = [-0.1, 0.0, 0.9, 1.2, 1.3]
    filled = set()
    for i in range(5):
        for j in range(5):
            for k in range(4):
                shell = i in (0, 4) or j in (0, 4) or k in (0, 3)
                divider = i == 2 and not (j == 2 and k == 1)
                if shell or divider:
                    filled.add((i, j, k))
    return cell_solid(xs, ys, zs, filled)


def table():
    # Top z in [0.5, 0.56] over x in [2.0, 2.8], y in [0.3, 1.3]; legs 0.06 square at the
    # corners, z in [0, 0.5].
    xs = [2.0, 2.06, 2.74, 2.8]
    ys = [0.3, 0.36, 1.24, 1.3]
    zs = [0.0, 0.5, 0.56]
    filled = set()
    for i in range(3):
        for j in range(3):
            filled.add((i, j, 1))
            if i != 1 and j != 1:
                filled.add((i, j, 0))
    return cell_solid(xs, ys, zs, filled)


def ell():
    # x in [0, 0.4], y in [0, 0.2], z in [0, 0.3]; the notch x > 0.1, z > 0.1 is empty.
    xs = [0.0, 0.1, 0.4]
    ys = [0.0, 0.2]
    zs = [0.0, 0.1, 0.3]
    return cell_solid(xs, ys, zs, {(0, 0, 0), (1, 0, 0), (0, 0, 1)})


def fmt(v):
    return "%.9g" % v


def write_obj(path, objects):
    lines = ["# written by data/meshes/generate_meshes.py"]
    offset = 1
    for name, (verts, tris) in objects:
        lines.append("o " + name)
        lines += ["v %s %s %s" % tuple(fmt(c) for c in v) for v in verts]
        lines += ["f %d %d %d" % tuple(t + offset for t in tri) for tri in tris]
        offset += len(verts)
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def normal(verts, tri):
    a, b, c = (verts[t] for t in tri)
    u = [b[i] - a[i] for i in range(3)]
    w = [c[i] - a[i] for i in range(3)]
    n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
    s = sum(x * x for x in n) ** 0.5
    return [x / s for x in n]


def write_stl(path, verts, tris):
    lines = ["solid ell"]
    for tri in tris:
        lines.append("  facet normal %s %s %s" % tuple(fmt(c) for c in normal(verts, tri)))
        lines.append("    outer loop")
        lines += ["      vertex %s %s %s" % tuple(fmt(c) for c in verts[t]) for t in tri]
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append("endsolid ell")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def write_ply(path, verts, tris):
    lines = ["ply", "format ascii 1.0", "element vertex %d" % len(verts),
             "property float x", "property float y", "property float z"]
    if tris is not None:
        lines += ["element face %d" % len(tris), "property list uchar int vertex_indices"]
    lines.append("end_header")
    lines += ["%s %s %s" % tuple(fmt(c) for c in v) for v in verts]
    if tris is not None:
        lines += ["3 %d %d %d" % tri for tri in tris]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def write_dae(path, verts, tris, offset_m):
    # Centimetres, Z up; the node translates by offset_m (in file units: cm), and the
    # coordinates are written relative to it, so the solid ends where the OBJ has it.
    cm = [[(v[i] - offset_m[i]) * 100.0 for i in range(3)] for v in verts]
    positions = " ".join(fmt(c) for v in cm for c in v)
    indices = " ".join(str(t) for tri in tris for t in tri)
    t = [fmt(c * 100.0) for c in offset_m]
    text = f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>
    <unit name="centimeter" meter="0.01"/>
    <up_axis>Z_UP</up_axis>
  </asset>
  <library_geometries>
    <geometry id="ell-mesh" name="ell">
      <mesh>
        <source id="ell-positions">
          <float_array id="ell-positions-array" count="{3 * len(verts)}">{positions}</float_array>
          <technique_common>
            <accessor source="#ell-positions-array" count="{len(verts)}" stride="3">
              <param name="X" type="float"/>
              <param name="Y" type="float"/>
              <param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="ell-vertices">
          <input semantic="POSITION" source="#ell-positions"/>
        </vertices>
        <triangles count="{len(tris)}">
          <input semantic="VERTEX" source="#ell-vertices" offset="0"/>
          <p>{indices}</p>
        </triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene" name="scene">
      <node id="ell" name="ell">
        <translate>{t[0]} {t[1]} {t[2]}</translate>
        <instance_geometry url="#ell-mesh"/>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene>
    <instance_visual_scene url="#scene"/>
  </scene>
</COLLADA>
"""
    with open(path, "w") as f:
        f.write(text)


def z_up_to_y_up(p):
    # glTF is y up: a z-up point (x, y, z) is (x, z, -y) there.
    return (p[0], p[2], -p[1])


def write_glb(path, verts, tris, offset_m):
    local = [z_up_to_y_up([v[i] - offset_m[i] for i in range(3)]) for v in verts]
    pos = b"".join(struct.pack("<3f", *v) for v in local)
    idx = b"".join(struct.pack("<I", t) for tri in tris for t in tri)
    binary = pos + idx
    while len(binary) % 4:
        binary += b"\0"
    lo = [min(v[i] for v in local) for i in range(3)]
    hi = [max(v[i] for v in local) for i in range(3)]
    doc = {
        "asset": {"version": "2.0", "generator": "data/meshes/generate_meshes.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "ell", "mesh": 0, "translation": list(z_up_to_y_up(offset_m))}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
        "buffers": [{"byteLength": len(binary)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx), "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(local), "type": "VEC3",
             "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5125, "count": 3 * len(tris), "type": "SCALAR"},
        ],
    }
    text = json.dumps(doc, separators=(",", ":")).encode()
    while len(text) % 4:
        text += b" "
    body = struct.pack("<II", len(text), 0x4E4F534A) + text
    body += struct.pack("<II", len(binary), 0x004E4942) + binary
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)


def write_3mf(path, verts, tris):
    mm = [[c * 1000.0 for c in v] for v in verts]
    vx = "\n".join('<vertex x="%s" y="%s" z="%s"/>' % tuple(fmt(c) for c in v) for v in mm)
    tx = "\n".join('<triangle v1="%d" v2="%d" v3="%d"/>' % t for t in tris)
    model = f"""<?xml version="1.0" encoding="UTF-8"?>
<model unit="millimeter" xml:lang="en-US" xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">
<resources>
<object id="1" type="model">
<mesh>
<vertices>
{vx}
</vertices>
<triangles>
{tx}
</triangles>
</mesh>
</object>
</resources>
<build>
<item objectid="1"/>
</build>
</model>
"""
    types = """<?xml version="1.0" encoding="UTF-8"?>
<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">
<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>
<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>
</Types>
"""
    rels = """<?xml version="1.0" encoding="UTF-8"?>
<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">
<Relationship Target="/3D/3dmodel.model" Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>
</Relationships>
"""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, text in (("[Content_Types].xml", types), ("_rels/.rels", rels),
                           ("3D/3dmodel.model", model)):
            info = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
            z.writestr(info, text)


def main():
    write_obj(os.path.join(HERE, "room.obj"), [("room", room()), ("table", table())])
    verts, tris = ell()
    write_obj(os.path.join(HERE, "ell.obj"), [("ell", (verts, tris))])
    write_stl(os.path.join(HERE, "ell.stl"), verts, tris)
    write_ply(os.path.join(HERE, "ell.ply"), verts, tris)
    write_dae(os.path.join(HERE, "ell.dae"), verts, tris, (0.05, 0.02, 0.03))
    write_glb(os.path.join(HERE, "ell.glb"), verts, tris, (0.05, 0.02, 0.03))
    write_3mf(os.path.join(HERE, "ell.3mf"), verts, tris)
    cube = cell_solid([0.0, 0.1], [0.0, 0.1], [0.0, 0.1], {(0, 0, 0)})
    open_tris = [t for t in cube[1] if not all(cube[0][v][2] == 0.1 for v in t)]
    write_obj(os.path.join(HERE, "open_box.obj"), [("open_box", (cube[0], open_tris))])
    write_ply(os.path.join(HERE, "no_faces.ply"), verts, None)


if __name__ == "__main__":
    main()
