# SPDX-License-Identifier: MIT
"""Builds test scenes in Blender the way a user would, exports them with Blender's own glTF
exporter and renders their Cycles references (scenes/blender/README.md).

Run with the Python of a venv that holds Blender's `bpy` module (PyPI `bpy`, Blender 5.0.1,
Python 3.11); never needed by the build, the tests or CI:

    /work/venv-bpy/bin/python tools/blender_scenes.py [--scenes room,sky,...] [--spp N]
        [--seeds 2] [--threads 2] [--no-render] [--out scenes/blender] [--blend-dir DIR]

For each scene it writes OUT/NAME.glb (export_scene.gltf: GLB, +Y up, cameras and punctual
lights on, lights in the exporter's default "Standard" units, i.e. the glTF spec's candela and
lux), BLEND_DIR/NAME.blend, and unless --no-render OUT/NAME.ref.exr: the mean of --seeds Cycles
renders of --spp samples each, with their disagreement written to OUT/NAME.ref.json as the
reference's noise. The HDR sky of the `sky` scene is written as OUT/sky.hdr.
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np

import bpy
from mathutils import Vector

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

# gbgi's default --max-depth counts segments including the camera ray (Mitsuba's way); Cycles'
# max_bounces counts scattering events after the first hit, so max_bounces = D - 2.
GBGI_MAX_DEPTH = 32


# --- Images made here (no downloaded content) ---------------------------------------------

def packed_image(name, rgba):
    """A packed 8-bit image from a (h, w, 4) float array in [0, 1], top row first: sRGB-encoded
    values, Blender's default for byte images."""
    h, w, _ = rgba.shape
    img = bpy.data.images.new(name, w, h, alpha=True)
    img.pixels.foreach_set(np.ascontiguousarray(rgba[::-1], dtype=np.float32).ravel())
    img.file_format = "PNG"
    img.pack()
    return img


def planks_texture(n=256):
    """Wooden floor planks: 8 rows of planks with staggered joints, per-plank tone and grain."""
    rng = np.random.default_rng(7)
    y, x = np.mgrid[0:n, 0:n] / n
    row = np.floor(y * 8).astype(int)
    shift = (row % 2) * 0.5 + row * 0.13
    col = np.floor((x + shift) * 2).astype(int)
    plank = row * 16 + col
    tone = rng.uniform(0.7, 1.15, size=8 * 16 + 32)[plank]
    grain = 0.85 + 0.15 * np.sin(2 * math.pi * (y * 96 + 3 * np.sin(2 * math.pi * x * 3 + row)))
    joint = ((np.abs((y * 8) - np.round(y * 8)) < 0.03) | (np.abs((x + shift) * 2 - np.round((x + shift) * 2)) < 0.01))
    base = np.array([0.55, 0.36, 0.20])
    rgb = base[None, None, :] * (tone * grain)[..., None]
    rgb[joint] *= 0.35
    return np.dstack([np.clip(rgb, 0, 1), np.ones((n, n))])


