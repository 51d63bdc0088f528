#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Writes scenes/outdoor/: boxes.gltf (a grey ground 60 m square, a red box and a tall white
one, a camera; no lamp) and sky.hdr (a 128 x 64 lat-long sky that nothing about is symmetric:
a gradient tinted by quadrant of longitude, a dim ground half and a small sun 35 degrees up),
which the scene names in its scenes[0].extras (env, env_rotate). The scene pt and gbgi are
compared on outdoors under an environment map (README). Python 3, no other dependency."""
import base64
import json
import math
import os
import struct
import sys

W_MAP, H_MAP = 128, 64


def sky_texel(i, j):
    s, t = (i + 0.5) / W_MAP, (j + 0.5) / H_MAP
    th, ph = math.pi * t, 2.0 * math.pi * (s - 0.5)
    d = (math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph))
    if d[1] > 0.0:
        tint = [(1.0, 0.9, 0.8), (0.8, 1.0, 0.9), (0.9, 0.8, 1.0), (1.0, 1.0, 0.7)][int(4 * s) % 4]
        c = [(0.2 + 0.8 * d[1]) * tint[0], (0.35 + 0.65 * d[1]) * tint[1], (0.8 + 0.2 * d[1]) * tint[2]]
    else:
        c = [0.12, 0.09, 0.06]
    el, sp = math.radians(35.0), 2.0 * math.pi * (0.6 - 0.5)
    sun = (math.cos(el) * math.cos(sp), math.sin(el), math.cos(el) * math.sin(sp))
    if sum(a * b for a, b in zip(d, sun)) > math.cos(1.2 * math.pi / H_MAP):
        c = [c[0] + 100.0, c[1] + 90.0, c[2] + 75.0]
    return c


def write_hdr(path):
    with open(path, "wb") as f:
        f.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (H_MAP, W_MAP))
        for j in range(H_MAP):
            for i in range(W_MAP):
                c = sky_texel(i, j)
                mant, e = math.frexp(max(c))
                k = mant * 256.0 / max(c)
                f.write(bytes([int(c[0] * k), int(c[1] * k), int(c[2] * k), e + 128]))


def box(lo, hi):
    """24 vertices (flat normals) and 36 indices of an axis-aligned box, faces CCW outside."""
    pos, nrm, idx = [], [], []
    for axis in range(3):
        for side in (0, 1):
            u, v = (axis + 1) % 3, (axis + 2) % 3
            n = [0.0, 0.0, 0.0]
            n[axis] = 1.0 if side else -1.0
            base = len(pos)
            for cu, cv in ((0, 0), (1, 0), (1, 1), (0, 1)):
                p = [0.0, 0.0, 0.0]
                p[axis] = hi[axis] if side else lo[axis]
                p[u] = hi[u] if cu else lo[u]
                p[v] = hi[v] if cv else lo[v]
                pos.append(p)
                nrm.append(n)
            # (u, v) order is CCW about +axis: keep it on the + side, reverse it on the - side.
            quad = [0, 1, 2, 0, 2, 3] if side else [0, 2, 1, 0, 3, 2]
            idx += [base + q for q in quad]
    return pos, nrm, idx


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenes", "outdoor")
    out = sys.argv[1] if len(sys.argv) > 1 else root
    os.makedirs(out, exist_ok=True)
    write_hdr(os.path.join(out, "sky.hdr"))
    meshes = [
        ([[-30, 0, -30], [-30, 0, 30], [30, 0, 30], [30, 0, -30]], [[0, 1, 0]] * 4, [0, 1, 2, 0, 2, 3]),
        box([-0.5, 0, -0.5], [0.5, 1, 0.5]),
        box([0.9, 0, -1.4], [1.5, 2.2, -0.8]),
    ]
    blob, views, accessors, gmeshes = b"", [], [], []
    for k, (pos, nrm, idx) in enumerate(meshes):
        prims = {}
        for name, data, fmt, typ, comp in (("POSITION", pos, "<3f", "VEC3", 5126), ("NORMAL", nrm, "<3f", "VEC3", 5126),
                                           ("indices", idx, "<I", "SCALAR", 5125)):
            raw = b"".join(struct.pack(fmt, *(v if isinstance(v, list) else [v])) for v in data)
            views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(raw)})
            acc = {"bufferView": len(views) - 1, "componentType": comp, "count": len(data), "type": typ}
            if name == "POSITION":
                acc["min"] = [min(p[c] for p in pos) for c in range(3)]
                acc["max"] = [max(p[c] for p in pos) for c in range(3)]
            accessors.append(acc)
            prims[name] = len(accessors) - 1
            blob += raw
        gmeshes.append({"primitives": [{"attributes": {"POSITION": prims["POSITION"], "NORMAL": prims["NORMAL"]},
                                        "indices": prims["indices"], "material": k}]})
    # The camera of tests/test_gbgi.c's outdoor scene: at (-2, 2.2, 4.5) looking along
    # (0.4, -0.35, -1), +Y up, 0.8 rad vertical field.
    f = [0.4, -0.35, -1.0]
    fl = math.sqrt(sum(x * x for x in f))
    f = [x / fl for x in f]
    r = [f[1] * 0 - f[2] * 1, f[2] * 0 - f[0] * 0, f[0] * 1 - f[1] * 0]
    rl = math.sqrt(sum(x * x for x in r))
    r = [x / rl for x in r]
    u = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
    # Node matrix, column-major: columns right, up, -forward, translation.
    m = r + [0] + u + [0] + [-x for x in f] + [0] + [-2.0, 2.2, 4.5, 1]

    def lambert(name, c):
        return {"name": name, "pbrMetallicRoughness": {"baseColorFactor": c + [1.0], "metallicFactor": 0.0,
                                                       "roughnessFactor": 1.0},
                "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}}

    gltf = {
        "asset": {"version": "2.0", "generator": "gbgi tools/make_outdoor_scene.py"},
        "extensionsUsed": ["KHR_materials_specular"],
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2, 3], "extras": {"env": "sky.hdr", "env_rotate": 200.0, "width": 192,
                                                      "height": 128}}],
        "nodes": [{"mesh": 0}, {"mesh": 1}, {"mesh": 2}, {"camera": 0, "matrix": m}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.5, "znear": 0.01}}],
        "meshes": gmeshes,
        "materials": [lambert("ground", [0.5, 0.5, 0.5]), lambert("red", [0.7, 0.25, 0.2]),
                      lambert("white", [0.8, 0.8, 0.8])],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
    }
    with open(os.path.join(out, "boxes.gltf"), "w") as fh:
        json.dump(gltf, fh, indent=1)
        fh.write("\n")


if __name__ == "__main__":
    main()
