#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Writes scenes that the convergence suite does not hold, for checks that the suite's tuning
did not overfit it (README, "Held-out check").

python3 tools/make_heldout_scenes.py [--out DIR] (default bench-heldout/scenes). Standard library
only, deterministic, MIT; built with tools/make_scenes.py's scene builder.
"""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_scenes as M  # noqa: E402


def glossy_floor():
    s = M.Scene("glossy_floor", "Cornell room with a glossy dielectric floor (roughness 0.08) and a metal ball")
    w = s.material("white", M.diffuse(M.WHITE))
    s.room({"floor": s.material("floor", M.plastic((0.6, 0.6, 0.6), 0.08)), "ceiling": w, "back": w,
            "left": s.material("left", M.diffuse(M.RED)), "right": s.material("right", M.diffuse(M.GREEN))},
           (0, 0, 0), (1, 1, 1))
    s.light_quad("light", (0.5, 0.999, 0.5), 0.25, 0.25, (0, -1, 0), M.WARM, 17.0)
    s.box(w, (0.33, 0.3, 0.38), (0.28, 0.6, 0.28), 18)
    s.sphere(s.material("ball", M.metal((0.9, 0.9, 0.92), 0.2)), (0.7, 0.15, 0.65), 0.15)
    s.look((0.5, 0.5, 2.3), (0.5, 0.5, 0.0), 36.0)
    return s


def many_lights():
    s = M.Scene("many_lights", "Cornell room lit by 16 small coloured lights on the ceiling")
    w = M.cornell_room(s, light=False)
    cols = [(1, 0.3, 0.2), (0.3, 1, 0.3), (0.3, 0.4, 1), (1, 1, 0.8)]
    for k in range(16):
        i, j = divmod(k, 4)
        s.light_quad("l%d" % k, (0.2 + 0.2 * i, 0.999, 0.2 + 0.2 * j), 0.04, 0.04, (0, -1, 0), cols[k % 4],
                     17.0 * (0.25 / 0.04) ** 2 / 16)
    s.box(w, (0.33, 0.3, 0.38), (0.28, 0.6, 0.28), 18)
    s.box(w, (0.68, 0.15, 0.66), (0.28, 0.3, 0.28), -17)
    return s


def metal_room(name, rough):
    s = M.Scene(name, "room of metal walls and floor of roughness %g, white ceiling and block" % rough)
    return M.metal_walls_room(s, (rough,) * 4, ("mf", "mc", "mb", "ml", "mr", "white"))


def bumpy_sphere_light():
    s = M.Scene("bumpy_sphere_light", "normal-mapped floor and back wall, a plastic block, lit by an emissive sphere")

    def bump(x, y, n=128, f=8, a=0.35):
        u, v = 2 * math.pi * f * x / n, 2 * math.pi * f * y / n
        dx, dy = a * math.cos(u) * math.sin(v), a * math.sin(u) * math.cos(v)
        length = math.sqrt(dx * dx + dy * dy + 1)
        return tuple(int(round((c / length * 0.5 + 0.5) * 255)) for c in (-dx, -dy, 1.0))

    nt = s.texture_png(M.png_bytes(128, 128, bump))
    tiles = s.material("tiles", {"pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.65, 0.6, 1], "metallicFactor": 0.0,
                                                          "roughnessFactor": 1.0},
                                 "normalTexture": {"index": nt}})
    w = s.material("white", M.diffuse(M.WHITE))
    s.room({"ceiling": w, "left": s.material("left", M.diffuse(M.RED)), "right": s.material("right", M.diffuse(M.GREEN))},
           (0, 0, 0), (1, 1, 1))
    s.quad(tiles, (0, 0, 0), (1, 0, 0), (0, 0, 1), (0, 1, 0), uv_scale=(3, 3))
    s.quad(tiles, (0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), uv_scale=(3, 3))
    bulb = s.material("bulb", {"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0,
                                                        "roughnessFactor": 1.0},
                               "emissiveFactor": [1.0, 0.85, 0.6],
                               "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 30.0},
                                              "KHR_materials_specular": {"specularFactor": 0.0}}})
    s.sphere(bulb, (0.5, 0.82, 0.5), 0.06)
    s.box(s.material("block", M.plastic((0.2, 0.35, 0.6), 0.4)), (0.35, 0.2, 0.45), (0.25, 0.4, 0.25), 25)
    s.look((0.5, 0.5, 2.3), (0.5, 0.45, 0.0), 36.0)
    return s


def covered_light():
    s = M.Scene("covered_light", "Cornell room whose ceiling light sits behind a thin (thin-walled) glass pane")
    w = M.cornell_room(s)
    pane = s.material("pane", {"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0,
                                                        "roughnessFactor": 0.0},
                               "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                                              "KHR_materials_ior": {"ior": 1.5}}})
    s.quad(pane, (0.3, 0.95, 0.3), (0.4, 0, 0), (0, 0, 0.4), (0, -1, 0))
    s.box(w, (0.33, 0.3, 0.38), (0.28, 0.6, 0.28), 18)
    s.box(w, (0.68, 0.15, 0.66), (0.28, 0.3, 0.28), -17)
    return s


def outdoor_sky():
    s = M.Scene("outdoor_sky", "ground, two boxes and a pillar under an emissive sky dome (double-sided, base black)")
    s.quad(s.material("ground", M.diffuse((0.4, 0.38, 0.35))), (-20, 0, -20), (40, 0, 0), (0, 0, 40), (0, 1, 0))
    sky = s.material("sky", {"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0,
                                                      "roughnessFactor": 1.0},
                             "emissiveFactor": [0.5, 0.7, 1.0], "doubleSided": True,
                             "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}})
    s.sphere(sky, (0, 0, 0), 30.0, 32, 16)
    w = s.material("white", M.diffuse(M.WHITE))
    s.box(w, (0, 0.5, 0), (1, 1, 1), 30)
    s.box(s.material("red", M.diffuse(M.RED)), (1.6, 0.3, 0.8), (0.6, 0.6, 0.6), -10)
    s.box(w, (-1.2, 1.0, 0.5), (0.2, 2.0, 0.2), 0)
    s.look((0.5, 1.6, 5.0), (0.2, 0.5, 0.0), 45.0)
    return s


def tv_screen():
    s = M.Scene("tv_screen", "Cornell room lit only by a textured emissive screen on the back wall")
    w = M.cornell_room(s, light=False)
    t = s.texture_png(M.png_bytes(64, 64, lambda x, y: (255, 60, 40) if (x // 8 + y // 8) % 2 else (40, 120, 255)))
    screen = s.material("screen", {"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0,
                                                            "roughnessFactor": 1.0},
                                   "emissiveFactor": [1, 1, 1], "emissiveTexture": {"index": t},
                                   "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 8.0},
                                                  "KHR_materials_specular": {"specularFactor": 0.0}}})
    s.quad(screen, (0.25, 0.35, 0.01), (0.5, 0, 0), (0, 0.3, 0), (0, 0, 1))
    s.box(w, (0.68, 0.15, 0.66), (0.28, 0.3, 0.28), -17)
    return s


def mirror_sphere_room():
    s = M.Scene("mirror_sphere_room", "room with a mirror sphere and a framed mirror on the left wall, orange and blue walls")
    w = s.material("white", M.diffuse(M.WHITE))
    s.room({"floor": w, "ceiling": w, "back": w, "left": s.material("orange", M.diffuse((0.8, 0.4, 0.1))),
            "right": s.material("blue", M.diffuse(M.BLUE))}, (0, 0, 0), (1, 1, 1))
    mirror = s.material("mirror", M.metal((0.95, 0.95, 0.95), 0.0))
    s.quad(mirror, (0.002, 0.2, 0.15), (0, 0.6, 0), (0, 0, 0.6), (1, 0, 0))
    s.sphere(mirror, (0.68, 0.18, 0.55), 0.18, 64, 32)
    s.light_quad("light", (0.35, 0.999, 0.6), 0.2, 0.2, (0, -1, 0), M.WARM, 22.0)
    s.box(w, (0.25, 0.15, 0.6), (0.2, 0.3, 0.2), 35)
    s.look((0.55, 0.55, 2.2), (0.45, 0.4, 0.0), 38.0)
    return s


def glass_on_table():
    s = M.Scene("glass_on_table", "solid glass ball and glass slab on a table, lit by a wall lamp: caustics, shadows through glass")
    w = M.cornell_room(s, light=False, left=(0.7, 0.7, 0.7), right=(0.2, 0.5, 0.3))
    s.light_quad("lamp", (0.999, 0.7, 0.5), 0.15, 0.15, (-1, 0, 0), M.WARM, 40.0)
    s.box(s.material("table", M.plastic((0.45, 0.28, 0.15), 0.3)), (0.5, 0.3, 0.5), (0.7, 0.04, 0.5))
    for x in (0.2, 0.8):
        for z in (0.3, 0.7):
            s.box(w, (x, 0.14, z), (0.04, 0.28, 0.04))
    g = s.material("glass", M.glass(1.5))
    s.sphere(g, (0.4, 0.42, 0.5), 0.1, 64, 32)
    s.box(g, (0.65, 0.37, 0.45), (0.12, 0.1, 0.2), 20)
    return s


def uplight_room():
    s = M.Scene("uplight_room", "indirect only: a floor lamp faces the ceiling from behind a low wall, the room sees only its bounce")
    w = M.cornell_room(s, light=False)
    s.light_quad("uplight", (0.5, 0.011, 0.15), 0.5, 0.1, (0, 1, 0), (1.0, 0.9, 0.75), 30.0)
    s.box(w, (0.5, 0.06, 0.22), (0.6, 0.12, 0.02))
    s.box(s.material("chair", M.diffuse((0.3, 0.35, 0.6))), (0.3, 0.2, 0.65), (0.2, 0.4, 0.2), 15)
    s.sphere(w, (0.72, 0.14, 0.6), 0.14)
    return s


def point_lamp_hall():
    s = M.Scene("point_lamp_hall", "6 m hall with five boxes lit by one point light (KHR_lights_punctual): small light, large scale")
    w = s.material("white", M.diffuse(M.WHITE))
    s.room({"floor": s.material("floor", M.diffuse((0.5, 0.45, 0.4))), "ceiling": w, "back": w, "front": w,
            "left": s.material("left", M.diffuse((0.6, 0.3, 0.2))), "right": w}, (0, 0, 0), (6, 3, 6))
    cols = [(0.7, 0.2, 0.2), (0.2, 0.6, 0.3), (0.2, 0.3, 0.7), M.WHITE, (0.8, 0.7, 0.2)]
    for k in range(5):
        s.box(s.material("box%d" % k, M.diffuse(cols[k])), (1 + 1.0 * k, 0.4 + 0.1 * k, 1.5 + 0.6 * (k % 3)),
              (0.6, 0.8 + 0.2 * k, 0.6), 20 * k)
    s.punctual({"type": "point", "color": [1.0, 0.9, 0.75], "intensity": M.candela(8.0)}, (2.5, 2.6, 3.0))
    s.look((3.0, 1.6, 5.9), (3.0, 0.9, 0.0), 60.0)
    return s


def panel_glossy():
    s = M.Scene("panel_glossy", "large ceiling panel over a glossy plastic floor (roughness 0.25) with plastic and metal balls")
    w = M.cornell_room(s, light=False)
    s.light_quad("panel", (0.5, 0.999, 0.5), 0.7, 0.5, (0, -1, 0), (1.0, 0.95, 0.9), 3.0)
    s.quad(s.material("floor", M.plastic((0.3, 0.3, 0.35), 0.25)), (0, 0.001, 0), (1, 0, 0), (0, 0, 1), (0, 1, 0))
    s.sphere(s.material("ball_a", M.plastic((0.8, 0.3, 0.1), 0.15)), (0.3, 0.15, 0.5), 0.15)
    s.sphere(s.material("ball_b", M.metal((0.9, 0.85, 0.7), 0.35)), (0.7, 0.15, 0.45), 0.15)
    del w
    return s


def stairs():
    s = M.Scene("stairs", "diffuse staircase of twelve steps lit by a lamp on the side wall: many edges and occluders")
    w = M.cornell_room(s, light=False, left=(0.6, 0.6, 0.6), right=(0.5, 0.4, 0.3))
    st = s.material("steps", M.diffuse((0.7, 0.65, 0.6)))
    for k in range(12):
        h = 0.06 * (k + 1)
        s.box(st, (0.55, h / 2, 0.9 - 0.07 * k - 0.035), (0.7, h, 0.07))
    s.light_quad("lamp", (0.001, 0.85, 0.3), 0.15, 0.3, (1, 0, 0), M.WARM, 30.0)
    s.look((0.5, 0.6, 2.3), (0.5, 0.4, 0.0), 36.0)
    del w
    return s


def two_rooms():
    s = M.Scene("two_rooms", "two rooms joined by a door: the lamp is in the far room, the camera's room is lit through the door")
    w = s.material("white", M.diffuse(M.WHITE))
    s.room({"floor": s.material("floor", M.diffuse((0.55, 0.5, 0.45))), "ceiling": w, "back": w, "front": w,
            "left": s.material("left", M.diffuse(M.RED)), "right": s.material("right", M.diffuse(M.GREEN))},
           (0, 0, 0), (2, 1, 2))
    # dividing wall at z = 1 with a door x 0.8..1.2, y 0..0.7 (two-sided: both faces block)
    F = (0, 0, 1)
    s.quad(w, (0, 0, 1), (0.8, 0, 0), (0, 1, 0), F)
    s.quad(w, (1.2, 0, 1), (0.8, 0, 0), (0, 1, 0), F)
    s.quad(w, (0.8, 0.7, 1), (0.4, 0, 0), (0, 0.3, 0), F)
    s.light_quad("lamp", (0.5, 0.999, 0.4), 0.3, 0.3, (0, -1, 0), M.WARM, 20.0)
    s.box(s.material("cabinet", M.diffuse((0.3, 0.4, 0.6))), (1.6, 0.3, 1.5), (0.4, 0.6, 0.4), 10)
    s.look((1.5, 0.5, 1.95), (0.9, 0.35, 0.9), 60.0)
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="bench-heldout/scenes")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    for s in (glossy_floor(), many_lights(), metal_room("metal_room_r6", 0.6), metal_room("metal_room_r8", 0.8),
              metal_room("metal_room_r10", 1.0), bumpy_sphere_light(), covered_light(),
              outdoor_sky(), tv_screen(), mirror_sphere_room(), glass_on_table(), uplight_room(),
              point_lamp_hall(), panel_glossy(), stairs(), two_rooms()):
        s.extras = {"width": 128, "height": 128}
        print(s.write(args.out))


if __name__ == "__main__":
    main()
