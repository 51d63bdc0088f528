# SPDX-License-Identifier: MIT
"""Renders the Blender scenes (scenes/blender/NAME.glb) with gbgi and compares each image with
its Cycles reference (NAME.ref.exr, made by tools/blender_scenes.py); writes a markdown table.

    /work/venv-bpy/bin/python tools/compare_cycles.py [--scenes room,sky,...] [--modes pt,gbgi]
        [--spp 256 | --time SECONDS] [--seed 0] [--threads N] [--gbgi build/gbgi]
        [--divide-lamps 683] [--work DIR] [--md TABLE.md] [--png] [-- EXTRA GBGI OPTIONS]

Runs with the Python of the venv that holds Blender's `bpy` (its EXR reader and numpy are
used). Each scene is rendered at its reference's size with the options its NAME.ref.json lists
(e.g. --env for the sky scene), then measured against the reference:

- mean: the image mean over pixels and the three channels (as `gbgi compare` computes it), and
  its ratio gbgi / Cycles;
- blocks: the image cut into 16x16-pixel blocks, each block's mean over its pixels and the
  three channels; a block's error is |block_gbgi / block_cycles - 1|; blocks whose reference
  mean is below 2% of the reference's image mean are skipped (their count is reported);
- relMSE: `gbgi compare`'s, mean of (a - ref)^2 / (ref^2 + 0.01) over pixels and channels.

The goal of issue 22 is a mean within 2%, 90% of the blocks within 5% and none beyond 15%.
--divide-lamps K writes a copy of each .glb (in --work) whose KHR_lights_punctual intensities
are divided by K: Blender writes the glTF spec's candela and lux (W x 683 / 4pi, W/m^2 x 683),
and a gbgi that reads them as W/sr and W/m^2 needs K = 683.
"""
import argparse
import json
import os
import struct
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import blender_scenes as BS  # noqa: E402  (imports bpy: its EXR reader)

ROOT = BS.ROOT
BLOCK = 16
SKIP_FRACTION = 0.02
GOAL_MEAN, GOAL_BLOCK, GOAL_SHARE, GOAL_WORST = 0.02, 0.05, 0.90, 0.15


def glb_read(path):
    """(json dict, bin chunk bytes or None) of a GLB file."""
    with open(path, "rb") as f:
        data = f.read()
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != 0x46546C67 or version != 2 or length != len(data):
        raise SystemExit("%s: not a GLB 2.0 file" % path)
    n, kind = struct.unpack_from("<II", data, 12)
    if kind != 0x4E4F534A:
        raise SystemExit("%s: the first chunk is not JSON" % path)
    doc = json.loads(data[20:20 + n])
    rest = data[20 + n:]
    binary = None
    if len(rest) >= 8:
        m, kind = struct.unpack_from("<II", rest, 0)
        if kind == 0x004E4942:
            binary = rest[8:8 + m]
    return doc, binary


