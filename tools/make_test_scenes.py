#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Writes the loader's feature scenes (scenes/test/) and malformed inputs (scenes/bad/).

Run from anywhere: python3 tools/make_test_scenes.py. Standard library only. The files are
small and committed; tests/test_scene.c loads them and scenes/bad/EXPECTED.txt lists, for each
bad file, the status and a message substring the loader must give (the fuzzer's regression
corpus follows the same format).
"""
import base64
import json
import math
import os
import struct

from gltf_buffer import FLOAT, U8, U16, U32, GltfBuffer, png_encode

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TEST = os.path.join(ROOT, "scenes", "test")
BAD = os.path.join(ROOT, "scenes", "bad")
LUMENS_PER_WATT = 683.0  # KHR_lights_punctual's candela and lux to W/sr and W/m² (DESIGN §2)

# Malformed files found by the fuzzer and committed by hand (EXPECTED.txt keeps their lines).
FUZZER_FINDS = [
    ("emissive_overflow.gltf", "GLTF",
     "material 0: emissive radiance 5e+105 (emissiveFactor × emissiveStrength) is beyond 1e+30"),
    ("light_overflow.gltf", "GLTF", "light 0 (node 1): intensity × color 1e+300 is beyond 1e+30"),
]


# A unit quad in the z = 0 plane facing +z (counter-clockwise seen from +z).
QUAD_P = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
QUAD_N = [(0, 0, 1)] * 4
QUAD_T = [(0, 0), (1, 0), (1, 1), (0, 1)]
QUAD_I = [0, 1, 2, 0, 2, 3]


Buf = GltfBuffer


def quad_primitive(buf, ctype=U16, normals=True, uvs=True, material=None, pts=None, idx=None):
    pts = pts or QUAD_P
    attrs = {"POSITION": buf.vec3(pts)}
    if normals:
        attrs["NORMAL"] = buf.vec3(QUAD_N[:1] * len(pts))
    if uvs:
        attrs["TEXCOORD_0"] = buf.vec2((QUAD_T * ((len(pts) + 3) // 4))[:len(pts)])
    prim = {"attributes": attrs}
    if ctype:
        prim["indices"] = buf.indices(idx if idx is not None else QUAD_I, ctype)
    if material is not None:
        prim["material"] = material
    return prim


def emissive():
    """A fresh emissive grey material (fresh: callers modify it)."""
    return {"emissiveFactor": [1, 1, 1], "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1]}}


def doc(buf, meshes, nodes, scene_nodes=None, **top):
    d = {"asset": {"version": "2.0", "generator": "gbgi make_test_scenes.py"},
         "scene": 0, "scenes": [{"nodes": scene_nodes if scene_nodes is not None else [0]}],
         "nodes": nodes, "meshes": meshes, "accessors": buf.accessors,
         "bufferViews": buf.views, "buffers": [{"byteLength": len(buf.data)}]}
    d.update(top)
    return d


def data_uri(b):
    return "data:application/octet-stream;base64," + base64.b64encode(bytes(b)).decode()


def write_gltf(folder, name, d, buf, mode="datauri", bin_name=None, raw_json=None):
    """mode: 'datauri', 'external' (writes bin_name or name.bin) or 'glb'."""
    path = os.path.join(folder, name)
    if mode == "glb":
        js = (raw_json or json.dumps(d, separators=(",", ":"))).encode()
        js += b" " * (-len(js) % 4)
        binb = bytes(buf.data) + b"\0" * (-len(buf.data) % 4)
        body = struct.pack("<II", len(js), 0x4E4F534A) + js
        if binb:
            body += struct.pack("<II", len(binb), 0x004E4942) + binb
        with open(path, "wb") as f:
            f.write(b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body)
        return
    if buf is not None and d.get("buffers"):
        if mode == "external":
            bn = bin_name or os.path.splitext(name)[0] + ".bin"
            d["buffers"][0]["uri"] = bn
            with open(os.path.join(folder, bn), "wb") as f:
                f.write(bytes(buf.data))
        elif "uri" not in d["buffers"][0]:
            d["buffers"][0]["uri"] = data_uri(buf.data)
    with open(path, "w") as f:
        f.write(raw_json or json.dumps(d, indent=1))
        f.write("\n")


def png(width, height, rows, bit_depth=8):
    """RGBA PNG from rows of (r, g, b, a) tuples (8- or 16-bit values)."""
    if bit_depth == 16:
        raw = b"".join(b"\0" + b"".join(struct.pack(">H", c) for px in row for c in px)
                       for row in rows)
    else:
        raw = b"".join(b"\0" + bytes(c for px in row for c in px) for row in rows)
    return png_encode(width, height, raw, 6, bit_depth)


def png_uri(data):
    # Images are embedded: .gitignore ignores *.png, and tests/test_scene.c writes the external
    # image case itself.
    return "data:image/png;base64," + base64.b64encode(data).decode()


def quat_y(deg):
    a = math.radians(deg) / 2
    return [0.0, math.sin(a), 0.0, math.cos(a)]


def make_test():
    os.makedirs(TEST, exist_ok=True)
    # Index types and buffer kinds: u8 external .bin, u16 data URI, u32 GLB, none + flat normals.
    for name, ctype, mode in (("quad_u8.gltf", U8, "external"), ("quad_u16.gltf", U16, "datauri"),
                              ("quad_u32.glb", U32, "glb")):
        b = Buf()
        d = doc(b, [{"primitives": [quad_primitive(b, ctype, material=0)]}], [{"mesh": 0}],
                materials=[emissive()])
        write_gltf(TEST, name, d, b, mode)
    b = Buf()
    pts = [QUAD_P[i] for i in QUAD_I]  # non-indexed: six vertices, no NORMAL (flat normals)
    d = doc(b, [{"primitives": [quad_primitive(b, None, normals=False, pts=pts, material=0)]}],
            [{"mesh": 0}], materials=[emissive()])
    write_gltf(TEST, "quad_noindex.gltf", d, b)

    # Hierarchy: matrix parent (scale 2, translate x+10) > TRS child (translate y+1); a mirrored
    # instance (scale x -1) and a plain second instance of the same mesh.
    b = Buf()
    d = doc(b, [{"primitives": [quad_primitive(b, U16, material=0)]}],
            [{"matrix": [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 10, 0, 0, 1], "children": [1]},
             {"translation": [0, 1, 0], "mesh": 0},
             {"scale": [-1, 1, 1], "translation": [0, 0, -5], "mesh": 0},
             {"rotation": quat_y(90), "translation": [0, 0, 5], "mesh": 0}],
            scene_nodes=[0, 2, 3], materials=[emissive()])
    write_gltf(TEST, "hierarchy.gltf", d, b)

    # Shared vertices: two primitives over the same POSITION/NORMAL/TEXCOORD_0 accessors, each
    # with its own index list (one triangle of the quad each), in two nodes.
    b = Buf()
    prim = quad_primitive(b, U16, material=0, idx=QUAD_I[:3])
    second = dict(prim, indices=b.indices(QUAD_I[3:], U16))
    d = doc(b, [{"primitives": [prim, second]}],
            [{"mesh": 0}, {"translation": [0, 0, -3], "mesh": 0}], scene_nodes=[0, 1],
            materials=[emissive()])
    write_gltf(TEST, "shared_vertices.gltf", d, b)

    # Textures: one 2x2 image used as sRGB (baseColor, emissive) and linear (metallicRoughness,
    # normal) through two samplers.
    img = png(2, 2, [[(128, 64, 255, 255), (0, 255, 0, 255)],
                     [(255, 0, 0, 128), (10, 20, 30, 40)]])
    b = Buf()
    mat = {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                                    "metallicRoughnessTexture": {"index": 0},
                                    "baseColorFactor": [1, 1, 1, 1]},
           "emissiveTexture": {"index": 1}, "emissiveFactor": [1, 1, 1],
           "normalTexture": {"index": 1, "scale": 0.5}}
    d = doc(b, [{"primitives": [quad_primitive(b, U16, material=0)]}], [{"mesh": 0}],
            materials=[mat], images=[{"uri": png_uri(img)}],
            samplers=[{"wrapS": 33071, "wrapT": 33648, "magFilter": 9728},
                      {"magFilter": 9729}],
            textures=[{"source": 0, "sampler": 0}, {"source": 0, "sampler": 1}])
    write_gltf(TEST, "textured.gltf", d, b)
    # The same image embedded through a bufferView in a GLB.
    b = Buf()
    prim = quad_primitive(b, U16, material=0)
    while len(b.data) % 4:
        b.data.append(0)
    off = len(b.data)
    b.data += img
    b.views.append({"buffer": 0, "byteOffset": off, "byteLength": len(img)})
    d = doc(b, [{"primitives": [prim]}], [{"mesh": 0}],
            materials=[{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
                        "emissiveFactor": [1, 1, 1]}],
            images=[{"bufferView": len(b.views) - 1, "mimeType": "image/png"}],
            textures=[{"source": 0}])
    write_gltf(TEST, "textured.glb", d, b, "glb")

    # 16-bit PNG through the sRGB curve, and quantized attributes: normalized u16 and u8
    # TEXCOORD_0 (core glTF) and u16 POSITION (KHR_mesh_quantization).
    b = Buf()
    pos = b.add("H", [c for p in QUAD_P for c in p], U16, "VEC3", 4, 34962)
    uv16 = b.add("H", [0, 0, 65535, 0, 65535, 65535, 0, 32768], U16, "VEC2", 4, 34962,
                 normalized=True)
    uv8 = b.add("B", [0, 0, 255, 0, 255, 255, 0, 51], U8, "VEC2", 4, 34962, normalized=True)
    prims = [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv16}, "indices": b.indices(QUAD_I),
              "material": 0},
             {"attributes": {"POSITION": pos, "TEXCOORD_0": uv8}, "indices": b.indices(QUAD_I),
              "material": 0}]
    d = doc(b, [{"primitives": prims}], [{"mesh": 0}],
            materials=[{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
                        "emissiveFactor": [1, 1, 1]}],
            images=[{"uri": png_uri(png(1, 1, [[(32768, 65535, 0, 65535)]], 16))}], textures=[{"source": 0}],
            extensionsUsed=["KHR_mesh_quantization"], extensionsRequired=["KHR_mesh_quantization"])
    write_gltf(TEST, "quantized.gltf", d, b)

    # Cameras (node 2 first in the scene, node 1 second: filled in node order) and extras.
    b = Buf()
    d = doc(b, [{"primitives": [quad_primitive(b, U16, material=0)]}],
            [{"mesh": 0},
             {"camera": 0, "translation": [1, 2, 3], "rotation": quat_y(90)},
             {"camera": 1, "translation": [0, 0, 4]}],
            scene_nodes=[0, 2, 1], materials=[emissive()],
            cameras=[{"type": "perspective",
                      "perspective": {"yfov": 0.7, "aspectRatio": 1.5, "znear": 0.1}},
                     {"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.01}}])
    d["scenes"][0]["extras"] = {"width": 320, "height": 240, "max_depth": 7}
    write_gltf(TEST, "cameras.gltf", d, b)

    # KHR_lights_punctual: point, spot, directional; the quad is not emissive. lights.gltf gives
    # candela and lux (8, 2 W/sr and 3 W/m² times 683 lm/W); lights_radiometric.gltf the same
    # lights in W/sr and W/m², as its scenes[0].extras.light_units says.
    for name, unit, extras in (("lights.gltf", LUMENS_PER_WATT, None),
                               ("lights_radiometric.gltf", 1.0, {"light_units": "radiometric"})):
        b = Buf()
        d = doc(b, [{"primitives": [quad_primitive(b, U16)]}],
                [{"mesh": 0},
                 {"translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
                 {"translation": [0, 5, 0], "rotation": [-math.sqrt(0.5), 0, 0, math.sqrt(0.5)],
                  "extensions": {"KHR_lights_punctual": {"light": 1}}},
                 {"rotation": quat_y(90), "extensions": {"KHR_lights_punctual": {"light": 2}}}],
                scene_nodes=[0, 1, 2, 3], extensionsUsed=["KHR_lights_punctual"],
                extensions={"KHR_lights_punctual": {"lights": [
                    {"type": "point", "color": [1, 0.5, 0.25], "intensity": 8 * unit},
                    {"type": "spot", "intensity": 2 * unit,
                     "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}},
                    {"type": "directional", "color": [0.5, 0.5, 1], "intensity": 3 * unit}]}})
        if extras:
            d["scenes"][0]["extras"] = extras
        write_gltf(TEST, name, d, b)

    # Light units rendered (tests/test_cli.c): a Lambertian floor (albedo 0.5, specularFactor 0)
    # seen from above, lit by a point light 1 m over it of 1366 cd (point_cd.gltf) or 2 W/sr
    # (point_wsr.gltf: the same light in radiometric units, no extras), and by a directional
    # light of 1000 lux falling 60° from the vertical (sun_lux.gltf): the floor's radiance is
    # then 0.5/π · 1000/683 · cos 60° everywhere.
    lambert = {"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0,
                                        "roughnessFactor": 1},
               "extensions": {"KHR_materials_specular": {"specularFactor": 0}}}
    down = [-math.sqrt(0.5), 0, 0, math.sqrt(0.5)]  # -Z turned to -Y: looks down
    for name, size, light, node in (
            ("point_cd.gltf", 2, {"type": "point", "intensity": 2 * LUMENS_PER_WATT},
             {"translation": [0, 1, 0]}),
            ("point_wsr.gltf", 2, {"type": "point", "intensity": 2.0}, {"translation": [0, 1, 0]}),
            ("sun_lux.gltf", 200, {"type": "directional", "intensity": 1000.0},
             {"rotation": [-math.sin(math.radians(15)), 0, 0, math.cos(math.radians(15))]})):
        b = Buf()
        h = size / 2
        floor = [(-h, 0, h), (h, 0, h), (h, 0, -h), (-h, 0, -h)]  # counter-clockwise from +Y
        prim = {"attributes": {"POSITION": b.vec3(floor), "NORMAL": b.vec3([(0, 1, 0)] * 4)},
                "indices": b.indices(QUAD_I), "material": 0}
        node = dict(node, extensions={"KHR_lights_punctual": {"light": 0}})
        d = doc(b, [{"primitives": [prim]}],
                [{"mesh": 0}, node, {"camera": 0, "translation": [0, 1.5, 0], "rotation": down}],
                scene_nodes=[0, 1, 2], materials=[lambert],
                cameras=[{"type": "perspective", "perspective": {"yfov": 0.5, "aspectRatio": 1.0,
                                                                 "znear": 0.01}}],
                extensionsUsed=["KHR_lights_punctual", "KHR_materials_specular"],
                extensions={"KHR_lights_punctual": {"lights": [light]}})
        write_gltf(TEST, name, d, b)

    # Integers written as decimals and with exponents (valid glTF, §2.5), which tinygltf alone
    # would drop: the loader reads them as the quad of quad_u16.gltf, in a .gltf and a GLB.
    for name, mode, sep in (("integers_as_decimals.gltf", "datauri", ": "),
                            ("integers_as_decimals.glb", "glb", ":")):
        b = Buf()
        d = doc(b, [{"primitives": [quad_primitive(b, U16, material=0)]}], [{"mesh": 0}],
                materials=[emissive()])
        if mode == "datauri":
            d["buffers"][0]["uri"] = data_uri(b.data)
        js = json.dumps(d, separators=(",", sep))
        for old, new in (("mesh", "0.0"), ("indices", "3e0"), ("count", "0.06e2"),
                         ("nodes", "[-0]"), ("byteOffset", "1.28E+2")):
            key = '"%s"%s%s' % (old, sep, {"mesh": "0", "indices": "3", "count": "6",
                                           "nodes": "[0]", "byteOffset": "128"}[old])
            assert js.count(key) == 1, key
            js = js.replace(key, '"%s"%s%s' % (old, sep, new))
        write_gltf(TEST, name, d, b, mode, raw_json=js)

    # Material extensions, doubleSided, a default-material primitive and an unknown extension.
    b = Buf()
    mat = {"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1], "metallicFactor": 0.25,
                                    "roughnessFactor": 0.75},
           "emissiveFactor": [1, 0.5, 0.25], "doubleSided": True,
           "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4},
                          "KHR_materials_specular": {"specularFactor": 0.3,
                                                     "specularColorFactor": [0.9, 0.8, 0.7]},
                          "KHR_materials_transmission": {"transmissionFactor": 0.6},
                          "KHR_materials_ior": {"ior": 1.33},
                          "KHR_materials_volume": {"thicknessFactor": 1},
                          "EXT_unknown_thing": {}}}
    moved = [(x + 2, y, z) for x, y, z in QUAD_P]
    d = doc(b, [{"primitives": [quad_primitive(b, U16, material=0),
                                quad_primitive(b, U16, pts=moved)]}], [{"mesh": 0}],
            materials=[mat],
            extensionsUsed=["KHR_materials_emissive_strength", "KHR_materials_specular",
                            "KHR_materials_transmission", "KHR_materials_ior",
                            "KHR_materials_volume", "EXT_unknown_thing"])
    write_gltf(TEST, "materials.gltf", d, b)

    # Strip, fan and a points primitive (skipped with a warning).
    b = Buf()
    strip = quad_primitive(b, U16, material=0, idx=[0, 1, 3, 2])
    strip["mode"] = 5
    fan = quad_primitive(b, U16, material=0, idx=[0, 1, 2, 3])
    fan["mode"] = 6
    pts = quad_primitive(b, None, material=0)
    pts["mode"] = 0
    d = doc(b, [{"primitives": [strip, fan, pts]}], [{"mesh": 0}], materials=[emissive()])
    write_gltf(TEST, "strip_fan.gltf", d, b)

    # Geometry fixes: one zero-length normal, one degenerate triangle; no emitter at all.
    b = Buf()
    p = list(QUAD_P) + [(0, 0, 0)]
    attrs = {"POSITION": b.vec3(p), "NORMAL": b.vec3([(0, 0, 1), (0, 0, 0), (0, 0, 1),
                                                     (0, 0, 1), (0, 0, 1)])}
    prim = {"attributes": attrs, "indices": b.indices([0, 1, 2, 0, 2, 3, 0, 4, 1])}
    d = doc(b, [{"primitives": [prim]}], [{"mesh": 0}])
    write_gltf(TEST, "fixups.gltf", d, b)


def make_material_features():
    """Scenes of what real files use beyond the core material (issue 22 item 3): alphaMode,
    KHR_texture_transform, texCoord 1, COLOR_0 and KHR_materials_clearcoat. tests/test_materials.c
    loads them (and renders texture_transform.gltf)."""
    # alphaMode: OPAQUE with a transparent factor (ignored), MASK with a cutoff and a texture
    # whose texels carry alpha, BLEND, and MASK with the default cutoff.
    img = png(2, 2, [[(255, 255, 255, 64), (255, 255, 255, 191)],
                     [(255, 255, 255, 255), (255, 255, 255, 0)]])
    b = Buf()
    prims = [quad_primitive(b, U16, material=k, pts=[(x + 2 * k, y, z) for x, y, z in QUAD_P])
             for k in range(4)]
    mats = [{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.2]}},
            {"alphaMode": "MASK", "alphaCutoff": 0.6,
             "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.9],
                                      "baseColorTexture": {"index": 0}}},
            {"alphaMode": "BLEND", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 0.3]}},
            {"alphaMode": "MASK"}]
    for m in mats:
        m["emissiveFactor"] = [1, 1, 1]
    d = doc(b, [{"primitives": prims}], [{"mesh": 0}], materials=mats,
            images=[{"uri": png_uri(img)}], textures=[{"source": 0}])
    write_gltf(TEST, "alpha_modes.gltf", d, b)

    # KHR_texture_transform and TEXCOORD_1 on an emissive 2x2 texture (texel (x, y), row 0 at
    # the top: red, green / blue, yellow), repeat-wrapped and nearest, in four quads of a 2x2
    # grid seen by the camera, each with its own material:
    #   0 (top left): the extension's example (offset (0, 1), rotation pi/2, scale 1/2): only
    #     the lower-left texel (blue); rotated the other way it would show green;
    #   1 (top right): rotation pi/2 and offset (0, 1), scale 1: the whole image turned;
    #   2 (bottom left): texCoord 1 over a constant TEXCOORD_0 (which would show yellow);
    #   3 (bottom right): the transform's texCoord 1 overriding texCoord 0, offset (0.5, 0) and
    #     scale (0.5, 1): the right column only (green, yellow).
    img = png(2, 2, [[(255, 0, 0, 255), (0, 255, 0, 255)], [(0, 0, 255, 255), (255, 255, 0, 255)]])
    b = Buf()
    quads = [(-0.95, 0.05), (0.05, 0.05), (-0.95, -0.95), (0.05, -0.95)]
    prims = []
    for k, (x0, y0) in enumerate(quads):
        pts = [(x0 + 0.9 * x, y0 + 0.9 * y, 0.0) for x, y, _ in QUAD_P]
        attrs = {"POSITION": b.vec3(pts), "NORMAL": b.vec3(QUAD_N)}
        if k >= 2:
            attrs["TEXCOORD_0"] = b.vec2([(0.75, 0.75) if k == 2 else (0.25, 0.25)] * 4)
            attrs["TEXCOORD_1"] = b.vec2(QUAD_T)
        else:
            attrs["TEXCOORD_0"] = b.vec2(QUAD_T)
        prims.append({"attributes": attrs, "indices": b.indices(QUAD_I), "material": k})
    xforms = [({"offset": [0, 1], "rotation": math.pi / 2, "scale": [0.5, 0.5]}, 0),
              ({"offset": [0, 1], "rotation": math.pi / 2}, 0),
              (None, 1),
              ({"texCoord": 1, "offset": [0.5, 0], "scale": [0.5, 1]}, 0)]
    mats = []
    for xf, tc in xforms:
        ti = {"index": 0}
        if tc:
            ti["texCoord"] = tc
        if xf:
            ti["extensions"] = {"KHR_texture_transform": xf}
        mats.append({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1]},
                     "emissiveFactor": [1, 1, 1], "emissiveTexture": ti})
    d = doc(b, [{"primitives": prims}], [{"mesh": 0}, {"camera": 0, "translation": [0, 0, 2]}],
            scene_nodes=[0, 1], materials=mats, images=[{"uri": png_uri(img)}],
            samplers=[{"magFilter": 9728, "minFilter": 9728}],
            textures=[{"source": 0, "sampler": 0}],
            cameras=[{"type": "perspective", "perspective": {
                "yfov": 2.0 * math.atan(0.5), "aspectRatio": 1.0, "znear": 0.1}}],
            extensionsUsed=["KHR_texture_transform"], extensionsRequired=["KHR_texture_transform"])
    d["scenes"][0]["extras"] = {"width": 32, "height": 32, "max_depth": 1}
    write_gltf(TEST, "texture_transform.gltf", d, b)

    # COLOR_0 in the three encodings glTF allows (float VEC3, normalized u8 and u16 VEC4), one
    # quad each, and a fourth quad without vertex colours (opaque white).
    b = Buf()
    cols = [(1.0, 0.5, 0.25), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 1.0, 1.0)]
    c8 = [(255, 128, 0, 255), (0, 255, 0, 128), (0, 0, 255, 0), (255, 255, 255, 255)]
    c16 = [(65535, 32768, 0, 65535), (0, 65535, 0, 16384), (0, 0, 65535, 0), (65535, 65535, 65535, 65535)]
    colour_accessors = [b.vec3(cols),
                        b.add("B", [c for p in c8 for c in p], U8, "VEC4", 4, 34962, normalized=True),
                        b.add("H", [c for p in c16 for c in p], U16, "VEC4", 4, 34962, normalized=True),
                        None]
    prims = []
    for k, ca in enumerate(colour_accessors):
        prim = quad_primitive(b, U16, material=0, pts=[(x + 2 * k, y, z) for x, y, z in QUAD_P])
        if ca is not None:
            prim["attributes"]["COLOR_0"] = ca
        prims.append(prim)
    d = doc(b, [{"primitives": prims}], [{"mesh": 0}], materials=[emissive()])
    write_gltf(TEST, "vertex_colors.gltf", d, b)

    # KHR_materials_clearcoat with both textures (the roughness one through TEXCOORD_1 and a
    # transform) and a normal texture (not supported: one warning), required by the file.
    img = png(1, 1, [[(128, 64, 0, 255)]])
    b = Buf()
    prim = quad_primitive(b, U16, material=0)
    prim["attributes"]["TEXCOORD_1"] = b.vec2(QUAD_T)
    cc = {"clearcoatFactor": 0.8, "clearcoatRoughnessFactor": 0.25,
          "clearcoatTexture": {"index": 0},
          "clearcoatRoughnessTexture": {"index": 0, "texCoord": 1, "extensions": {
              "KHR_texture_transform": {"scale": [2, 2]}}},
          "clearcoatNormalTexture": {"index": 0}}
    d = doc(b, [{"primitives": [prim]}], [{"mesh": 0}],
            materials=[dict(emissive(), extensions={"KHR_materials_clearcoat": cc})],
            images=[{"uri": png_uri(img)}], textures=[{"source": 0}],
            extensionsUsed=["KHR_materials_clearcoat", "KHR_texture_transform"],
            extensionsRequired=["KHR_materials_clearcoat"])
    write_gltf(TEST, "clearcoat.gltf", d, b)


def bad_quad(**kw):
    b = Buf()
    d = doc(b, [{"primitives": [quad_primitive(b, U16, material=0)]}], [{"mesh": 0}],
            materials=[emissive()], **kw)
    return b, d


def make_bad():
    os.makedirs(BAD, exist_ok=True)
    expected = []

    def exp(name, status, substring):
        expected.append((name, status, substring))

    # Truncated external buffer.
    b, d = bad_quad()
    write_gltf(BAD, "truncated_buffer.gltf", d, b, "external")
    with open(os.path.join(BAD, "truncated_buffer.bin"), "r+b") as f:
        f.truncate(40)
    exp("truncated_buffer.gltf", "GLTF", "buffer 0 (\"truncated_buffer.bin\"): file has 40 bytes")

    b, d = bad_quad()
    d["buffers"][0]["uri"] = "missing.bin"
    write_gltf(BAD, "missing_buffer.gltf", d, b)
    exp("missing_buffer.gltf", "GLTF", "buffer 0 (\"missing.bin\"): cannot open")

    b, d = bad_quad()
    d["buffers"][0]["uri"] = "../test/quad_u8.bin"
    write_gltf(BAD, "escaping_uri.gltf", d, b)
    exp("escaping_uri.gltf", "GLTF", "escapes the scene's folder")

    b, d = bad_quad()
    d["buffers"][0]["uri"] = "%2E%2E/test/quad_u8.bin"  # percent-encoded "../"
    write_gltf(BAD, "escaping_uri_encoded.gltf", d, b)
    exp("escaping_uri_encoded.gltf", "GLTF", "escapes the scene's folder")

    b, d = bad_quad()
    d["buffers"][0]["uri"] = "/etc/passwd"
    write_gltf(BAD, "absolute_uri.gltf", d, b)
    exp("absolute_uri.gltf", "GLTF", "escapes the scene's folder")

    # Index out of range (7 >= 4 vertices).
    b = Buf()
    d = doc(b, [{"primitives": [quad_primitive(b, U16, idx=[0, 1, 7, 0, 2, 3], material=0)]}],
            [{"mesh": 0}], materials=[emissive()])
    write_gltf(BAD, "index_out_of_range.gltf", d, b)
    exp("index_out_of_range.gltf", "GLTF", "mesh 0 primitive 0: index 7 (element 2) >= 4 vertices")

    b = Buf()
    d = doc(b, [{"primitives": [quad_primitive(b, U16, idx=[0, 1, 2, 0], material=0)]}],
            [{"mesh": 0}], materials=[emissive()])
    write_gltf(BAD, "count_not_multiple_of_3.gltf", d, b)
    exp("count_not_multiple_of_3.gltf", "GLTF", "4 indices is not a multiple of 3")

    # NaN position and Inf normal (packed by hand: JSON cannot spell them).
    b = Buf()
    nan_pts = [(0, 0, 0), (float("nan"), 0, 0), (1, 1, 0), (0, 1, 0)]
    prim = {"attributes": {"POSITION": b.add("f", [c for p in nan_pts for c in p], FLOAT, "VEC3", 4)},
            "indices": b.indices(QUAD_I), "material": 0}
    d = doc(b, [{"primitives": [prim]}], [{"mesh": 0}], materials=[emissive()])
    write_gltf(BAD, "nan_position.gltf", d, b)
    exp("nan_position.gltf", "GLTF", "mesh 0 primitive 0: POSITION element 1 is not finite")

    b = Buf()
    prim = {"attributes": {"POSITION": b.vec3(QUAD_P),
                           "NORMAL": b.add("f", [0, 0, 1, 0, 0, float("inf"), 0, 0, 1, 0, 0, 1],
                                           FLOAT, "VEC3", 4)},
            "indices": b.indices(QUAD_I), "material": 0}
    d = doc(b, [{"primitives": [prim]}], [{"mesh": 0}], materials=[emissive()])
    write_gltf(BAD, "inf_normal.gltf", d, b)
    exp("inf_normal.gltf", "GLTF", "NORMAL element 1 is not finite")

    b = Buf()
    big = [(0, 0, 0), (1e8, 0, 0), (1, 1, 0), (0, 1, 0)]
    prim = {"attributes": {"POSITION": b.vec3(big)}, "indices": b.indices(QUAD_I), "material": 0}
    d = doc(b, [{"primitives": [prim]}], [{"mesh": 0}], materials=[emissive()])
    write_gltf(BAD, "huge_coordinate.gltf", d, b)
    exp("huge_coordinate.gltf", "GLTF", "vertex 1: world coordinate 1e+08 is beyond 1e+07")

    b, d = bad_quad(extensionsUsed=["KHR_draco_mesh_compression"],
                    extensionsRequired=["KHR_draco_mesh_compression"])
    write_gltf(BAD, "unsupported_required_ext.gltf", d, b)
    exp("unsupported_required_ext.gltf", "GLTF",
        "required extension KHR_draco_mesh_compression is not supported")

    # Very deep JSON nesting inside extras (tinygltf's JSON library would recurse on it).
    b, d = bad_quad()
    write_gltf(BAD, "deep_nesting.gltf", d, b)
    with open(os.path.join(BAD, "deep_nesting.gltf")) as f:
        text = f.read()
    deep = "[" * 20000 + "]" * 20000
    text = text.replace('"asset": {', '"extras": ' + deep + ', "asset": {', 1)
    with open(os.path.join(BAD, "deep_nesting.gltf"), "w") as f:
        f.write(text)
    exp("deep_nesting.gltf", "GLTF", "JSON nesting deeper than 64 levels")

    # GLB chunk bounds: BIN chunk claims more bytes than the file has; total length too big.
    b, d = bad_quad()
    write_gltf(BAD, "bad_glb_chunk.glb", d, b, "glb")
    with open(os.path.join(BAD, "bad_glb_chunk.glb"), "r+b") as f:
        raw = bytearray(f.read())
        c0 = struct.unpack_from("<I", raw, 12)[0]
        struct.pack_into("<I", raw, 20 + c0, struct.unpack_from("<I", raw, 20 + c0)[0] + 8)
        f.seek(0)
        f.write(raw)
    exp("bad_glb_chunk.glb", "GLTF", "GLB chunk 1 length")
    with open(os.path.join(BAD, "bad_glb_length.glb"), "wb") as f:
        f.write(b"glTF" + struct.pack("<III", 2, 4096, 8) + b"JSON" + b"{}      ")
    exp("bad_glb_length.glb", "GLTF", "GLB length 4096 exceeds the file size")
    with open(os.path.join(BAD, "bad_glb_header.glb"), "wb") as f:
        f.write(b"glTF\2\0\0\0")
    exp("bad_glb_header.glb", "GLTF", "GLB header truncated")

    # Cameras and lights.
    b, d = bad_quad(cameras=[{"type": "perspective", "perspective": {"yfov": 0, "znear": 0.1}}])
    d["nodes"].append({"camera": 0})
    d["scenes"][0]["nodes"].append(1)
    write_gltf(BAD, "zero_fov.gltf", d, b)
    exp("zero_fov.gltf", "GLTF", "camera 0 (node 1): yfov 0 must be in (0, pi)")
    b, d = bad_quad(cameras=[{"type": "perspective", "perspective": {"yfov": -1, "znear": 0.1}}])
    d["nodes"].append({"camera": 0})
    d["scenes"][0]["nodes"].append(1)
    write_gltf(BAD, "negative_fov.gltf", d, b)
    exp("negative_fov.gltf", "GLTF", "yfov -1 must be in (0, pi)")
    b, d = bad_quad(cameras=[{"type": "orthographic", "orthographic":
                              {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}])
    d["nodes"].append({"camera": 0})
    d["scenes"][0]["nodes"].append(1)
    write_gltf(BAD, "orthographic.gltf", d, b)
    exp("orthographic.gltf", "GLTF", "orthographic cameras are unsupported")
    b, d = bad_quad(extensionsUsed=["KHR_lights_punctual"],
                    extensions={"KHR_lights_punctual": {"lights": [
                        {"type": "point", "intensity": -1}]}})
    d["nodes"].append({"extensions": {"KHR_lights_punctual": {"light": 0}}})
    d["scenes"][0]["nodes"].append(1)
    write_gltf(BAD, "negative_light.gltf", d, b)
    exp("negative_light.gltf", "GLTF", "light 0 (node 1): intensity -1 is negative")

    # Empty scenes.
    with open(os.path.join(BAD, "empty_scene.gltf"), "w") as f:
        json.dump({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{}]}, f)
    exp("empty_scene.gltf", "GLTF", "empty scene")
    b = Buf()
    same = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)]
    d = doc(b, [{"primitives": [quad_primitive(b, U16, pts=same, material=0)]}], [{"mesh": 0}],
            materials=[emissive()])
    write_gltf(BAD, "degenerate_only.gltf", d, b)
    exp("degenerate_only.gltf", "GLTF", "empty scene")

    # Accessor and bufferView bounds, strides, component types.
    b, d = bad_quad()
    d["accessors"][0]["count"] = 5
    write_gltf(BAD, "accessor_past_view.gltf", d, b)
    exp("accessor_past_view.gltf", "GLTF", "past the end of bufferView 0")
    b, d = bad_quad()
    d["accessors"][0]["byteOffset"] = 2**64 - 6  # wraps around when added to the element size
    write_gltf(BAD, "accessor_offset_overflow.gltf", d, b)
    exp("accessor_offset_overflow.gltf", "GLTF", "POSITION accessor 0: 4 elements from byte")
    b, d = bad_quad()
    d["bufferViews"][0]["byteLength"] = 4096
    write_gltf(BAD, "view_past_buffer.gltf", d, b)
    exp("view_past_buffer.gltf", "GLTF", "bufferView 0: bytes 0..4096 lie past the end of buffer 0")
    b, d = bad_quad()
    d["bufferViews"][0]["byteStride"] = 8
    write_gltf(BAD, "bad_stride.gltf", d, b)
    exp("bad_stride.gltf", "GLTF", "bad byteStride 8")
    b, d = bad_quad()
    d["accessors"][0]["componentType"] = U32
    write_gltf(BAD, "wrong_component_type.gltf", d, b)
    exp("wrong_component_type.gltf", "GLTF", "POSITION accessor 0: component type UNSIGNED_INT")
    b, d = bad_quad()
    d["accessors"][0]["type"] = "VEC2"
    write_gltf(BAD, "wrong_type.gltf", d, b)
    exp("wrong_type.gltf", "GLTF", "POSITION accessor 0 has type VEC2, expected VEC3")
    b, d = bad_quad()
    d["meshes"][0]["primitives"][0]["material"] = 3
    write_gltf(BAD, "bad_material_index.gltf", d, b)
    exp("bad_material_index.gltf", "GLTF", "material 3 does not exist")
    b, d = bad_quad()
    d["nodes"] = [{"mesh": 0, "children": [1]}, {"children": [0]}]
    write_gltf(BAD, "node_cycle.gltf", d, b)
    exp("node_cycle.gltf", "GLTF", "cycle in the node hierarchy")

    # Images: missing file, zero-size PNG, bufferView past its buffer (tinygltf reads it unchecked).
    def tex_quad(image):
        b, d = bad_quad(images=[image], textures=[{"source": 0}])
        d["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
        return b, d
    b, d = tex_quad({"uri": "missing.png"})
    write_gltf(BAD, "missing_image.gltf", d, b)
    exp("missing_image.gltf", "GLTF", "image 0 (\"missing.png\"): cannot open")
    b, d = tex_quad({"uri": png_uri(png(0, 0, []))})
    write_gltf(BAD, "zero_size_image.gltf", d, b)
    exp("zero_size_image.gltf", "GLTF", "image 0: cannot decode")
    b, d = tex_quad({"bufferView": 0, "mimeType": "image/png"})
    d["bufferViews"][0]["byteLength"] = 100000
    d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 0
    write_gltf(BAD, "image_view_past_buffer.gltf", d, b)
    exp("image_view_past_buffer.gltf", "GLTF", "image 0: bufferView 0 (bytes 0..100000) lies past")
    b, d = tex_quad({"uri": "../test/quad_u8.bin"})
    write_gltf(BAD, "escaping_image_uri.gltf", d, b)
    exp("escaping_image_uri.gltf", "GLTF", "image 0 (\"../test/quad_u8.bin\"): URI escapes")

    # A node DAG: 40 levels of two children each would be 2^40 instances of the mesh.
    b, d = bad_quad()
    d["nodes"] = [{"children": [i + 1, i + 1]} for i in range(40)] + [{"mesh": 0}]
    write_gltf(BAD, "instance_bomb.gltf", d, b)
    exp("instance_bomb.gltf", "GLTF", "node instances")

    with open(os.path.join(BAD, "not_json.gltf"), "w") as f:
        f.write("this is not json at all\n")
    exp("not_json.gltf", "GLTF", "not_json.gltf: invalid glTF")
    exp("does_not_exist.gltf", "IO", "cannot open")

    make_bad_spec(exp)

    with open(os.path.join(BAD, "EXPECTED.txt"), "w") as f:
        f.write("# file<TAB>status<TAB>message substring: what gb_scene_load must report.\n")
        f.write("# Generated by tools/make_test_scenes.py; fuzzer finds are listed there by hand.\n")
        for name, status, sub in expected + FUZZER_FINDS:
            f.write(f"{name}\t{status}\t{sub}\n")


def make_bad_spec(exp):
    """Files that break a "must" of the glTF 2.0 spec which tinygltf does not check, or reads
    wrongly: integers that wrap around or are dropped, versions, the node tree, matrices,
    alignment, GLB padding and length, cameras, scenes, indices, light units."""
    def quad(name, change, status, substring, **kw):
        b, d = bad_quad(**kw)
        change(d)
        write_gltf(BAD, name, d, b)
        exp(name, status, substring)

    def setter(path, value):
        def change(d):
            obj = d
            for k in path[:-1]:
                obj = obj[k]
            obj[path[-1]] = value
        return change

    # Integers tinygltf stores in an int (wrapping above 2^31) or skips (negative, fractional,
    # beyond 2^64, not a number): an index past 2^32 would read as index 0 or 1.
    quad("mesh_index_wraps.gltf", setter(["nodes", 0, "mesh"], 2**32), "GLTF",
         "node 0: mesh 4294967296 is too large (at most 2147483647)")
    quad("buffer_index_wraps.gltf", setter(["bufferViews", 0, "buffer"], 2**32 + 1), "GLTF",
         "bufferView 0: buffer 4294967297 is too large (at most 2147483647)")
    quad("child_index_wraps.gltf", setter(["nodes", 0, "children"], [2**32 + 1]), "GLTF",
         "node 0: children[0] 4294967297 is too large")
    quad("attribute_index_wraps.gltf",
         setter(["meshes", 0, "primitives", 0, "attributes", "NORMAL"], 2**32 + 1), "GLTF",
         "mesh 0: primitives[0].attributes.NORMAL 4294967297 is too large")
    quad("component_type_wraps.gltf", setter(["accessors", 0, "componentType"], 2**32 + 5126),
         "GLTF", "accessor 0: componentType 4294972422 is too large")
    quad("byte_offset_wraps.gltf", setter(["accessors", 0, "byteOffset"], 2**64), "GLTF",
         "accessor 0: byteOffset 18446744073709551616 is too large (at most 18446744073709551615)")
    quad("negative_byte_offset.gltf", setter(["bufferViews", 1, "byteOffset"], -48), "GLTF",
         "bufferView 1: byteOffset -48 is negative")
    quad("fractional_index.gltf", setter(["meshes", 0, "primitives", 0, "material"], 0.5), "GLTF",
         "mesh 0: primitives[0].material 0.5 is not an integer")
    quad("string_index.gltf", setter(["nodes", 0, "mesh"], "0"), "GLTF",
         "node 0: mesh is a string, not a number")
    b, d = bad_quad(extensionsUsed=["KHR_lights_punctual"],
                    extensions={"KHR_lights_punctual": {"lights": [{"type": "point"}]}})
    d["nodes"].append({"extensions": {"KHR_lights_punctual": {"light": 2**32}}})
    d["scenes"][0]["nodes"].append(1)
    write_gltf(BAD, "light_index_wraps.gltf", d, b)
    exp("light_index_wraps.gltf", "GLTF",
        "node 1: extensions.KHR_lights_punctual.light 4294967296 is too large")

    # asset.version and minVersion (§3.2).
    quad("version_3.gltf", setter(["asset", "version"], "3.0"), "GLTF",
         "asset.version 3.0 is not supported (gbgi reads glTF 2.x)")
    quad("min_version_2_1.gltf", setter(["asset"], {"version": "2.1", "minVersion": "2.1"}), "GLTF",
         "asset.minVersion 2.1 is not supported (gbgi reads glTF 2.0)")
    quad("min_version_above_version.gltf", setter(["asset"], {"version": "2.0", "minVersion": "2.1"}),
         "GLTF", "asset.minVersion 2.1 is greater than asset.version 2.0")
    quad("bad_version_string.gltf", setter(["asset", "version"], "2.00"), "GLTF",
         "asset.version \"2.00\" is not a glTF version")
    quad("version_not_string.gltf", setter(["asset", "version"], 2.0), "GLTF",
         "asset.version is not a string")

    # The node hierarchy must be disjoint strict trees (§3.5.1).
    def two_parents(d):
        d["nodes"] = [{"children": [2]}, {"children": [2]}, {"mesh": 0}]
        d["scenes"][0]["nodes"] = [0, 1]
    quad("two_parents.gltf", two_parents, "GLTF",
         "node 2 has two parents (nodes 0 and 1): the node hierarchy must be a tree")
    def root_is_child(d):
        d["nodes"] = [{"mesh": 0, "children": [1]}, {"mesh": 0}]
        d["scenes"][0]["nodes"] = [0, 1]
    quad("root_is_child.gltf", root_is_child, "GLTF",
         "scene 0: node 1 is not a root node (it is a child of node 0)")
    def unreachable_cycle(d):
        d["nodes"] = [{"mesh": 0}, {"children": [2]}, {"children": [1]}]
    quad("unreachable_cycle.gltf", unreachable_cycle, "GLTF", "cycle in the node hierarchy")

    # Matrices (§3.5.3): the last row of a node matrix is 0 0 0 1.
    quad("projective_matrix.gltf",
         setter(["nodes", 0, "matrix"], [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.5, 0, 0, 0, 1]), "GLTF",
         "node 0: matrix is not affine: its last row is 0 0 0.5 1, glTF requires 0 0 0 1")

    # Alignment (§3.6.2.4): accessor.byteOffset is a multiple of the component size.
    def misaligned(d):
        d["accessors"][0]["byteOffset"] = 2
        d["accessors"][0]["count"] = 3
    quad("misaligned_accessor_offset.gltf", misaligned, "GLTF",
         "POSITION accessor 0: byteOffset 2 is not a multiple of the component size 4")

    # Indices must not hold the primitive restart value (§3.7.2.1).
    b = Buf()
    d = doc(b, [{"primitives": [quad_primitive(b, U8, idx=[0, 1, 255, 0, 2, 3], material=0)]}],
            [{"mesh": 0}], materials=[emissive()])
    write_gltf(BAD, "primitive_restart_index.gltf", d, b)
    exp("primitive_restart_index.gltf", "GLTF",
        "index 255 (element 2) is the primitive restart value of UNSIGNED_BYTE")

    # Cameras: aspectRatio has an exclusive minimum of 0.
    b, d = bad_quad(cameras=[{"type": "perspective",
                              "perspective": {"yfov": 0.7, "aspectRatio": 0, "znear": 0.1}}])
    d["nodes"].append({"camera": 0})
    d["scenes"][0]["nodes"].append(1)
    write_gltf(BAD, "zero_aspect_ratio.gltf", d, b)
    exp("zero_aspect_ratio.gltf", "GLTF", "camera 0: perspective.aspectRatio 0 must be positive")

    # Scenes: none at all, and scene out of range.
    def no_scenes(d):
        del d["scenes"]
        del d["scene"]
    quad("no_scenes.gltf", no_scenes, "GLTF", "the file has no scenes: nothing to render")
    quad("scene_out_of_range.gltf", setter(["scene"], 1), "GLTF", "scene 1 does not exist (1 scenes)")

    # Extensions: every required one must also be used (§3.12).
    quad("required_not_used.gltf", setter(["extensionsRequired"], ["KHR_materials_ior"]), "GLTF",
         "extension KHR_materials_ior is in extensionsRequired but not in extensionsUsed")

    # GLB: the header's length is the file's.
    b, d = bad_quad()
    write_gltf(BAD, "glb_trailing_bytes.glb", d, b, "glb")
    with open(os.path.join(BAD, "glb_trailing_bytes.glb"), "ab") as f:
        f.write(b"\0\0\0\0")
    exp("glb_trailing_bytes.glb", "GLTF", "is less than the file size")

    # Light units: extras.light_units names one of the two.
    quad("bad_light_units.gltf", setter(["scenes", 0, "extras"], {"light_units": "watts"}), "GLTF",
         "scene 0: extras.light_units must be \"photometric\" or \"radiometric\"")


def make_lenient():
    """Files that break a "must" of the spec which three.js and Blender's importer both read
    anyway: the loader reads them too, with the warning listed in scenes/test/WARNINGS.txt."""
    warnings = []

    def quad(name, change, substring, mode="datauri", **kw):
        b, d = bad_quad(**kw)
        change(d)
        write_gltf(TEST, name, d, b, mode)
        warnings.append((name, substring))

    def matrix_trs(d):
        d["nodes"][0]["matrix"] = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 2, 0, 0, 1]
        d["nodes"][0]["translation"] = [5, 0, 0]
    quad("matrix_and_trs.gltf", matrix_trs,
         "node 0: has both matrix and translation/rotation/scale (glTF 2.0 allows one or the "
         "other); the matrix is used")
    quad("matrix_shear.gltf",
         lambda d: d["nodes"][0].update(matrix=[1, 0, 0, 0, 0.5, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]),
         "node 0: matrix has shear")
    # bufferView 2 (TEXCOORD_0) moved by 2 bytes: accessor.byteOffset + bufferView.byteOffset is
    # no longer a multiple of 4 (the data moves with it).
    def view_unaligned(d):
        v = d["bufferViews"]
        v[2]["byteOffset"] += 2
        v[3]["byteOffset"] += 4
        d["buffers"][0]["byteLength"] += 4
    b, d = bad_quad()
    view_unaligned(d)
    data = bytes(b.data)
    data = data[:96] + b"\0\0" + data[96:128] + b"\0\0" + data[128:]
    d["buffers"][0]["uri"] = data_uri(data)
    write_gltf(TEST, "view_offset_unaligned.gltf", d, b)
    warnings.append(("view_offset_unaligned.gltf",
                     "TEXCOORD_0 accessor 2: bufferView 2 byteOffset 98 + accessor byteOffset 0 "
                     "is not a multiple of the component size 4"))
    # A normalized u16 TEXCOORD_0 two bytes into its bufferView: aligned to its component size,
    # not to the 4 bytes glTF asks of vertex attributes.
    b = Buf()
    pos = b.vec3(QUAD_P)
    uv = b.add("H", [0, 0, 0, 65535, 0, 65535, 65535, 0, 65535], U16, "VEC2", 4, 34962,
               normalized=True)
    b.accessors[uv]["byteOffset"] = 2
    prim = {"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": b.indices(QUAD_I),
            "material": 0}
    d = doc(b, [{"primitives": [prim]}], [{"mesh": 0}], materials=[emissive()])
    write_gltf(TEST, "attribute_unaligned.gltf", d, b)
    warnings.append(("attribute_unaligned.gltf",
                     "TEXCOORD_0 accessor 1: byteOffset 2 or byteStride 0 of bufferView 1 is not "
                     "a multiple of 4"))
    # A GLB whose JSON chunk is not padded to 4 bytes (the BIN chunk follows at once).
    b, d = bad_quad()
    js = json.dumps(d, separators=(",", ":"))
    js += " " * ((3 - len(js)) % 4)  # one byte short of a multiple of 4
    binb = bytes(b.data) + b"\0" * (-len(b.data) % 4)
    body = struct.pack("<II", len(js), 0x4E4F534A) + js.encode()
    body += struct.pack("<II", len(binb), 0x004E4942) + binb
    with open(os.path.join(TEST, "glb_unpadded_json.glb"), "wb") as f:
        f.write(b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body)
    warnings.append(("glb_unpadded_json.glb", "GLB chunk 0 (JSON) length %d is not a multiple of 4"
                     % len(js)))
    quad("version_2_1.gltf", lambda d: d["asset"].update(version="2.1"),
         "asset.version 2.1 is read as glTF 2.0")
    def zero_column(d):
        d["nodes"].append({"mesh": 0, "matrix": [0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]})
        d["scenes"][0]["nodes"].append(1)
    quad("matrix_zero_column.gltf", zero_column,
         "node 1: matrix column 0 is zero (glTF 2.0 gives zero scale with scale, not matrix)")
    quad("rotation_not_unit.gltf", lambda d: d["nodes"][0].update(rotation=[0, 0, 0, 2]),
         "node 0: rotation quaternion has length 2, not 1; normalised")

    with open(os.path.join(TEST, "WARNINGS.txt"), "w") as f:
        f.write("# file<TAB>warning substring: files that break a \"must\" of glTF 2.0 which three.js\n")
        f.write("# and Blender read anyway; gb_scene_load reads them too, with this warning.\n")
        f.write("# Generated by tools/make_test_scenes.py.\n")
        for name, sub in warnings:
            f.write(f"{name}\t{sub}\n")


def make_cornell():
    """scenes/cornell/cornell.gltf: the built-in Cornell box as glTF, for other renderers.

    The quads are read from host/scene/cornell.c (one source of truth for the measured data), in
    millimetres there, written in metres here. Materials as in cornell.c: pure Lambert
    (KHR_materials_specular specularFactor 0), light radiance (17, 12, 4) as emissiveFactor
    (1, 12/17, 4/17) times KHR_materials_emissive_strength 17."""
    import re
    src = open(os.path.join(ROOT, "host", "scene", "cornell.c")).read()
    quads = []
    for m in re.finditer(r"\{MAT_(\w+), \{((?:\{[^}]*\}, ?){3}\{[^}]*\})\}\}", src):
        pts = [tuple(float(v.rstrip("f")) * 0.001 for v in p.split(","))
               for p in re.findall(r"\{([^}]*)\}", m.group(2))]
        quads.append((m.group(1), pts))
    assert len(quads) == 16, len(quads)
    colours = {"WHITE": [0.725, 0.71, 0.68], "RED": [0.63, 0.065, 0.05],
               "GREEN": [0.14, 0.45, 0.091], "LIGHT": [0.78, 0.78, 0.78]}
    names = list(colours)
    mats = []
    for name in names:
        mt = {"name": name.lower(),
              "pbrMetallicRoughness": {"baseColorFactor": colours[name] + [1.0],
                                       "metallicFactor": 0.0, "roughnessFactor": 1.0},
              "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}}
        if name == "LIGHT":
            mt["emissiveFactor"] = [1.0, 12.0 / 17.0, 4.0 / 17.0]
            mt["extensions"]["KHR_materials_emissive_strength"] = {"emissiveStrength": 17.0}
        mats.append(mt)
    b = Buf()
    prims = []
    for mi, name in enumerate(names):
        pts, nrm, idx = [], [], []
        for qname, q in quads:
            if qname != name:
                continue
            e1 = [q[1][k] - q[0][k] for k in range(3)]
            e2 = [q[2][k] - q[0][k] for k in range(3)]
            n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                 e1[0] * e2[1] - e1[1] * e2[0]]
            ln = math.sqrt(sum(c * c for c in n))
            base = len(pts)
            pts += q
            nrm += [tuple(c / ln for c in n)] * 4
            idx += [base, base + 1, base + 2, base, base + 2, base + 3]
        prims.append({"attributes": {"POSITION": b.vec3(pts), "NORMAL": b.vec3(nrm)},
                      "indices": b.indices(idx, U16), "material": mi})
    d = doc(b, [{"name": "cornell_box", "primitives": prims}],
            [{"name": "box", "mesh": 0},
             {"name": "camera", "camera": 0, "translation": [0.278, 0.273, -0.8],
              "rotation": [0.0, 1.0, 0.0, 0.0]}],
            scene_nodes=[0, 1], materials=mats,
            cameras=[{"type": "perspective", "perspective": {
                "yfov": 2.0 * math.atan(12.5 / 35.0), "aspectRatio": 1.0, "znear": 0.01}}],
            extensionsUsed=["KHR_materials_specular", "KHR_materials_emissive_strength"])
    d["asset"]["copyright"] = ("Geometry: Cornell Box Data, Cornell University Program of "
                               "Computer Graphics (www.graphics.cornell.edu/online/box/data.html)")
    d["scenes"][0]["extras"] = {"width": 256, "height": 256}
    folder = os.path.join(ROOT, "scenes", "cornell")
    os.makedirs(folder, exist_ok=True)
    write_gltf(folder, "cornell.gltf", d, b)


if __name__ == "__main__":
    make_test()
    make_material_features()
    make_bad()
    make_lenient()
    make_cornell()
