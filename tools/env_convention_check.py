#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Checks gbgi's environment-map convention against Blender's Cycles.

Builds in Blender (bpy, from PyPI: never a build or CI dependency) a scene seen through a
camera under an asymmetric lat-long HDR map (tinted quadrants of longitude, a dim ground half
and a bright spot at a known texel), with the map's vector turned by a Mapping node's Z
rotation as a Blender user turns an HDRI; exports it with Blender's own glTF exporter (the map's
file name and rotation go into scenes[0].extras, which gbgi reads); renders it with Cycles (CPU,
BOX filter of width 1, no denoiser, no adaptive sampling); renders the .glb with gbgi; and
compares the two images: the spot's centroid in pixels, the image means and the relMSE of the
sky pixels. Run with Blender's Python:

    /work/venv-bpy/bin/python tools/env_convention_check.py --gbgi build/gbgi --out /tmp/envcheck

It exits 1 when the spot lands more than half a pixel apart or a mean differs by over 2%.
"""
import argparse
import math
import os
import struct
import subprocess
import sys

import bpy
from mathutils import Vector

W_MAP, H_MAP = 256, 128
SPOT_S, SPOT_T, SPOT_R = 0.62, 0.38, 2.5  # the spot's centre (s, t) and radius in texels


def map_texel(i, j):
    """Radiance of texel (column i, row j from the top) of the test map."""
    s, t = (i + 0.5) / W_MAP, (j + 0.5) / H_MAP
    if t < 0.5:
        tint = [(1.0, 0.35, 0.3), (0.35, 1.0, 0.4), (0.3, 0.45, 1.0), (1.0, 0.95, 0.3)][int(4 * s) % 4]
        k = 0.4 + 0.6 * (0.5 - t) / 0.5
        c = [k * x for x in tint]
    else:
        c = [0.15, 0.12, 0.1]
    if (i + 0.5 - SPOT_S * W_MAP) ** 2 + (j + 0.5 - SPOT_T * H_MAP) ** 2 < SPOT_R ** 2:
        c = [40.0, 40.0, 40.0]
    return c


def write_hdr(path):
    """A flat (uncompressed) Radiance RGBE file, row 0 on top ("-Y H +X W")."""
    with open(path, "wb") as f:
        f.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (H_MAP, W_MAP))
        for j in range(H_MAP):
            row = bytearray()
            for i in range(W_MAP):
                c = map_texel(i, j)
                m = max(c)
                if m < 1e-32:
                    row += b"\0\0\0\0"
                    continue
                mant, e = math.frexp(m)
                scale = mant * 256.0 / m
                row += bytes([int(c[0] * scale), int(c[1] * scale), int(c[2] * scale), e + 128])
            f.write(bytes(row))


def spot_dir_gltf():
    """The spot's direction in glTF axes (the map's own frame: no rotation)."""
    th, ph = math.pi * SPOT_T, 2.0 * math.pi * (SPOT_S - 0.5)
    return (math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph))


def build_scene(map_path, rotate_deg, res):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    world = bpy.data.worlds.new("World")
    sc.world = world
    world.use_nodes = True
    nt = world.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputWorld")
    bg = nt.nodes.new("ShaderNodeBackground")
    env = nt.nodes.new("ShaderNodeTexEnvironment")
    env.image = bpy.data.images.load(map_path)
    env.interpolation = "Linear"
    env.projection = "EQUIRECTANGULAR"
    coord = nt.nodes.new("ShaderNodeTexCoord")
    mapping = nt.nodes.new("ShaderNodeMapping")
    mapping.vector_type = "POINT"
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(rotate_deg))
    nt.links.new(coord.outputs["Generated"], mapping.inputs["Vector"])
    nt.links.new(mapping.outputs["Vector"], env.inputs["Vector"])
    nt.links.new(env.outputs["Color"], bg.inputs["Color"])
    nt.links.new(bg.outputs["Background"], out.inputs["Surface"])

    # A diffuse ground 1 m below the camera (lit by the map; the bottom of the view).
    bpy.ops.mesh.primitive_plane_add(size=40.0, location=(0.0, 0.0, -1.0))
    ground = bpy.context.active_object
    mat = bpy.data.materials.new("ground")
    mat.use_nodes = True
    p = mat.node_tree.nodes["Principled BSDF"]
    p.inputs["Base Color"].default_value = (0.5, 0.5, 0.5, 1.0)
    p.inputs["Roughness"].default_value = 1.0
    p.inputs["Specular IOR Level"].default_value = 0.0
    ground.data.materials.append(mat)

    # The camera looks at the spot as the unturned map places it, 10° lower (so that the
    # ground shows), with a 100° horizontal field: the turned spot stays in view.
    g = spot_dir_gltf()
    b = Vector((g[0], -g[2], g[1]))  # glTF (x, y, z) is Blender (x, -z, y)
    look = Vector((b.x, b.y, b.z - 0.17)).normalized()
    cam_data = bpy.data.cameras.new("cam")
    cam_data.sensor_fit = "HORIZONTAL"
    cam_data.angle = math.radians(100.0)
    cam = bpy.data.objects.new("cam", cam_data)
    sc.collection.objects.link(cam)
    cam.location = (0.0, 0.0, 0.0)
    cam.rotation_euler = look.to_track_quat("-Z", "Y").to_euler()
    sc.camera = cam

    sc.render.engine = "CYCLES"
    sc.cycles.device = "CPU"
    sc.cycles.samples = 64
    sc.cycles.use_adaptive_sampling = False
    sc.cycles.use_denoising = False
    sc.cycles.sample_clamp_direct = 0.0
    sc.cycles.sample_clamp_indirect = 0.0
    sc.cycles.blur_glossy = 0.0
    sc.cycles.pixel_filter_type = "BOX"
    sc.cycles.filter_width = 1.0
    sc.cycles.max_bounces = 30
    sc.cycles.seed = 1
    sc.render.threads_mode = "FIXED"
    sc.render.threads = 2
    sc.render.film_transparent = False
    sc.render.resolution_x, sc.render.resolution_y = res
    sc.render.resolution_percentage = 100
    sc.view_settings.view_transform = "Standard"
    sc.view_settings.look = "None"
    sc.view_settings.exposure = 0.0
    sc.view_settings.gamma = 1.0
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"
    sc.render.image_settings.color_mode = "RGB"
    # What gbgi reads from the exported file's scenes[0].extras.
    sc["env"] = os.path.basename(map_path)
    sc["env_rotate"] = float(rotate_deg)


def read_exr(path):
    """Pixels of an EXR as rows top-down of (r, g, b) (Blender's images are bottom-up)."""
    img = bpy.data.images.load(path)
    img.colorspace_settings.name = "Non-Color"
    w, h = img.size
    px = list(img.pixels[:])
    rows = []
    for y in range(h - 1, -1, -1):
        rows.append([tuple(px[4 * (y * w + x):4 * (y * w + x) + 3]) for x in range(w)])
    bpy.data.images.remove(img)
    return w, h, rows


def spot_centroid(rows, threshold):
    sx = sy = n = 0.0
    for y, row in enumerate(rows):
        for x, c in enumerate(row):
            v = sum(c) / 3.0
            if v > threshold:
                sx += (x + 0.5) * v
                sy += (y + 0.5) * v
                n += v
    return (sx / n, sy / n) if n > 0 else (float("nan"), float("nan"))


def compare(a, b):
    """Means (over pixels and channels) and relMSE of b against a (DESIGN §2), the spot
    clipped at 1 in both so that its few pixels do not decide the figures."""
    sa = sb = err = 0.0
    n = 0
    for ra, rb in zip(a, b):
        for ca, cb in zip(ra, rb):
            for x, y in zip(ca, cb):
                x, y = min(x, 1.0), min(y, 1.0)
                sa += x
                sb += y
                err += (y - x) ** 2 / (x * x + 0.01)
                n += 1
    return sa / n, sb / n, err / n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gbgi", default="build/gbgi")
    ap.add_argument("--out", default="/tmp/gbgi_env_check")
    ap.add_argument("--rotations", default="0,25")
    ap.add_argument("--width", type=int, default=128)
    ap.add_argument("--height", type=int, default=72)
    ap.add_argument("--spp", type=int, default=64)
    args = ap.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:])
    os.makedirs(args.out, exist_ok=True)
    map_path = os.path.join(args.out, "map.hdr")
    write_hdr(map_path)
    ok = True
    for rot in [float(r) for r in args.rotations.split(",")]:
        tag = "rot%g" % rot
        build_scene(map_path, rot, (args.width, args.height))
        glb = os.path.join(args.out, tag + ".glb")
        bpy.ops.export_scene.gltf(filepath=glb, export_format="GLB", export_cameras=True, export_extras=True,
                                  export_lights=False)
        cyc = os.path.join(args.out, tag + "_cycles.exr")
        bpy.context.scene.render.filepath = cyc
        bpy.ops.render.render(write_still=True)
        gb = os.path.join(args.out, tag + "_gbgi.exr")
        subprocess.run([args.gbgi, "render", glb, "--mode", "pt", "--spp", str(args.spp), "--width",
                        str(args.width), "--height", str(args.height), "--quiet", "-o", gb], check=True)
        _, _, rc = read_exr(cyc)
        _, _, rg = read_exr(gb)
        cc, cg = spot_centroid(rc, 5.0), spot_centroid(rg, 5.0)
        ma, mb, rel = compare(rc, rg)
        d = math.hypot(cc[0] - cg[0], cc[1] - cg[1])
        print("rotation %5.1f deg: spot centroid Cycles (%.2f, %.2f) gbgi (%.2f, %.2f), %.2f px apart; "
              "mean (clipped at 1) Cycles %.4f gbgi %.4f (%+.2f%%); relMSE %.4f"
              % (rot, cc[0], cc[1], cg[0], cg[1], d, ma, mb, 100.0 * (mb / ma - 1.0), rel))
        ok = ok and d < 0.5 and abs(mb / ma - 1.0) < 0.02
    print("convention check:", "PASS" if ok else "FAIL")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