def glb_write(path, doc, binary):
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    out = struct.pack("<II", len(text), 0x4E4F534A) + text
    if binary is not None:
        binary = binary + b"\0" * (-len(binary) % 4)
        out += struct.pack("<II", len(binary), 0x004E4942) + binary
    with open(path + ".tmp", "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + len(out)) + out)
    os.replace(path + ".tmp", path)


def divided_lamps_copy(glb, out, k):
    """A copy of glb whose punctual lights are k times weaker; returns the lights changed."""
    doc, binary = glb_read(glb)
    lights = doc.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    for light in lights:
        light["intensity"] = light.get("intensity", 1.0) / k
    glb_write(out, doc, binary)
    return len(lights)


def block_errors(img, ref):
    """Relative errors of the blocks whose reference mean is at least SKIP_FRACTION of the
    reference's image mean, their (row, column) indices, and the number skipped."""
    bi, br = BS.block_means(img, BLOCK), BS.block_means(ref, BLOCK)
    keep = br >= SKIP_FRACTION * ref.mean()
    err = np.abs(bi / np.where(keep, br, 1.0) - 1.0)
    idx = np.argwhere(keep)
    return err[keep], idx, int((~keep).sum())


def measure(img, ref):
    err, idx, skipped = block_errors(img, ref)
    worst = int(np.argmax(err)) if err.size else 0
    m = {"mean": float(img.mean()), "mean_ref": float(ref.mean()), "ratio": float(img.mean() / ref.mean()),
         "relmse": BS.relmse(img, ref), "blocks": int(err.size), "skipped": skipped,
         "within": float(np.mean(err <= GOAL_BLOCK)) if err.size else 0.0,
         "worst": float(err[worst]) if err.size else 0.0,
         "worst_at": [int(idx[worst][1]) * BLOCK, int(idx[worst][0]) * BLOCK] if err.size else None}
    m["goal"] = (abs(m["ratio"] - 1.0) <= GOAL_MEAN and m["within"] >= GOAL_SHARE and m["worst"] <= GOAL_WORST)
    return m


def gbgi_compare_mean(gbgi, a, b):
    """gbgi compare's means of a and b: the same EXRs read by gbgi's own reader."""
    r = subprocess.run([gbgi, "compare", a, b, "--json"], capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError("gbgi compare %s %s failed: %s" % (a, b, r.stderr.strip()))
    j = json.loads(r.stdout)
    return j["mean_a"], j["mean_b"]


def render(args, meta, mode, glb, out, extra):
    size = (meta["width"], meta["height"])
    cmd = [args.gbgi, "render", glb, "-o", out, "--mode", mode, "--width", str(size[0]), "--height", str(size[1]),
           "--seed", str(args.seed), "--quiet", "--stats", out + ".json"]
    cmd += ["--time", str(args.time)] if args.time else ["--spp", str(args.spp)]
    if args.threads:
        cmd += ["--threads", str(args.threads)]
    cmd += [os.path.join(ROOT, o) if o.startswith("scenes/") else o for o in meta.get("gbgi_options", [])]
    cmd += extra
    r = subprocess.run(cmd, capture_output=True, text=True)
    return cmd, r


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        extra = argv[argv.index("--") + 1:]
        argv = argv[:argv.index("--")]
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default=",".join(BS.SCENES))
    ap.add_argument("--modes", default="pt,gbgi")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--time", type=float, default=0.0, help="seconds per render instead of --spp")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--gbgi", default=os.path.join(ROOT, "build", "gbgi"))
    ap.add_argument("--divide-lamps", type=float, default=0.0, metavar="K")
    ap.add_argument("--dir", default=os.path.join(ROOT, "scenes", "blender"), help="the scenes and references")
    ap.add_argument("--work", default="/tmp/gbgi-compare-cycles")
    ap.add_argument("--md", default="", help="also write the table to this file")
    ap.add_argument("--png", action="store_true", help="write WORK/NAME.png: Cycles | pt | gbgi, sRGB")
    args = ap.parse_args(argv)
    os.makedirs(args.work, exist_ok=True)
    rows, results = [], {}
    for name in args.scenes.split(","):
        ref_path = os.path.join(args.dir, name + ".ref.exr")
        with open(os.path.join(args.dir, name + ".ref.json")) as f:
            meta = json.load(f)
        ref = BS.read_exr(ref_path)
        glb = os.path.join(args.dir, name + ".glb")
        if args.divide_lamps:
            copy = os.path.join(args.work, "%s.lamps_div%g.glb" % (name, args.divide_lamps))
            divided_lamps_copy(glb, copy, args.divide_lamps)
            glb = copy
        images = [ref]
        for mode in args.modes.split(","):
            out = os.path.join(args.work, "%s.%s.exr" % (name, mode))
            cmd, r = render(args, meta, mode, glb, out, extra)
            key = "%s/%s" % (name, mode)
            if r.returncode:
                # gbgi's first line says what went wrong; a usage text follows it.
                msg = (r.stderr.strip().splitlines() or ["exit %d" % r.returncode])[0]
                results[key] = {"error": msg, "command": cmd}
                rows.append("| %s | %s | — | — | — | — | — | — | — | gbgi failed: %s |"
                            % (name, mode, msg.replace("|", "/")))
                print("%s: %s" % (key, msg), flush=True)
                continue
            img = BS.read_exr(out)
            images.append(img)
            m = measure(img, ref)
            with open(out + ".json") as f:
                stats = json.load(f)
            ga, gb = gbgi_compare_mean(args.gbgi, out, ref_path)
            # The two readers must agree on both files, or one of them misreads an EXR.
            if abs(gb / m["mean_ref"] - 1) > 1e-5 or abs(ga / m["mean"] - 1) > 1e-5:
                raise RuntimeError("%s: gbgi compare reads means %.7g, %.7g; Blender's reader %.7g, %.7g"
                                   % (key, ga, gb, m["mean"], m["mean_ref"]))
            m.update({"spp": stats.get("spp"), "seconds": stats.get("render_seconds", stats.get("seconds")),
                      "command": cmd})
            results[key] = m
            rows.append("| %s | %s | %s | %.1f | %.4f / %.4f | %.3f | %.1f%% of %d (%d skipped) "
                        "| %.1f%% at (%d, %d) | %.3g | %s |"
                        % (name, mode, m["spp"], m["seconds"], m["mean"], m["mean_ref"], m["ratio"],
                           100 * m["within"], m["blocks"], m["skipped"], 100 * m["worst"], m["worst_at"][0],
                           m["worst_at"][1], m["relmse"], "yes" if m["goal"] else "no"))
            print(rows[-1], flush=True)
        if args.png and len(images) > 1:
            write_png(os.path.join(args.work, name + ".png"), images)
    head = ["| scene | mode | spp | s | mean gbgi / Cycles | ratio | blocks within 5% | worst block (x, y px) "
            "| relMSE | goal |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    table = "\n".join(head + rows)
    print("\n" + table)
    with open(os.path.join(args.work, "results.json"), "w") as f:
        json.dump(results, f, indent=1)
    if args.md:
        with open(args.md, "w") as f:
            f.write(table + "\n")
    if any("error" in r for r in results.values()):
        return 1
    return 0


def write_png(path, images):
    """Side-by-side sRGB preview (clamped), through Blender's PNG writer."""
    import bpy
    row = np.concatenate(images, axis=1)
    srgb = np.where(row <= 0.0031308, 12.92 * row, 1.055 * np.power(np.clip(row, 0, None), 1 / 2.4) - 0.055)
    h, w, _ = row.shape
    img = bpy.data.images.new("preview", w, h, alpha=True)
    img.pixels.foreach_set(np.dstack([np.clip(srgb, 0, 1), np.ones((h, w))])[::-1].astype(np.float32).ravel())
    img.filepath_raw = path
    img.file_format = "PNG"
    img.save()
    bpy.data.images.remove(img)


if __name__ == "__main__":
    sys.exit(main())
