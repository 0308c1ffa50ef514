#!/usr/bin/env python3
"""Writes the sim test fixtures (small scenes in every loader's format, and bad files).

Run from this folder: python3 make_fixtures.py. Standard library only; the output is
committed, this script documents how it was made.
"""
import base64
import json
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def box(lo, hi):
    """8 vertices and 12 triangles of an axis-aligned box."""
    v = [((hi[0] if i & 1 else lo[0]), (hi[1] if i & 2 else lo[1]), (hi[2] if i & 4 else lo[2]))
         for i in range(8)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = []
    for q in quads:
        f.append((q[0], q[1], q[2]))
        f.append((q[0], q[2], q[3]))
    return v, f


def tiny_scene():
    """A floor, two chairs and a table: (vertices, colours, faces, face instance ids)."""
    parts = [
        ((-2, -2, -0.02), (2, 2, 0), 0, (120, 120, 120)),
        ((0.5, 0.5, 0), (0.9, 0.9, 0.9), 1, (200, 40, 40)),
        ((-0.9, 0.5, 0), (-0.5, 0.9, 0.9), 2, (40, 200, 40)),
        ((-0.5, -1.2, 0), (0.5, -0.6, 0.75), 3, (40, 40, 200)),
    ]
    V, C, F, I = [], [], [], []
    for lo, hi, inst, col in parts:
        v, f = box(lo, hi)
        b = len(V)
        V += v
        C += [col] * len(v)
        F += [(a + b, c + b, d + b) for a, c, d in f]
        I += [inst] * len(f)
    return V, C, F, I


def write_ply(path, fmt, V, C, F, face_props, extra_vertex=None):
    """face_props: list of (name, type, values); fmt: ascii / binary_little_endian / _big_."""
    lines = ["ply", "format %s 1.0" % fmt, "comment semexp sim test fixture",
             "element vertex %d" % len(V), "property float x", "property float y",
             "property float z"]
    if extra_vertex:
        lines += ["property float %s" % n for n in extra_vertex]
    lines += ["property uchar red", "property uchar green", "property uchar blue",
              "element face %d" % len(F), "property list uchar int vertex_indices"]
    lines += ["property %s %s" % (t, n) for n, t, _ in face_props]
    lines.append("end_header")
    head = ("\n".join(lines) + "\n").encode()
    e = "<" if fmt == "binary_little_endian" else ">"
    nextra = len(extra_vertex or [])
    with open(path, "wb") as out:
        out.write(head)
        if fmt == "ascii":
            for v, c in zip(V, C):
                vals = list(v) + [0.0] * nextra
                out.write((" ".join(repr(float(x)) for x in vals) + " %d %d %d\n" % c).encode())
            for k, f in enumerate(F):
                props = " ".join(str(vals[k]) for _, _, vals in face_props)
                out.write(("3 %d %d %d %s\n" % (f[0], f[1], f[2], props)).encode())
        else:
            for v, c in zip(V, C):
                out.write(struct.pack(e + "%df3B" % (3 + nextra), *(list(v) + [0.0] * nextra), *c))
            for k, f in enumerate(F):
                out.write(struct.pack(e + "B3i", 3, *f))
                for _, t, vals in face_props:
                    out.write(struct.pack(e + ("i" if t == "int" else "I"), vals[k]))


def bundled(name, fmt="binary_little_endian", mutate=None, classes=None):
    V, C, F, I = tiny_scene()
    if mutate:
        V, C, F, I = mutate(V, C, F, I)
    write_ply(os.path.join(HERE, name + "_scene.ply"), fmt, V, C, F, [("instance_id", "int", I)])
    names = ["Floor_01", "ChairA_01", "ChairB_01", "Table_01"]
    cls = classes or ["structure", "chair", "chair", "table"]
    inst = []
    for k in range(4):
        T = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]]
        inst.append({"instance_id": k, "name": names[k], "model": names[k], "category": cls[k],
                     "T_world_model": T, "num_faces": 12})
    with open(os.path.join(HERE, name + "_instances.json"), "w") as out:
        json.dump({"units": "metres", "up": "+Z", "frame": "test", "instances": inst}, out,
                  indent=1)


