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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="bench-heldout/scenes")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    for s in (glossy_floor(), many_lights(), metal_room("metal_room_r6", 0.6), metal_room("metal_room_r8", 0.8),
              metal_room("metal_room_r10", 1.0), bumpy_sphere_light(), covered_light(),
              outdoor_sky(), tv_screen()):
        s.extras = {"width": 128, "height": 128}
        print(s.write(args.out))


if __name__ == "__main__":
    main()