def checker_texture(n=64, cells=4, a=(0.85, 0.85, 0.8), b=(0.15, 0.2, 0.35)):
    y, x = np.mgrid[0:n, 0:n]
    odd = ((x * cells // n) + (y * cells // n)) % 2 == 1
    rgb = np.where(odd[..., None], np.array(b)[None, None], np.array(a)[None, None])
    return np.dstack([rgb, np.ones((n, n))])


def poster_texture(n=128):
    """Concentric rings and a diagonal band: an image whose placement is easy to see."""
    y, x = (np.mgrid[0:n, 0:n] + 0.5) / n
    r = np.hypot(x - 0.5, y - 0.5)
    rings = (np.floor(r * 10) % 2 == 0)
    band = np.abs(x - y) < 0.08
    rgb = np.where(rings[..., None], [0.9, 0.6, 0.1], [0.1, 0.5, 0.7])
    rgb = np.where(band[..., None], [0.9, 0.9, 0.9], rgb)
    return np.dstack([rgb, np.ones((n, n))])


def leaf_texture(n=256):
    """Three leaves on a card: RGBA, alpha 1 inside a leaf and 0 outside; the colour is leaf
    green everywhere so that filtering at the cut never brings in another colour."""
    y, x = (np.mgrid[0:n, 0:n] + 0.5) / n
    alpha = np.zeros((n, n))
    vein = np.zeros((n, n), bool)
    for cx, cy, ang, L, W in ((0.5, 0.55, 0.0, 0.42, 0.16), (0.28, 0.35, 0.9, 0.28, 0.11),
                              (0.72, 0.35, -0.9, 0.28, 0.11)):
        ca, sa = math.cos(ang), math.sin(ang)
        u = (x - cx) * sa + (y - cy) * ca
        v = (x - cx) * ca - (y - cy) * sa
        inside = (u / L) ** 2 + (v / (W * (1.0 - 0.6 * u / L))) ** 2 < 1.0
        alpha[inside] = 1.0
        vein |= inside & (np.abs(v) < 0.006)
    stem = (np.abs(x - 0.5) < 0.008) & (y > 0.9)
    alpha[stem] = 1.0
    rgb = np.empty((n, n, 3))
    rgb[:] = [0.18, 0.42, 0.08]
    shade = 0.85 + 0.3 * y
    rgb *= shade[..., None]
    rgb[vein | stem] = [0.45, 0.55, 0.15]
    return np.dstack([np.clip(rgb, 0, 1), alpha])


def sky_map(w=256, h=128):
    """A synthetic equirectangular sky, top row first, in the convention of Cycles' Environment
    Texture (measured with bpy 5.0.1): a direction (x, y, z) of Blender's world (+Z up) reads
    the map at u = 0.5 - atan2(y, x) / 2pi (u = 0 the left column) and v = 0.5 - asin(z) / pi
    (v = 0 the top row); so the map's centre looks along +X and its left quarter along +Y.
    A blue gradient above the horizon, a pale band near it, a brown ground below, three soft
    'clouds' at different azimuths so that a rotation error shows, and a small bright sun."""
    v = (np.arange(h) + 0.5) / h            # 0 at the top row
    u = (np.arange(w) + 0.5) / w
    uu, vv = np.meshgrid(u, v)
    elev = (0.5 - vv) * math.pi              # +pi/2 at the top row
    az = (uu - 0.5) * 2 * math.pi            # Cycles: u = 0.5 - atan2(y, x) / 2pi
    rgb = np.zeros((h, w, 3))
    up = np.clip(np.sin(elev), 0, 1)
    zen = np.array([0.25, 0.45, 1.0])
    hor = np.array([0.95, 0.9, 0.85])
    t = up[..., None] ** 0.5
    sky = hor * (1 - t) + zen * t
    ground = np.array([0.12, 0.09, 0.06])
    rgb = np.where((elev > 0)[..., None], sky, ground)
    # Clouds: three soft blobs at different azimuths, brighter than the sky around them.
    for caz, cel, s, k in ((1.2, 0.35, 0.25, 0.9), (-2.0, 0.2, 0.3, 0.6), (2.8, 0.6, 0.2, 0.7)):
        d = np.hypot((az - caz + math.pi) % (2 * math.pi) - math.pi, (elev - cel) * 1.5)
        rgb += k * np.exp(-(d / s) ** 2)[..., None] * (elev > 0)[..., None]
    sun = sky_sun_direction()
    dirs = np.stack([np.cos(elev) * np.cos(-az), np.cos(elev) * np.sin(-az), np.sin(elev)], -1)
    cosang = dirs @ np.array(sun)
    rgb[cosang > math.cos(SKY_SUN_RADIUS)] = SKY_SUN_RADIANCE
    return rgb.astype(np.float32)


# The sun of the sky map: azimuth -40 degrees (from Blender's +X towards +Y), elevation 35,
# angular radius 3 degrees, radiance 400 (so its irradiance on a surface facing it is ~3.4,
# against ~2.5 from the rest of the sky on the ground).
SKY_SUN_AZIMUTH = math.radians(-40.0)
SKY_SUN_ELEVATION = math.radians(35.0)
SKY_SUN_RADIUS = math.radians(3.0)
SKY_SUN_RADIANCE = (400.0, 380.0, 350.0)


def sky_sun_direction():
    """Unit direction towards the sun, Blender world coordinates (+Z up)."""
    ce = math.cos(SKY_SUN_ELEVATION)
    return (ce * math.cos(SKY_SUN_AZIMUTH), ce * math.sin(SKY_SUN_AZIMUTH), math.sin(SKY_SUN_ELEVATION))


def write_hdr(path, rgb):
    """Radiance RGBE (.hdr), run-length encoded scanlines (written as literal runs only), top
    row first: the format stb_image, Blender and most tools read."""
    h, w, _ = rgb.shape
    m = np.max(rgb, axis=2)
    e = np.zeros((h, w), np.int32)
    mant = np.zeros((h, w))
    nz = m > 1e-32
    mant[nz], e[nz] = np.frexp(m[nz])
    scale = np.zeros((h, w))
    scale[nz] = mant[nz] * 256.0 / m[nz]
    rgbe = np.zeros((h, w, 4), np.uint8)
    rgbe[..., :3] = np.clip(rgb * scale[..., None], 0, 255).astype(np.uint8)
    rgbe[..., 3] = np.where(nz, e + 128, 0).astype(np.uint8)
    out = bytearray(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n")
    out += ("-Y %d +X %d\n" % (h, w)).encode()
    for y in range(h):
        out += bytes([2, 2, w >> 8, w & 255])
        for c in range(4):
            line = rgbe[y, :, c].tobytes()
            for i in range(0, w, 128):
                chunk = line[i:i + 128]
                out += bytes([len(chunk)]) + chunk
    with open(path + ".tmp", "wb") as f:
        f.write(out)
    os.replace(path + ".tmp", path)


# --- Scene building, as in Blender's UI ------------------------------------------------------

def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    world = bpy.data.worlds.new("World")
    scene.world = world
    set_world_color(world, (0.0, 0.0, 0.0), 1.0)
    return scene


def set_world_color(world, color, strength):
    bg = world.node_tree.nodes.get("Background") if world.node_tree else None
    if bg is None:
        world.use_nodes = True
        bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (*color, 1.0)
    bg.inputs["Strength"].default_value = strength


def material(name, base=(0.8, 0.8, 0.8), metallic=0.0, roughness=0.5, **inputs):
    """A Principled BSDF material; keyword arguments set other inputs by their UI name with
    spaces as underscores (Transmission_Weight=1, Coat_Weight=1, Emission_Strength=5...)."""
    mat = bpy.data.materials.new(name)
    if not mat.node_tree:
        mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*base, 1.0)
    bsdf.inputs["Metallic"].default_value = metallic
    bsdf.inputs["Roughness"].default_value = roughness
    for key, value in inputs.items():
        sock = bsdf.inputs[key.replace("_", " ")]
        sock.default_value = (*value, 1.0) if isinstance(value, tuple) and len(value) == 3 else value
    return mat


def gltf_thickness(mat, thickness):
    """Adds the exporter's "glTF Material Output" node with its Thickness set, as its menu entry
    in the shader editor does: the only way Blender's exporter writes KHR_materials_volume, so
    that glTF readers see the solid glass that Cycles renders (without it the file's
    transmission is thin-walled, as the glTF spec says). Cycles ignores the node."""
    from io_scene_gltf2.blender.com.material_helpers import create_settings_group, get_gltf_node_name
    group = bpy.data.node_groups.get(get_gltf_node_name()) or create_settings_group(get_gltf_node_name())
    node = mat.node_tree.nodes.new("ShaderNodeGroup")
    node.node_tree = group
    node.inputs["Thickness"].default_value = thickness


def image_node(mat, img, uv_map=None, mapping=None, interpolation="Linear"):
    """An Image Texture node in mat (optionally fed by a UV Map node and a Mapping node, as a
    user adds them with Ctrl+T); returns the node."""
    nt = mat.node_tree
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image = img
    tex.interpolation = interpolation
    vec = None
    if uv_map is not None:
        uv = nt.nodes.new("ShaderNodeUVMap")
        uv.uv_map = uv_map
        vec = uv.outputs["UV"]
    if mapping is not None:
        mp = nt.nodes.new("ShaderNodeMapping")
        mp.vector_type = "POINT"
        loc, rot, scale = mapping
        mp.inputs["Location"].default_value = loc
        mp.inputs["Rotation"].default_value = rot
        mp.inputs["Scale"].default_value = scale
        if vec is None:
            coord = nt.nodes.new("ShaderNodeTexCoord")
            vec = coord.outputs["UV"]
        nt.links.new(vec, mp.inputs["Vector"])
        vec = mp.outputs["Vector"]
    if vec is not None:
        nt.links.new(vec, tex.inputs["Vector"])
    return tex


def textured_material(name, img, roughness=0.5, **kw):
    mat = material(name, roughness=roughness)
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    tex = image_node(mat, img, **kw)
    mat.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    return mat


def add(op, mat, location=(0, 0, 0), rotation=(0, 0, 0), scale=(1, 1, 1), smooth=False, name=None, **kw):
    """Adds a primitive with bpy.ops.mesh.primitive_*_add, as the Add menu does."""
    getattr(bpy.ops.mesh, "primitive_%s_add" % op)(location=location, rotation=rotation, **kw)
    obj = bpy.context.active_object
    obj.scale = scale
    if name:
        obj.name = name
    if mat is not None:
        obj.data.materials.append(mat)
    if smooth:
        for p in obj.data.polygons:
            p.use_smooth = True
    return obj


def plane(mat, center, size, normal, name=None):
    """A size[0] x size[1] plane at center facing along one of the axes (+-X, +-Y, +-Z)."""
    rot = {(0, 0, 1): (0, 0, 0), (0, 0, -1): (math.pi, 0, 0), (0, 1, 0): (-math.pi / 2, 0, 0),
           (0, -1, 0): (math.pi / 2, 0, 0), (1, 0, 0): (0, math.pi / 2, 0),
           (-1, 0, 0): (0, -math.pi / 2, 0)}[tuple(normal)]
    return add("plane", mat, location=center, rotation=rot, scale=(size[0] / 2, size[1] / 2, 1), name=name, size=2)


def lamp(kind, name, location, watts, target=None, **props):
    """A Blender light with its radius (or sun angle) set to 0: glTF's lights are points, and a
    Blender lamp of non-zero size is exported as a point anyway."""
    data = bpy.data.lights.new(name, kind)
    data.energy = watts
    if kind == "SUN":
        data.angle = 0.0
    else:
        data.shadow_soft_size = 0.0
    for k, v in props.items():
        setattr(data, k, v)
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    obj.location = location
    if target is not None:
        aim(obj, target)
    return obj


def aim(obj, target):
    """Points the object's -Z (cameras, spots, suns) at target."""
    d = Vector(target) - Vector(obj.location)
    obj.rotation_euler = d.to_track_quat("-Z", "Y").to_euler()


def camera(location, target, fov_deg):
    data = bpy.data.cameras.new("Camera")
    data.lens_unit = "FOV"
    data.angle = math.radians(fov_deg)
    obj = bpy.data.objects.new("Camera", data)
    bpy.context.scene.collection.objects.link(obj)
    obj.location = location
    aim(obj, target)
    bpy.context.scene.camera = obj
    return obj


# --- The scenes --------------------------------------------------------------------------------

def scene_room(out):
    """A closed 5 x 5 x 3 m room: plank floor (packed PNG, glossy), gold Suzanne, a solid glass
    sphere, a blue plastic cube, an emissive ceiling panel, a 60 W point light and a 120 W spot."""
    scene = reset()
    wall = material("Wall", (0.75, 0.73, 0.7), roughness=0.9)
    blue_wall = material("BlueWall", (0.35, 0.45, 0.65), roughness=0.9)
    floor = textured_material("Floor", packed_image("planks", planks_texture()), roughness=0.3)
    plane(floor, (0, 0, 0), (5, 5), (0, 0, 1), "Floor")
    plane(wall, (0, 0, 3), (5, 5), (0, 0, -1), "Ceiling")
    plane(blue_wall, (0, 2.5, 1.5), (5, 3), (0, -1, 0), "BackWall")
    plane(wall, (0, -2.5, 1.5), (5, 3), (0, 1, 0), "FrontWall")
    plane(wall, (-2.5, 0, 1.5), (3, 5), (1, 0, 0), "LeftWall")
    plane(wall, (2.5, 0, 1.5), (3, 5), (-1, 0, 0), "RightWall")
    gold = material("Gold", (1.0, 0.766, 0.336), metallic=1.0, roughness=0.25)
    monkey = add("monkey", gold, location=(-0.9, 0.7, 0.55), rotation=(-0.35, 0, 0.5), scale=(0.55, 0.55, 0.55),
                 smooth=True, name="Suzanne")
    # The exporter applies modifiers at their viewport level, Cycles renders at the render
    # level (a new Subdivision modifier has 1 and 2): set both, or the two differ in shape.
    subdiv = monkey.modifiers.new("Subdivision", "SUBSURF")
    subdiv.levels = subdiv.render_levels = 2
    glass = material("Glass", (1.0, 1.0, 1.0), roughness=0.0, Transmission_Weight=1.0, IOR=1.5)
    gltf_thickness(glass, 0.9)
    add("uv_sphere", glass, location=(0.6, -0.1, 0.45), smooth=True, name="GlassSphere", radius=0.45,
        segments=48, ring_count=24)
    plastic = material("BluePlastic", (0.05, 0.15, 0.8), roughness=0.35)
    add("cube", plastic, location=(1.4, 1.2, 0.4), rotation=(0, 0, 0.4), name="Cube", size=0.8)
    panel = material("Panel", (0.0, 0.0, 0.0), roughness=1.0, Emission_Color=(1.0, 0.95, 0.85),
                     Emission_Strength=6.0)
    plane(panel, (0, 0.3, 2.99), (1.2, 1.2), (0, 0, -1), "CeilingPanel")
    lamp("POINT", "Point60W", (1.5, -0.8, 2.3), 60.0, color=(1.0, 0.9, 0.8))
    lamp("SPOT", "Spot120W", (-1.8, -1.6, 2.7), 120.0, target=(-0.9, 0.7, 0.5),
         spot_size=math.radians(45.0), spot_blend=0.15)
    camera((0.1, -2.35, 1.55), (0.0, 0.6, 0.7), 70.0)
    return scene, {"size": 256, "gbgi_options": [], "needs": ["photometric light units", "textures",
                   "transmission with KHR_materials_volume (solid glass)"]}


def scene_sky(out):
    """Outdoors under an HDR sky with a sun disk (no lamps): a ground plane, a white sphere, a
    rough copper sphere, a red box and a grey pillar."""
    scene = reset()
    rgb = sky_map()
    hdr = os.path.join(out, "sky.hdr")
    write_hdr(hdr, rgb)
    world = scene.world
    nt = world.node_tree
    env = nt.nodes.new("ShaderNodeTexEnvironment")
    env.image = bpy.data.images.load(hdr)
    env.projection = "EQUIRECTANGULAR"
    env.interpolation = "Linear"
    nt.links.new(env.outputs["Color"], nt.nodes["Background"].inputs["Color"])
    nt.nodes["Background"].inputs["Strength"].default_value = 1.0
    ground = material("Ground", (0.45, 0.42, 0.38), roughness=0.9)
    plane(ground, (0, 0, 0), (40, 40), (0, 0, 1), "Ground")
    add("uv_sphere", material("White", (0.8, 0.8, 0.8), roughness=0.6), location=(-1.2, 0.5, 0.6), smooth=True,
        name="WhiteSphere", radius=0.6, segments=48, ring_count=24)
    add("uv_sphere", material("Copper", (0.95, 0.64, 0.54), metallic=1.0, roughness=0.35), location=(0.6, 1.4, 0.5),
        smooth=True, name="CopperSphere", radius=0.5, segments=48, ring_count=24)
    add("cube", material("Red", (0.7, 0.08, 0.05), roughness=0.5), location=(1.0, -0.3, 0.35),
        rotation=(0, 0, 0.6), name="RedBox", size=0.7)
    add("cylinder", material("Pillar", (0.6, 0.6, 0.62), roughness=0.7), location=(-0.3, 2.8, 1.2),
        name="Pillar", radius=0.25, depth=2.4, vertices=32)
    camera((0.2, -4.6, 1.9), (0.0, 0.8, 0.5), 55.0)
    sun = sky_sun_direction()
    return scene, {"size": 256, "gbgi_options": ["--env", "scenes/blender/sky.hdr"],
                   "needs": ["environment light (--env, Cycles' equirectangular convention)"],
                   "sky_sun_direction_blender": sun,
                   "sky_sun_direction_gltf": (sun[0], sun[2], -sun[1])}


def scene_foliage(out):
    """Leaf cards with an alpha-clipped texture (glTF alphaMode MASK) and a half-transparent
    tinted pane (alphaMode BLEND) on a lawn before a white wall, under a 3 W/m^2 sun lamp."""
    scene = reset()
    lawn = material("Lawn", (0.25, 0.35, 0.12), roughness=0.9)
    plane(lawn, (0, 0, 0), (8, 8), (0, 0, 1), "Lawn")
    plane(material("WhiteWall", (0.8, 0.8, 0.78), roughness=0.9), (0, 2.0, 1.5), (8, 3), (0, -1, 0), "Wall")
    leaf_img = packed_image("leaves", leaf_texture())
    leaf = material("Leaf", roughness=0.6)
    nt = leaf.node_tree
    bsdf = nt.nodes["Principled BSDF"]
    tex = image_node(leaf, leaf_img)
    nt.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    # Alpha clip as Blender 4.2+ documents it for glTF: Alpha -> Math Round -> Alpha.
    rnd = nt.nodes.new("ShaderNodeMath")
    rnd.operation = "ROUND"
    nt.links.new(tex.outputs["Alpha"], rnd.inputs[0])
    nt.links.new(rnd.outputs["Value"], bsdf.inputs["Alpha"])
    rng = np.random.default_rng(3)
    for i in range(14):
        a = 2 * math.pi * i / 14 + rng.uniform(-0.2, 0.2)
        r = rng.uniform(0.15, 0.55)
        loc = (-0.6 + r * math.cos(a), 0.6 + r * math.sin(a) * 0.7, rng.uniform(0.35, 1.35))
        rot = (rng.uniform(0.6, 1.5), rng.uniform(-0.5, 0.5), a + math.pi / 2)
        add("plane", leaf, location=loc, rotation=rot, name="LeafCard%d" % i, size=0.7)
    add("cylinder", material("Stem", (0.25, 0.16, 0.08), roughness=0.8), location=(-0.6, 0.6, 0.45),
        name="Stem", radius=0.04, depth=0.9, vertices=12)
    pane = material("TintedPane", (0.9, 0.3, 0.2), roughness=0.4, Alpha=0.5)
    add("plane", pane, location=(1.0, 0.2, 0.6), rotation=(math.pi / 2, 0, -0.4), name="TintedPane", size=1.0)
    add("cube", material("Block", (0.7, 0.7, 0.7), roughness=0.7), location=(1.3, 0.9, 0.25), name="Block", size=0.5)
    lamp("SUN", "Sun", (0, 0, 5), 3.0, target=(-1.2, 2.0, 0.0))
    camera((0.1, -2.7, 1.3), (-0.1, 0.7, 0.6), 50.0)
    return scene, {"size": 256, "gbgi_options": [],
                   "needs": ["photometric light units (sun in lux)", "alphaMode MASK", "alphaMode BLEND",
                             "textures"]}


def scene_clearcoat(out):
    """Car paint: clearcoated spheres (coat roughness 0.03 and 0.2, over a red base, a black
    base and a blue metallic flake base) beside an uncoated red control sphere, on a grey floor
    before a grey backdrop, lit by an emissive soft box and two point lights (60 W and 30 W)."""
    scene = reset()
    grey = material("Backdrop", (0.5, 0.5, 0.5), roughness=0.8)
    plane(grey, (0, 0, 0), (10, 10), (0, 0, 1), "Floor")
    plane(grey, (0, 2.0, 2.5), (10, 5), (0, -1, 0), "Backdrop")
    spheres = (
        ("RedUncoated", dict(base=(0.6, 0.03, 0.03), roughness=0.45)),
        ("RedCoated", dict(base=(0.6, 0.03, 0.03), roughness=0.45, Coat_Weight=1.0, Coat_Roughness=0.05)),
        ("BlackCoated", dict(base=(0.02, 0.02, 0.02), roughness=0.5, Coat_Weight=1.0, Coat_Roughness=0.2)),
        ("BlueFlake", dict(base=(0.1, 0.25, 0.7), metallic=1.0, roughness=0.45, Coat_Weight=1.0,
                           Coat_Roughness=0.05)),
    )
    for i, (name, kw) in enumerate(spheres):
        add("uv_sphere", material(name, **kw), location=(-1.5 + i, 0.3, 0.42), smooth=True, name=name,
            radius=0.42, segments=64, ring_count=32)
    box = material("SoftBox", (0.0, 0.0, 0.0), roughness=1.0, Emission_Color=(1.0, 1.0, 1.0), Emission_Strength=4.0)
    sb = plane(box, (0.0, -1.2, 3.0), (2.5, 1.2), (0, 0, -1), "SoftBox")
    sb.rotation_euler = (math.pi + 0.5, 0, 0)
    lamp("POINT", "Key60W", (-2.2, -1.5, 1.8), 60.0)
    lamp("POINT", "Rim30W", (2.0, 1.2, 2.2), 30.0, color=(0.8, 0.9, 1.0))
    camera((0.0, -3.8, 1.3), (0.0, 0.3, 0.4), 45.0)
    return scene, {"size": 256, "gbgi_options": [],
                   "needs": ["photometric light units", "KHR_materials_clearcoat"]}


def scene_uvsets(out):
    """Texture plumbing: a floor whose checker is tiled and turned by a Mapping node
    (KHR_texture_transform), a wall poster textured through a second UV map (TEXCOORD_1) and
    a cube coloured by a colour attribute (COLOR_0), lit by an emissive panel and a 40 W point."""
    scene = reset()
    checker = packed_image("checker", checker_texture())
    floor = textured_material("TiledFloor", checker, roughness=0.7,
                              mapping=((0.1, 0.2, 0.0), (0.0, 0.0, math.radians(20.0)), (6.0, 6.0, 1.0)),
                              interpolation="Closest")
    plane(floor, (0, 0, 0), (6, 6), (0, 0, 1), "Floor")
    wall = material("Wall", (0.7, 0.7, 0.7), roughness=0.9)
    plane(wall, (0, 1.5, 1.5), (6, 3), (0, -1, 0), "BackWall")
    plane(wall, (-2.0, 0, 1.5), (3, 6), (1, 0, 0), "LeftWall")
    poster = plane(textured_material("Poster", packed_image("poster", poster_texture()), roughness=0.8,
                                     uv_map="Decal"), (0.3, 1.49, 1.3), (1.6, 1.2), (0, -1, 0), "Poster")
    # The second UV map shows the middle of the image only (a user's "decal" unwrap).
    mesh = poster.data
    decal = mesh.uv_layers.new(name="Decal")
    first = mesh.uv_layers[0].data
    for i, d in enumerate(decal.data):
        u, v = first[i].uv
        d.uv = (0.25 + 0.5 * u, 0.2 + 0.6 * v)
    mesh.uv_layers[0].active_render = True
    cube = add("cube", None, location=(-0.6, 0.3, 0.45), rotation=(0, 0, 0.5), name="PaintedCube", size=0.9)
    attr = cube.data.color_attributes.new("Col", "FLOAT_COLOR", "POINT")
    for i, v in enumerate(cube.data.vertices):
        x, y, z = (c > 0 for c in v.co)
        attr.data[i].color = (0.15 + 0.7 * x, 0.15 + 0.7 * y, 0.15 + 0.7 * z, 1.0)
    painted = material("VertexPaint", roughness=0.6)
    nt = painted.node_tree
    col = nt.nodes.new("ShaderNodeVertexColor")
    col.layer_name = "Col"
    nt.links.new(col.outputs["Color"], nt.nodes["Principled BSDF"].inputs["Base Color"])
    cube.data.materials.append(painted)
    add("uv_sphere", material("Ball", (0.8, 0.8, 0.8), roughness=0.3), location=(1.0, -0.2, 0.4), smooth=True,
        name="Ball", radius=0.4, segments=48, ring_count=24)
    panel = material("Panel", (0.0, 0.0, 0.0), roughness=1.0, Emission_Color=(1.0, 1.0, 1.0), Emission_Strength=5.0)
    plane(panel, (0.5, -0.5, 2.8), (1.0, 1.0), (0, 0, -1), "Panel")
    lamp("POINT", "Point40W", (-1.2, -1.0, 1.9), 40.0)
    camera((0.9, -3.4, 1.7), (0.0, 0.6, 0.7), 55.0)
    return scene, {"size": 256, "gbgi_options": [],
                   "needs": ["photometric light units", "KHR_texture_transform", "TEXCOORD_1", "COLOR_0",
                             "nearest texture filtering"]}


def scene_spots(out):
    """Two 100 W spots on a floor before a wall, one with Blender's default blend 0.15 (a soft
    edge), one with blend 0 (a hard edge): the penumbra the exporter writes as glTF's inner cone
    angle, spot_size / 2 x (1 - blend), is not the one Cycles draws."""
    scene = reset()
    white = material("White", (0.7, 0.7, 0.7), roughness=0.9)
    plane(white, (0, 0, 0), (8, 8), (0, 0, 1), "Floor")
    plane(white, (0, 2.5, 2.0), (8, 4), (0, -1, 0), "Wall")
    lamp("SPOT", "SoftSpot", (-1.0, -0.5, 2.5), 100.0, target=(-1.0, 0.2, 0.0), spot_size=math.radians(45.0),
         spot_blend=0.15)
    lamp("SPOT", "HardSpot", (1.0, -0.5, 2.5), 100.0, target=(1.0, 0.2, 0.0), spot_size=math.radians(45.0),
         spot_blend=0.0)
    camera((0.0, -3.5, 3.0), (0.0, 0.3, 0.3), 55.0)
    return scene, {"size": 256, "gbgi_options": [],
                   "needs": ["photometric light units", "Blender's spot falloff (for the soft spot)"]}


SCENES = {"room": scene_room, "sky": scene_sky, "foliage": scene_foliage, "clearcoat": scene_clearcoat,
          "uvsets": scene_uvsets, "spots": scene_spots}


# --- Export and render --------------------------------------------------------------------------

# Cycles set up to compute what gbgi computes (shared/DEPENDENCIES.md): no denoiser, no
# adaptive sampling, no clamping, no glossy blur, caustics on, a 1-pixel box filter, no
# probabilistic light culling, and bounce limits that match gbgi's default max depth.
CYCLES_FAIR = {
    "device": "CPU", "use_animated_seed": False, "use_adaptive_sampling": False, "use_denoising": False,
    "sample_clamp_direct": 0.0, "sample_clamp_indirect": 0.0, "blur_glossy": 0.0,
    "caustics_reflective": True, "caustics_refractive": True, "pixel_filter_type": "BOX", "filter_width": 1.0,
    "light_sampling_threshold": 0.0, "max_bounces": GBGI_MAX_DEPTH - 2, "diffuse_bounces": GBGI_MAX_DEPTH - 2,
    "glossy_bounces": GBGI_MAX_DEPTH - 2, "transmission_bounces": GBGI_MAX_DEPTH - 2,
    "volume_bounces": GBGI_MAX_DEPTH - 2, "transparent_max_bounces": 64, "min_light_bounces": 0,
    "min_transparent_bounces": 0,
}


def fair_cycles(scene, size, spp, seed, threads):
    """Sets scene up for a fair Cycles reference (CYCLES_FAIR) of size x size pixels, written
    as a linear 32-bit float EXR."""
    scene.render.engine = "CYCLES"
    for key, value in CYCLES_FAIR.items():
        setattr(scene.cycles, key, value)
    scene.cycles.samples = spp
    scene.cycles.seed = seed
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    scene.render.resolution_x = size
    scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    im = scene.render.image_settings
    im.file_format = "OPEN_EXR"
    im.color_mode = "RGB"
    im.color_depth = "32"
    im.exr_codec = "ZIP"


def export_glb(path):
    bpy.ops.export_scene.gltf(filepath=path, export_format="GLB", export_yup=True, export_cameras=True,
                              export_lights=True, export_apply=True)


def read_exr(path):
    """An EXR as a (h, w, 3) float64 array, top row first (Blender's reader)."""
    img = bpy.data.images.load(path, check_existing=False)
    w, h = img.size
    buf = np.empty(w * h * img.channels, np.float32)
    img.pixels.foreach_get(buf)
    ch = img.channels
    bpy.data.images.remove(img)
    return buf.reshape(h, w, ch)[::-1, :, :3].astype(np.float64)


def write_exr(scene, path, rgb):
    """Writes (h, w, 3) linear RGB as a 32-bit float EXR through Blender's image writer."""
    h, w, _ = rgb.shape
    img = bpy.data.images.new("out", w, h, alpha=True, float_buffer=True)
    rgba = np.dstack([rgb, np.ones((h, w))])[::-1]
    img.pixels.foreach_set(np.ascontiguousarray(rgba, dtype=np.float32).ravel())
    tmp = path + ".tmp.exr"
    img.save_render(tmp, scene=scene)
    bpy.data.images.remove(img)
    back = read_exr(tmp)
    if not np.allclose(back, rgb, rtol=1e-6, atol=1e-7):
        raise RuntimeError("%s: the written EXR does not read back as the image" % path)
    os.replace(tmp, path)


def relmse(a, ref):
    """gbgi compare's relMSE: mean over pixels and channels of (a - ref)^2 / (ref^2 + 0.01)."""
    return float(np.mean((a - ref) ** 2 / (ref ** 2 + 0.01)))


def block_means(img, n=16):
    h, w, _ = img.shape
    return img[:h - h % n, :w - w % n].mean(axis=2).reshape(h // n, n, w // n, n).mean(axis=(1, 3))


def render_reference(scene, name, out, size, spp, seeds, threads):
    runs, seconds = [], []
    for k in range(seeds):
        fair_cycles(scene, size, spp, k + 1, threads)
        path = os.path.join(out, "%s.seed%d.exr" % (name, k + 1))
        scene.render.filepath = path
        t0 = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        seconds.append(time.perf_counter() - t0)
        runs.append(read_exr(path))
        os.remove(path)
        print("%s: seed %d, %d spp, %.1f s" % (name, k + 1, spp, seconds[-1]), flush=True)
    ref = sum(runs) / len(runs)
    write_exr(scene, os.path.join(out, name + ".ref.exr"), ref)
    info = {"spp_per_seed": spp, "seeds": seeds, "spp": spp * seeds, "seconds": seconds, "threads": threads,
            "mean": float(ref.mean())}
    if seeds >= 2:
        a, b = runs[0], runs[1]
        bm_a, bm_b = block_means(a), block_means(b)
        ok = (bm_a + bm_b) > 0.04 * ref.mean()
        # The reference is the mean of the seeds: with two, its error is about |a - b| / 2 per
        # pixel, and its block error about |a - b| / (a + b).
        block_err = np.abs(bm_a - bm_b)[ok] / (bm_a + bm_b)[ok]
        info.update({"relmse_seed1_vs_seed2": relmse(a, b),
                     "reference_relmse_estimate": relmse(a, b) / 4.0 if seeds == 2 else None,
                     "reference_block_error_max": float(block_err.max()),
                     "reference_block_error_p90": float(np.percentile(block_err, 90))})
    return info


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--out", default=os.path.join(ROOT, "scenes", "blender"))
    ap.add_argument("--blend-dir", default=os.path.join(ROOT, "build", "blender"))
    ap.add_argument("--spp", type=int, default=512, help="Cycles samples per pixel per seed")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--size", type=int, default=0, help="override the scene's image size")
    ap.add_argument("--no-render", action="store_true")
    args = ap.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else None)
    os.makedirs(args.out, exist_ok=True)
    os.makedirs(args.blend_dir, exist_ok=True)
    for name in args.scenes.split(","):
        if name not in SCENES:
            raise SystemExit("blender_scenes.py: unknown scene %r (known: %s)" % (name, ", ".join(SCENES)))
        scene, meta = SCENES[name](args.out)
        size = args.size or meta["size"]
        fair_cycles(scene, size, args.spp, 1, args.threads)
        bpy.ops.wm.save_as_mainfile(filepath=os.path.join(args.blend_dir, name + ".blend"), compress=True)
        glb = os.path.join(args.out, name + ".glb")
        export_glb(glb)
        meta.update({"blender": bpy.app.version_string, "glb_bytes": os.path.getsize(glb), "width": size,
                     "height": size, "cycles_max_bounces": GBGI_MAX_DEPTH - 2, "gbgi_max_depth": GBGI_MAX_DEPTH})
        print("%s: %s (%d bytes)" % (name, glb, meta["glb_bytes"]), flush=True)
        json_path = os.path.join(args.out, name + ".ref.json")
        if not args.no_render:
            meta["reference"] = render_reference(scene, name, args.out, size, args.spp, args.seeds, args.threads)
        elif os.path.exists(json_path):
            with open(json_path) as f:
                old = json.load(f)
            if "reference" in old:
                meta["reference"] = old["reference"]
        with open(json_path + ".tmp", "w") as f:
            json.dump(meta, f, indent=1, sort_keys=True)
            f.write("\n")
        os.replace(json_path + ".tmp", json_path)


if __name__ == "__main__":
    main()