def matterport(name, unknown_class=False):
    """Matterport3D house_segmentations layout: <house>.ply + <house>.house."""
    V, C, F, I = tiny_scene()
    # Segments: the floor is split into two segments of one object; the table's segment has
    # no object (object_index -1). Segment ids are region * 1000000 + n, as in the dataset.
    seg_of_inst = {0: 1000000, 1: 1000003, 2: 1000004, 3: 1000005}
    S = []
    for k, i in enumerate(I):
        s = seg_of_inst[i]
        if i == 0 and k % 2 == 1:
            s = 1000001
        S.append(s)
    cat_of_inst = {0: 2, 1: 1, 2: 1, 3: 3}
    Cat = [cat_of_inst[i] for i in I]
    Mat = [0] * len(F)
    write_ply(os.path.join(HERE, name + ".ply"), "binary_little_endian", V, C, F,
              [("material_id", "int", Mat), ("segment_id", "int", S), ("category_id", "int", Cat)],
              extra_vertex=["nx", "ny", "nz", "tx", "ty"])
    chair = "spaceship" if unknown_class else "chair"
    lines = [
        "ASCII 1.1",
        "H %s house 0 0 %d %d 5 3 4 1 0 1  0 0 0 0 0  -2 -2 -0.02 2 2 0.9  0 0 0 0 0"
        % (name, len(V), len(F)),
        "L 0 1 - 0 0 0 -2 -2 -0.02 2 2 0.9 0 0 0 0 0",
        "R 0 0 0 0 l 0 0 0 -2 -2 -0.02 2 2 0.9 2.5 0 0 0 0",
        "C 0 1 floor 0 void 0 0 0 0 0",
        "C 1 3 chair 3 %s 0 0 0 0 0" % chair,
        "C 2 2 floor 2 floor 0 0 0 0 0",
        "C 3 4 table 5 table 0 0 0 0 0",
        "O 0 0 2 0 0 -0.01 1 0 0 0 1 0 2 2 0.01 0 0 0 0 0 0 0 0",
        "O 1 0 1 0.7 0.7 0.45 0 1 0 -1 0 0 0.2 0.2 0.45 0 0 0 0 0 0 0 0",
        "O 2 0 1 -0.7 0.7 0.45 1 0 0 0 1 0 0.2 0.2 0.45 0 0 0 0 0 0 0 0",
        "E 0 0 1000000 4 0 0 0 -2 -2 -0.02 2 2 0 0 0 0 0 0",
        "E 1 0 1000001 4 0 0 0 -2 -2 -0.02 2 2 0 0 0 0 0 0",
        "E 2 1 1000003 1 0.7 0.7 0.45 0.5 0.5 0 0.9 0.9 0.9 0 0 0 0 0",
        "E 3 2 1000004 1 -0.7 0.7 0.45 -0.9 0.5 0 -0.5 0.9 0.9 0 0 0 0 0",
        "E 4 -1 1000005 1 0 -0.9 0.4 -0.5 -1.2 0 0.5 -0.6 0.75 0 0 0 0 0",
    ]
    with open(os.path.join(HERE, name + ".house"), "w") as out:
        out.write("\n".join(lines) + "\n")


def obj():
    """OBJ with three objects and a material library."""
    V, C, F, I = tiny_scene()
    names = ["Floor", "Chair_Kitchen_01", "DiningChair.002", "CoffeeTable"]
    mats = ["grey", "red", "green", "blue"]
    with open(os.path.join(HERE, "objects.mtl"), "w") as out:
        for m, c in zip(mats, [(0.5, 0.5, 0.5), (0.8, 0.1, 0.1), (0.1, 0.8, 0.1), (0.1, 0.1, 0.8)]):
            out.write("newmtl %s\nKd %g %g %g\n\n" % (m, *c))
    with open(os.path.join(HERE, "objects.obj"), "w") as out:
        out.write("# semexp sim test fixture\nmtllib objects.mtl\n")
        for v in V:
            out.write("v %g %g %g\n" % v)
        for k in range(4):
            out.write("o %s\nusemtl %s\n" % (names[k], mats[k]))
            for f, i in zip(F, I):
                if i == k:
                    out.write("f %d %d %d\n" % (f[0] + 1, f[1] + 1, f[2] + 1))


