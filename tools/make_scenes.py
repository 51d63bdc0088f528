#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Writes the convergence-benchmark suite (scenes/suite/*.gltf, *.glb).

Run from anywhere: python3 tools/make_scenes.py [--out DIR]. Standard library only; every scene,
texture and mesh is generated here (MIT, see scenes/suite/README.md). Conventions: DESIGN.md §2
(linear RGB, emission = emissiveFactor × emissiveStrength from the CCW front face, camera looks
down its node's −Z; KHR_lights_punctual intensities in the spec's candela and lux, written as
candela(W/sr) and lux(W/m²) so that the radiometric figure the scene was designed with stays in
sight). Each scene carries scenes[0].extras {width, height} = 256² (override with gbgi render
--width/--height). Units are metres; rooms are about 1 m across.
"""
import argparse
import base64
import json
import math
import os
import struct

from gltf_buffer import FLOAT, U16, U32, GltfBuffer, png_encode

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODE_STRIP = 5
LUMENS_PER_WATT = 683.0  # KHR_lights_punctual's photometric units to radiometric (DESIGN §2)


def candela(w_per_sr):
    """Point/spot intensity in candela for a radiant intensity in W/sr."""
    return w_per_sr * LUMENS_PER_WATT


def lux(w_per_m2):
    """Directional intensity in lux for an irradiance in W/m²."""
    return w_per_m2 * LUMENS_PER_WATT


# ---------------------------------------------------------------- small vector helpers
def add(a, b): return (a[0] + b[0], a[1] + b[1], a[2] + b[2])
def sub(a, b): return (a[0] - b[0], a[1] - b[1], a[2] - b[2])
def mul(a, s): return (a[0] * s, a[1] * s, a[2] * s)
def dot(a, b): return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
def cross(a, b): return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a):
    length = math.sqrt(dot(a, a))
    return (a[0] / length, a[1] / length, a[2] / length)


def look_at_quat(eye, target, up=(0.0, 1.0, 0.0)):
    """Rotation (x, y, z, w) whose −Z axis points from eye to target and whose +Y is near up."""
    f = norm(sub(target, eye))
    z = mul(f, -1.0)
    x = norm(cross(up, z))
    y = cross(z, x)
    m00, m01, m02 = x[0], y[0], z[0]
    m10, m11, m12 = x[1], y[1], z[1]
    m20, m21, m22 = x[2], y[2], z[2]
    tr = m00 + m11 + m22
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = ((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s)
    elif m00 > m11 and m00 > m22:
        s = math.sqrt(1.0 + m00 - m11 - m22) * 2
        q = (0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s)
    elif m11 > m22:
        s = math.sqrt(1.0 + m11 - m00 - m22) * 2
        q = ((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s)
    else:
        s = math.sqrt(1.0 + m22 - m00 - m11) * 2
        q = ((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s)
    return [float(c) for c in q]


# ---------------------------------------------------------------- PNG (zlib + struct)
def png_bytes(width, height, pixel):
    """8-bit RGB PNG; pixel(x, y) -> (r, g, b) in 0..255, row 0 on top."""
    raw = bytearray()
    for y in range(height):
        raw.append(0)
        for x in range(width):
            raw += bytes(pixel(x, y))
    return png_encode(width, height, bytes(raw), 2, 8, 9)


# ---------------------------------------------------------------- scene builder
class Scene(GltfBuffer):
    """Triangles grouped by material; one mesh, one primitive per material (plus raw primitives)."""

    def __init__(self, name, description):
        self.name = name
        self.description = description
        self.materials = []
        self.mat_index = {}
        self.tris = {}          # material -> (positions, normals, uvs, indices)
        self.extra_prims = []   # (attributes, indices accessor, mode, material) for raw meshes
        GltfBuffer.__init__(self)
        self.images = []
        self.textures = []
        self.lights = []
        self.light_nodes = []
        self.extensions = set()
        self.camera = None
        self.extras = {"width": 256, "height": 256}

    # -- buffers (GltfBuffer)
    def index(self, idx, big):
        return self.indices(idx, U32 if big else U16)

    # -- materials
    def material(self, name, m):
        if name not in self.mat_index:
            m = dict(m)
            m["name"] = name
            for ext in m.get("extensions", {}):
                self.extensions.add(ext)
            self.mat_index[name] = len(self.materials)
            self.materials.append(m)
        return self.mat_index[name]

    def texture_png(self, png):
        self.images.append({"uri": "data:image/png;base64," + base64.b64encode(png).decode(),
                            "mimeType": "image/png"})
        self.textures.append({"source": len(self.images) - 1, "sampler": 0})
        return len(self.textures) - 1

    # -- geometry
    def _group(self, mat):
        return self.tris.setdefault(mat, ([], [], [], []))

    def quad(self, mat, o, a, b, n=None, uv_scale=(1.0, 1.0)):
        """Quad o, o+a, o+a+b, o+b; front face toward n (default a×b)."""
        nn = norm(cross(a, b))
        if n is not None and dot(nn, n) < 0:
            a, b = b, a
            o = o
            nn = mul(nn, -1.0)
        P, N, T, I = self._group(mat)
        base = len(P)
        P += [o, add(o, a), add(add(o, a), b), add(o, b)]
        N += [nn] * 4
        T += [(0, 0), (uv_scale[0], 0), (uv_scale[0], uv_scale[1]), (0, uv_scale[1])]
        I += [base, base + 1, base + 2, base, base + 2, base + 3]

    def room(self, mats, lo, hi, skip=()):
        """Inward-facing walls of the box lo..hi. mats: dict face -> material
        (faces: floor, ceiling, left (−x), right (+x), back (−z), front (+z))."""
        x0, y0, z0 = lo
        x1, y1, z1 = hi
        W, H, D = x1 - x0, y1 - y0, z1 - z0
        faces = {
            "floor": ((x0, y0, z0), (W, 0, 0), (0, 0, D), (0, 1, 0)),
            "ceiling": ((x0, y1, z0), (W, 0, 0), (0, 0, D), (0, -1, 0)),
            "left": ((x0, y0, z0), (0, H, 0), (0, 0, D), (1, 0, 0)),
            "right": ((x1, y0, z0), (0, H, 0), (0, 0, D), (-1, 0, 0)),
            "back": ((x0, y0, z0), (W, 0, 0), (0, H, 0), (0, 0, 1)),
            "front": ((x0, y0, z1), (W, 0, 0), (0, H, 0), (0, 0, -1)),
        }
        for f, (o, a, b, n) in faces.items():
            if f in skip or f not in mats:
                continue
            self.quad(mats[f], o, a, b, n)

    def box(self, mat, center, size, rot_y=0.0):
        """Closed cuboid with outward faces, rotated rot_y degrees about +Y."""
        c, s = math.cos(math.radians(rot_y)), math.sin(math.radians(rot_y))

        def R(v):
            return (c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2])
        hx, hy, hz = size[0] / 2, size[1] / 2, size[2] / 2
        for axis in range(3):
            for sign in (-1, 1):
                n = [0.0, 0.0, 0.0]
                n[axis] = float(sign)
                u = [0.0, 0.0, 0.0]
                v = [0.0, 0.0, 0.0]
                ua, va = (axis + 1) % 3, (axis + 2) % 3
                h = (hx, hy, hz)
                u[ua] = 2 * h[ua]
                v[va] = 2 * h[va]
                o = [0.0, 0.0, 0.0]
                o[axis] = sign * h[axis]
                o[ua] = -h[ua]
                o[va] = -h[va]
                self.quad(mat, add(center, R(o)), R(u), R(v), R(n))

    def sphere(self, mat, center, radius, nu=48, nv=24):
        P, N, T, I = self._group(mat)
        base = len(P)
        for j in range(nv + 1):
            th = math.pi * j / nv
            for i in range(nu + 1):
                ph = 2 * math.pi * i / nu
                d = (math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph))
                P.append(add(center, mul(d, radius)))
                N.append(d)
                T.append((i / nu, j / nv))
        for j in range(nv):
            for i in range(nu):
                a = base + j * (nu + 1) + i
                b = a + nu + 1
                if j != 0:
                    I += [a, a + 1, b]
                if j != nv - 1:
                    I += [a + 1, b + 1, b]

    def light_quad(self, name, center, size_u, size_v, normal, radiance, strength):
        """A one-sided rectangular emitter facing normal, emitting radiance × strength."""
        n = norm(normal)
        helper = (0, 0, 1) if abs(n[1]) > 0.9 else (0, 1, 0)
        u = norm(cross(helper, n))
        v = cross(n, u)
        o = sub(sub(center, mul(u, size_u / 2)), mul(v, size_v / 2))
        m = self.material(name, {
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0,
                                     "roughnessFactor": 1.0},
            "emissiveFactor": list(radiance),
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": float(strength)},
                           "KHR_materials_specular": {"specularFactor": 0.0}}})
        self.quad(m, o, mul(u, size_u), mul(v, size_v), n)

    def punctual(self, light, position, target=None):
        node = {"translation": list(position), "extensions": {"KHR_lights_punctual": {"light": len(self.lights)}}}
        if target is not None:
            node["rotation"] = look_at_quat(position, target, (1, 0, 0) if abs(norm(sub(target, position))[1]) > 0.9
                                            else (0, 1, 0))
        self.lights.append(light)
        self.light_nodes.append(node)
        self.extensions.add("KHR_lights_punctual")

    def look(self, eye, target, yfov_deg=40.0):
        self.camera = (eye, target, math.radians(yfov_deg))

    # -- output
    def document(self):
        prims = []
        for mat, (P, N, T, I) in self.tris.items():
            big = len(P) > 65535
            prims.append({"attributes": {"POSITION": self.vec3(P), "NORMAL": self.vec3(N), "TEXCOORD_0": self.vec2(T)},
                          "indices": self.index(I, big), "material": mat})
        for attrs, idx, mode, mat in self.extra_prims:
            prims.append({"attributes": attrs, "indices": idx, "mode": mode, "material": mat})
        nodes = [{"name": "geometry", "mesh": 0}]
        eye, target, yfov = self.camera
        nodes.append({"name": "camera", "camera": 0, "translation": list(eye), "rotation": look_at_quat(eye, target)})
        nodes += self.light_nodes
        d = {
            "asset": {"version": "2.0", "generator": "gbgi tools/make_scenes.py",
                      "copyright": "generated by gbgi tools/make_scenes.py; MIT licence"},
            "scene": 0,
            "scenes": [{"name": self.name, "nodes": list(range(len(nodes))), "extras": self.extras}],
            "nodes": nodes,
            "meshes": [{"name": self.name, "primitives": prims}],
            "cameras": [{"type": "perspective", "perspective": {"yfov": yfov, "aspectRatio":
                         self.extras["width"] / self.extras["height"], "znear": 0.01}}],
            "materials": self.materials,
            "accessors": self.accessors,
            "bufferViews": self.views,
            "buffers": [{"byteLength": len(self.data)}],
        }
        if self.textures:
            d["textures"] = self.textures
            d["images"] = self.images
            d["samplers"] = [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}]
        if self.lights:
            d["extensions"] = {"KHR_lights_punctual": {"lights": self.lights}}
        if self.extensions:
            d["extensionsUsed"] = sorted(self.extensions)
        return d

    def write(self, folder, glb=False):
        d = self.document()
        path = os.path.join(folder, self.name + (".glb" if glb else ".gltf"))
        tmp = path + ".tmp"
        if glb:
            js = json.dumps(d, separators=(",", ":")).encode()
            js += b" " * (-len(js) % 4)
            binb = bytes(self.data) + b"\0" * (-len(self.data) % 4)
            body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(binb), 0x004E4942) + binb
            with open(tmp, "wb") as f:
                f.write(b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body)
        else:
            d["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(self.data)).decode()
            with open(tmp, "w") as f:
                json.dump(d, f, separators=(",", ":"))
                f.write("\n")
        os.replace(tmp, path)
        return path


# ---------------------------------------------------------------- materials
def diffuse(rgb):
    return {"pbrMetallicRoughness": {"baseColorFactor": list(rgb) + [1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0},
            "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}}


def metal(rgb, rough):
    return {"pbrMetallicRoughness": {"baseColorFactor": list(rgb) + [1.0], "metallicFactor": 1.0,
                                     "roughnessFactor": float(rough)}}


def plastic(rgb, rough):
    return {"pbrMetallicRoughness": {"baseColorFactor": list(rgb) + [1.0], "metallicFactor": 0.0,
                                     "roughnessFactor": float(rough)}}


def glass(ior=1.5, tint=(1.0, 1.0, 1.0)):
    return {"pbrMetallicRoughness": {"baseColorFactor": list(tint) + [1.0], "metallicFactor": 0.0, "roughnessFactor": 0.0},
            "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                           "KHR_materials_ior": {"ior": float(ior)},
                           "KHR_materials_volume": {"thicknessFactor": 0.1}}}


WHITE = (0.725, 0.71, 0.68)
RED = (0.63, 0.065, 0.05)
GREEN = (0.14, 0.45, 0.091)
BLUE = (0.1, 0.2, 0.6)
WARM = (1.0, 0.71, 0.24)   # the Cornell light's colour


def cornell_room(s, left=RED, right=GREEN, light=True, strength=17.0, light_size=0.25):
    w = s.material("white", diffuse(WHITE))
    s.room({"floor": w, "ceiling": w, "back": w,
            "left": s.material("left", diffuse(left)), "right": s.material("right", diffuse(right))},
           (0, 0, 0), (1, 1, 1))
    if light:
        s.light_quad("light", (0.5, 0.999, 0.5), light_size, light_size, (0, -1, 0), WARM, strength)
    s.look((0.5, 0.5, 2.3), (0.5, 0.5, 0.0), 36.0)
    return w


# ---------------------------------------------------------------- the scenes
def scene_bleeding():
    s = Scene("bleeding", "Cornell-style room, red and green walls, two white blocks: diffuse colour bleeding")
    w = cornell_room(s)
    s.box(w, (0.33, 0.3, 0.38), (0.28, 0.6, 0.28), 18)
    s.box(w, (0.68, 0.15, 0.66), (0.28, 0.3, 0.28), -17)
    return s


def scene_mirror_wall():
    s = Scene("mirror_wall", "room whose whole left wall is a perfect mirror (large specular reflection of a wall)")
    w = s.material("white", diffuse(WHITE))
    s.room({"floor": w, "ceiling": w, "back": s.material("blue", diffuse(BLUE)),
            "left": s.material("mirror", metal((0.95, 0.95, 0.95), 0.0)),
            "right": s.material("orange", diffuse((0.8, 0.35, 0.08)))}, (0, 0, 0), (1, 1, 1))
    s.light_quad("light", (0.5, 0.999, 0.5), 0.25, 0.25, (0, -1, 0), WARM, 17.0)
    s.box(s.material("green", diffuse(GREEN)), (0.62, 0.2, 0.45), (0.25, 0.4, 0.25), 25)
    s.sphere(w, (0.35, 0.15, 0.7), 0.15)
    s.look((0.75, 0.5, 2.2), (0.35, 0.45, 0.2), 38.0)
    return s


def scene_glass():
    s = Scene("glass", "solid glass sphere and glass block (ior 1.5) in a Cornell room: refraction and caustics")
    cornell_room(s)
    g = s.material("glass", glass(1.5))
    s.sphere(g, (0.32, 0.2, 0.55), 0.2, 64, 32)
    s.box(g, (0.7, 0.15, 0.35), (0.2, 0.3, 0.2), 30)
    return s


def scene_glossy():
    s = Scene("glossy_metal", "four metal spheres of roughness 0.05, 0.15, 0.35, 0.7 before a striped wall")
    w = cornell_room(s, left=BLUE, right=(0.8, 0.5, 0.1))
    for k, r in enumerate((0.05, 0.15, 0.35, 0.7)):
        m = s.material("metal_r%.2f" % r, metal((0.95, 0.78, 0.55) if k % 2 else (0.9, 0.9, 0.92), r))
        s.sphere(m, (0.17 + 0.22 * k, 0.1, 0.5), 0.1)
    red = s.material("stripe", diffuse(RED))
    for k in range(5):
        s.quad(red, (0.0, 0.1 + 0.18 * k, 0.001), (1.0, 0, 0), (0, 0.07, 0), (0, 0, 1))
    del w
    return s


def scene_tiny_light():
    s = Scene("tiny_light", "Cornell room lit by a 2 cm light of very high radiance (hard shadows, high variance)")
    w = cornell_room(s, light=False)
    s.light_quad("tiny_light", (0.5, 0.999, 0.5), 0.02, 0.02, (0, -1, 0), WARM, 17.0 * (0.25 / 0.02) ** 2)
    s.box(w, (0.33, 0.3, 0.38), (0.28, 0.6, 0.28), 18)
    s.sphere(s.material("grey_plastic", plastic((0.5, 0.5, 0.55), 0.4)), (0.7, 0.15, 0.65), 0.15)
    return s


def scene_large_dim_light():
    s = Scene("large_dim_light", "the whole ceiling is a dim emitter (same power as the Cornell light): soft light")
    w = cornell_room(s, light=False)
    s.light_quad("ceiling_light", (0.5, 0.999, 0.5), 1.0, 1.0, (0, -1, 0), (1.0, 0.95, 0.9), 1.1)
    s.box(w, (0.33, 0.3, 0.38), (0.28, 0.6, 0.28), 18)
    s.box(w, (0.68, 0.15, 0.66), (0.28, 0.3, 0.28), -17)
    return s


def scene_indirect_room():
    s = Scene("indirect_room", "cove light: the lamp faces the ceiling from a shelf, the rest of the room is lit only indirectly")
    w = s.material("white", diffuse(WHITE))
    s.room({"floor": s.material("floor", diffuse((0.55, 0.45, 0.35))), "ceiling": w, "back": w, "front": w,
            "left": s.material("left", diffuse(RED)), "right": s.material("right", diffuse(GREEN))},
           (0, 0, 0), (1.5, 1.0, 1.5))
    # shelf along the back wall at 0.8 m, the lamp on it facing up
    s.box(w, (0.75, 0.8, 0.12), (1.4, 0.02, 0.22))
    s.light_quad("cove_light", (0.75, 0.812, 0.1), 1.3, 0.12, (0, 1, 0), WARM, 25.0)
    # lip in front of the lamp so that no direct light reaches the floor
    s.quad(w, (0.05, 0.79, 0.23), (1.4, 0, 0), (0, 0.08, 0), (0, 0, 1))
    s.box(s.material("sofa", diffuse((0.2, 0.3, 0.6))), (0.5, 0.2, 0.6), (0.5, 0.4, 0.3), 10)
    s.sphere(w, (1.1, 0.2, 0.7), 0.2)
    s.look((0.75, 0.45, 1.45), (0.75, 0.35, 0.0), 60.0)
    return s


def scene_corridor():
    s = Scene("corridor", "closed L-shaped corridor: the light is round the corner, what the camera sees takes many bounces")
    s.extras = {"width": 256, "height": 256, "max_depth": 48}
    w = s.material("white", diffuse((0.8, 0.8, 0.8)))
    o = s.material("orange", diffuse((0.85, 0.5, 0.2)))
    # corridor 1: x 0..1, z -4..0; corridor 2: x 1..4, z -4..-3
    s.quad(w, (0, 0, -4), (1, 0, 0), (0, 0, 4), (0, 1, 0))          # floor 1
    s.quad(w, (1, 0, -4), (3, 0, 0), (0, 0, 1), (0, 1, 0))          # floor 2
    s.quad(w, (0, 1, -4), (1, 0, 0), (0, 0, 4), (0, -1, 0))         # ceiling 1
    s.quad(w, (1, 1, -4), (3, 0, 0), (0, 0, 1), (0, -1, 0))         # ceiling 2
    s.quad(w, (0, 0, -4), (0, 1, 0), (0, 0, 4), (1, 0, 0))          # left wall 1
    s.quad(w, (1, 0, -3), (0, 1, 0), (0, 0, 3), (-1, 0, 0))         # right wall 1
    s.quad(w, (0, 0, -4), (4, 0, 0), (0, 1, 0), (0, 0, 1))          # end wall (far)
    s.quad(o, (1, 0, -3), (3, 0, 0), (0, 1, 0), (0, 0, -1))         # near wall of corridor 2
    s.quad(w, (4, 0, -4), (0, 1, 0), (0, 0, 1), (-1, 0, 0))         # end of corridor 2
    s.quad(w, (0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, -1))          # wall behind the camera
    s.light_quad("light", (3.99, 0.5, -3.5), 0.6, 0.6, (-1, 0, 0), (1, 0.95, 0.85), 30.0)
    # baffle: the lamp cannot see corridor 1 directly
    s.box(w, (2.0, 0.5, -3.65), (0.02, 1.0, 0.7))
    s.box(s.material("pillar", diffuse((0.3, 0.5, 0.8))), (0.2, 0.5, -2.0), (0.15, 1.0, 0.15))
    s.look((0.5, 0.55, -0.15), (0.6, 0.45, -4.0), 50.0)
    return s


def metal_walls_room(s, rough, names=("metal_floor", "white", "metal_back", "metal_left", "metal_right", "block")):
    """A room whose floor and back, left, right walls are metal of roughness rough[0..3] (floor,
    back, left, right) under a white ceiling, with the Cornell light and a white block."""
    nf, nc, nb, nl, nr, nk = names
    s.room({"floor": s.material(nf, metal((0.8, 0.8, 0.8), rough[0])), "ceiling": s.material(nc, diffuse(WHITE)),
            "back": s.material(nb, metal((0.9, 0.7, 0.5), rough[1])),
            "left": s.material(nl, metal((0.9, 0.3, 0.3), rough[2])),
            "right": s.material(nr, metal((0.3, 0.9, 0.3), rough[3]))}, (0, 0, 0), (1, 1, 1))
    s.light_quad("light", (0.5, 0.999, 0.5), 0.25, 0.25, (0, -1, 0), WARM, 17.0)
    s.box(s.material(nk, diffuse(WHITE)), (0.4, 0.25, 0.45), (0.3, 0.5, 0.3), 20)
    s.look((0.5, 0.5, 2.3), (0.5, 0.5, 0.0), 36.0)
    return s


def scene_metal_room():
    s = Scene("metal_room", "room of rough metal walls and floor (roughness 0.3-0.5), white ceiling and block: glossy interreflection")
    return metal_walls_room(s, (0.4, 0.3, 0.5, 0.5))


def scene_spot():
    s = Scene("spot_light", "a spot light and a point light (KHR_lights_punctual) in a room; no area emitter")
    w = cornell_room(s, light=False, left=(0.7, 0.7, 0.7), right=BLUE)
    s.box(w, (0.35, 0.25, 0.4), (0.25, 0.5, 0.25), 30)
    s.sphere(s.material("plastic", plastic((0.8, 0.2, 0.2), 0.3)), (0.7, 0.12, 0.6), 0.12)
    s.punctual({"type": "spot", "color": list(WARM), "intensity": candela(3.0),
                "spot": {"innerConeAngle": 0.25, "outerConeAngle": 0.4}}, (0.55, 0.95, 0.7), (0.45, 0.0, 0.45))
    s.punctual({"type": "point", "color": [0.6, 0.7, 1.0], "intensity": candela(0.4)}, (0.85, 0.8, 0.2))
    return s


def scene_textured():
    s = Scene("textured", "checkerboard floor, brick back wall and a painted block: baseColor textures (PNG)")

    def checker(x, y):
        c = 200 if ((x // 16) + (y // 16)) % 2 == 0 else 40
        return (c, c, int(c * 0.9))

    def bricks(x, y):
        row = y // 16
        off = 16 if row % 2 else 0
        mortar = (y % 16) < 2 or ((x + off) % 32) < 2
        if mortar:
            return (180, 175, 165)
        h = ((x + off) // 32 * 7 + row * 13) % 5
        return (150 + 12 * h, 60 + 6 * h, 40 + 4 * h)

    def paint(x, y):
        return (int(127 + 127 * math.sin(x / 6.0)), int(127 + 127 * math.sin(y / 9.0 + 1)), 160)

    def textured(name, png):
        t = s.texture_png(png)
        return s.material(name, {"pbrMetallicRoughness": {"baseColorTexture": {"index": t}, "metallicFactor": 0.0,
                                                          "roughnessFactor": 0.9}})
    floor = textured("checker", png_bytes(128, 128, checker))
    wall = textured("bricks", png_bytes(128, 128, bricks))
    block = textured("paint", png_bytes(64, 64, paint))
    w = s.material("white", diffuse(WHITE))
    s.room({"ceiling": w, "left": s.material("left", diffuse(RED)), "right": s.material("right", diffuse(GREEN))},
           (0, 0, 0), (1, 1, 1))
    s.quad(floor, (0, 0, 0), (1, 0, 0), (0, 0, 1), (0, 1, 0), uv_scale=(2, 2))
    s.quad(wall, (0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), uv_scale=(2, 2))
    s.box(block, (0.4, 0.2, 0.45), (0.3, 0.4, 0.3), 25)
    s.light_quad("light", (0.5, 0.999, 0.5), 0.25, 0.25, (0, -1, 0), WARM, 17.0)
    s.look((0.5, 0.5, 2.3), (0.5, 0.45, 0.0), 36.0)
    return s


def scene_mesh_100k():
    s = Scene("mesh_100k", "a displaced cube-sphere of 101,568 triangles (fine, bumpy geometry) in a Cornell room")
    cornell_room(s)
    m = s.material("blob", plastic((0.75, 0.75, 0.7), 0.5))
    n = 92
    c, r = (0.5, 0.3, 0.5), 0.25
    pos = []

    def coord(i):
        return -1.0 + 2.0 * i / n

    faces = []
    for axis in range(3):
        for sign in (-1, 1):
            faces.append((axis, sign))
    for axis, sign in faces:
        ua, va = (axis + 1) % 3, (axis + 2) % 3
        for j in range(n + 1):
            for i in range(n + 1):
                p = [0.0, 0.0, 0.0]
                p[axis] = float(sign)
                p[ua] = coord(i)
                p[va] = coord(j)
                d = norm(p)
                bump = 1.0 + 0.06 * math.sin(9 * d[0]) * math.sin(11 * d[1] + 1) * math.sin(7 * d[2] + 2) \
                    + 0.02 * math.sin(37 * d[0] + 23 * d[2]) * math.sin(31 * d[1])
                pos.append(add(c, mul(d, r * bump)))
    pacc = s.vec3(pos)
    per_face = (n + 1) * (n + 1)
    for f, (axis, sign) in enumerate(faces):
        base = f * per_face
        for j in range(n):
            strip = []
            for i in range(n + 1):
                a = base + j * (n + 1) + i
                b = a + (n + 1)
                # outward winding: for sign > 0 (a, b), for sign < 0 (b, a)
                strip += [a, b] if sign > 0 else [b, a]
            s.extra_prims.append(({"POSITION": pacc}, s.index(strip, False), MODE_STRIP, m))
    return s


def scene_thin_walls():
    s = Scene("thin_walls", "hard for voxel sharing: a 5 mm partition lit on one side, venetian-blind slats and 8 mm pillars")
    w = cornell_room(s, light=False)
    s.light_quad("light", (0.25, 0.999, 0.4), 0.2, 0.2, (0, -1, 0), WARM, 25.0)
    part = s.material("partition", diffuse((0.8, 0.8, 0.8)))
    s.box(part, (0.5, 0.5, 0.325), (0.005, 1.0, 0.65))
    slat = s.material("slats", diffuse((0.7, 0.6, 0.5)))
    for k in range(10):
        s.box(slat, (0.25, 0.75, 0.08 + 0.06 * k), (0.45, 0.004, 0.03), 0)
    pil = s.material("pillars", diffuse((0.3, 0.6, 0.8)))
    for k in range(12):
        s.box(pil, (0.56 + 0.035 * k, 0.2, 0.75 + 0.01 * (k % 3)), (0.008, 0.4, 0.008))
    s.box(w, (0.2, 0.1, 0.75), (0.2, 0.2, 0.2), 20)
    return s


def scene_sun_window():
    s = Scene("sun_window", "directional sun through a window in the left wall: a sharp sunlit patch and a dim room")
    w = s.material("white", diffuse(WHITE))
    s.room({"floor": s.material("floor", diffuse((0.6, 0.5, 0.4))), "ceiling": w, "back": w,
            "right": s.material("right", diffuse(GREEN))}, (0, 0, 0), (1, 1, 1))
    # left wall (x = 0) with a window hole y 0.45..0.8, z 0.3..0.7, made of 4 quads
    L = (1, 0, 0)
    s.quad(w, (0, 0, 0), (0, 0.45, 0), (0, 0, 1), L)
    s.quad(w, (0, 0.8, 0), (0, 0.2, 0), (0, 0, 1), L)
    s.quad(w, (0, 0.45, 0), (0, 0.35, 0), (0, 0, 0.3), L)
    s.quad(w, (0, 0.45, 0.7), (0, 0.35, 0), (0, 0, 0.3), L)
    # the outside of the wall blocks the sun too (every triangle blocks from both faces)
    s.box(s.material("table", plastic((0.5, 0.3, 0.2), 0.35)), (0.6, 0.2, 0.5), (0.35, 0.4, 0.35), 15)
    s.punctual({"type": "directional", "color": [1.0, 0.92, 0.8], "intensity": lux(6.0)}, (-1.0, 1.5, 0.6), (0.5, 0.0, 0.45))
    s.look((0.5, 0.5, 2.3), (0.5, 0.45, 0.0), 36.0)
    return s


SCENES = [scene_bleeding, scene_mirror_wall, scene_glass, scene_glossy, scene_tiny_light, scene_large_dim_light,
          scene_indirect_room, scene_corridor, scene_spot, scene_textured, scene_mesh_100k, scene_thin_walls,
          scene_sun_window, scene_metal_room]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "scenes", "suite"))
    ap.add_argument("--only", nargs="*", help="scene names to write (default all)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    lines = []
    for make in SCENES:
        s = make()
        if args.only and s.name not in args.only:
            continue
        path = s.write(args.out, glb=(s.name == "mesh_100k"))
        size = os.path.getsize(path)
        print("%-60s %8d bytes" % (os.path.relpath(path, ROOT), size))
        lines.append((os.path.basename(path), s.description))
    if not args.only:
        readme = os.path.join(args.out, "README.md")
        with open(readme + ".tmp", "w") as f:
            f.write("# Convergence suite\n\n"
                    "Written by `python3 tools/make_scenes.py` (standard library only): all geometry, materials and\n"
                    "textures are generated by us and are MIT-licensed like the rest of gbgi. 256x256 by default\n"
                    "(`scenes[0].extras`); pass `--width/--height` for smaller renders. Used by\n"
                    "`gbgi bench converge --suite` and `tools/references.py`.\n\n"
                    "| file | what it tests | licence |\n|---|---|---|\n")
            for name, desc in lines:
                f.write("| `%s` | %s | MIT, generated by tools/make_scenes.py |\n" % (name, desc))
        os.replace(readme + ".tmp", readme)


if __name__ == "__main__":
    main()