def gltf():
    """glTF 2.0 (Y-up) with one box mesh used by two nodes, as .gltf and .glb."""
    v, f = box((-0.2, 0.0, -0.2), (0.2, 0.9, 0.2))  # x, y (up), z
    vb = b"".join(struct.pack("<3f", *p) for p in v)
    ib = b"".join(struct.pack("<3H", *t) for t in f)
    data = vb + ib
    doc = {
        "asset": {"version": "2.0", "generator": "semexp make_fixtures.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "Room", "children": [1, 2]},
            {"name": "ArmChair_01", "mesh": 0, "translation": [1.0, 0.0, -2.0]},
            {"name": "Bookcase", "mesh": 0, "translation": [-1.0, 0.0, 0.5],
             "rotation": [0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4)]},
        ],
        "meshes": [{"name": "box", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1,
                                                   "material": 0}]}],
        "materials": [{"name": "wood", "pbrMetallicRoughness": {
            "baseColorFactor": [0.6, 0.4, 0.2, 1.0]}}],
        "buffers": [{"byteLength": len(data)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(vb), "target": 34962},
            {"buffer": 0, "byteOffset": len(vb), "byteLength": len(ib), "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(v), "type": "VEC3",
             "min": [-0.2, 0.0, -0.2], "max": [0.2, 0.9, 0.2]},
            {"bufferView": 1, "componentType": 5123, "count": 3 * len(f), "type": "SCALAR"},
        ],
    }
    text = dict(doc)
    text["buffers"] = [{"byteLength": len(data), "uri": "data:application/octet-stream;base64,"
                        + base64.b64encode(data).decode()}]
    with open(os.path.join(HERE, "objects.gltf"), "w") as out:
        json.dump(text, out, indent=1)
    js = json.dumps(doc).encode()
    js += b" " * ((4 - len(js) % 4) % 4)
    bin_ = data + b"\0" * ((4 - len(data) % 4) % 4)
    total = 12 + 8 + len(js) + 8 + len(bin_)
    with open(os.path.join(HERE, "objects.glb"), "wb") as out:
        out.write(struct.pack("<4sII", b"glTF", 2, total))
        out.write(struct.pack("<I4s", len(js), b"JSON") + js)
        out.write(struct.pack("<I4s", len(bin_), b"BIN\0") + bin_)


def bad():
    nan = float("nan")
    bundled("bad_nan", mutate=lambda V, C, F, I: (V[:5] + [(0.0, nan, 0.0)] + V[6:], C, F, I))
    bundled("bad_inf", fmt="ascii",
            mutate=lambda V, C, F, I: (V[:3] + [(float("inf"), 0.0, 0.0)] + V[4:], C, F, I))
    bundled("bad_index", mutate=lambda V, C, F, I: (V, C, F[:7] + [(0, 1, 999)] + F[8:], I))
    bundled("bad_empty", mutate=lambda V, C, F, I: (V, C, [], []))
    bundled("bad_class", classes=["structure", "chair", "spaceship", "table"])
    bundled("bad_instance", mutate=lambda V, C, F, I: (V, C, F, I[:20] + [42] + I[21:]))
    # Truncated: the binary good scene cut in the middle of the faces.
    bundled("bad_truncated")
    path = os.path.join(HERE, "bad_truncated_scene.ply")
    with open(path, "rb") as f:
        data = f.read()
    with open(path, "wb") as f:
        f.write(data[: len(data) - 200])
    matterport("bad_house_class", unknown_class=True)
    with open(os.path.join(HERE, "bad_garbage.gltf"), "w") as f:
        f.write('{"asset": {"version": "2.0"}, "nodes": [ {"mesh": 7} ')


if __name__ == "__main__":
    bundled("tiny")
    bundled("tiny_ascii", fmt="ascii")
    bundled("tiny_be", fmt="binary_big_endian")
    matterport("house_fixture")
    obj()
    gltf()
    bad()
