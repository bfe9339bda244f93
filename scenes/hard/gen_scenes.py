#!/usr/bin/env python3
"""Generates the hard-case scenes of this directory (scene format v0, scenes/README.md).

    python3 scenes/hard/gen_scenes.py      # rewrites scenes/hard/*.json

Every number is written with repr() so it reads back as the same f64 (the focal length
below is computed exactly as `tex_scene::Camera::focal`: `(h/2) / tan(fov_y.to_radians()/2)`).
tests/hard_cases.rs runs every *.json file of this directory.
"""

import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def focal(height, fov_deg=60.0):
    return (height / 2.0) / math.tan(math.radians(fov_deg) / 2.0)


def camera(w, h, fov=60.0):
    return {"width": w, "height": h, "fov_y_deg": fov}


def checker(lw, lh, cell, a, b):
    return {"checkerboard": {"log2_width": lw, "log2_height": lh, "cell": cell, "a": a, "b": b}}


def grid(lw, lh, cell):
    return {"labelled_grid": {"log2_width": lw, "log2_height": lh, "cell": cell,
                              "background": [200, 200, 160, 255], "line": [20, 20, 80, 255],
                              "text": [120, 20, 20, 255]}}


def plane(name, polygon, u, v, anchor, s, texture, wrap=("repeat", "repeat"), contour=False, blend=False):
    return {"name": name, "polygon": polygon, "u_axis": u, "v_axis": v, "anchor": anchor,
            "texels_per_unit": s, "texture": texture, "wrap": list(wrap), "contour": contour,
            "blend": blend}


def scene(cam, textures, planes, lod_mode="exact", lod_bias=0.0, background=(40, 60, 90, 255)):
    return {"version": 0, "camera": cam, "lod_mode": lod_mode, "lod_bias": lod_bias,
            "background": list(background), "textures": textures, "planes": planes}


def write(name, sc):
    path = os.path.join(HERE, name)
    with open(path, "w") as f:
        json.dump(sc, f, indent=1)
        f.write("\n")
    print(path)


def unit(v):
    n = math.sqrt(sum(c * c for c in v))
    return [c / n for c in v]


CHECK = checker(6, 6, 8, [230, 230, 230, 255], [30, 30, 30, 255])


def grazing(theta_deg, z0, z_near, z_far=1000.0, s=16.0):
    """Two planes whose normal makes `theta_deg` with the view direction +Z, both through
    (0, 0, z0): A tilted about the X axis (seen as a horizontal sliver, left half of the
    screen), B tilted about the Y axis (a vertical sliver, lower half)."""
    th = math.radians(theta_deg)
    cot = math.cos(th) / math.sin(th)
    # A: y = (z0 - z) cot(theta), x <= 0. Normal (0, sin, cos).
    ya = lambda z: (z0 - z) * cot
    poly_a = [[-1000.0, ya(z_near), z_near], [0.0, ya(z_near), z_near],
              [0.0, ya(z_far), z_far], [-1000.0, ya(z_far), z_far]]
    recede_a = unit([0.0, -math.cos(th), math.sin(th)])
    a = plane(f"A: normal at {theta_deg} deg to the view direction, tilted about X (horizontal sliver, "
              f"u across, v receding from z={z_near} to z={z_far}), checkerboard, repeat",
              poly_a, [1.0, 0.0, 0.0], recede_a, [0.0, 0.0, z0], s, "checker")
    # B: x = (z0 - z) cot(theta), y <= 0. Normal (sin, 0, cos).
    xb = lambda z: (z0 - z) * cot
    poly_b = [[xb(z_near), -1000.0, z_near], [xb(z_near), 0.0, z_near],
              [xb(z_far), 0.0, z_far], [xb(z_far), -1000.0, z_far]]
    recede_b = unit([-math.cos(th), 0.0, math.sin(th)])
    b = plane(f"B: normal at {theta_deg} deg to the view direction, tilted about Y (vertical sliver, "
              f"u receding, v down), checkerboard, repeat",
              poly_b, recede_b, [0.0, -1.0, 0.0], [0.0, 0.0, z0], s, "checker")
    return scene(camera(256, 192), {"checker": CHECK}, [a, b])


def horizon(lod_mode):
    w, h = 256, 192
    f = focal(h)
    z_h = 9.0e5
    # Floor y = -1 + k z, tilted so that the pixel row just below the horizon (ray y/z =
    # -0.5/f) meets it at z = z_h: W = f/z_h ~ 1.8e-4 there.
    k = 1.0 / z_h - 0.5 / f
    yz = lambda z: -1.0 + k * z
    zf = 1.0e6
    poly = [[-1.0e6, yz(0.5), 0.5], [1.0e6, yz(0.5), 0.5], [1.0e6, yz(zf), zf], [-1.0e6, yz(zf), zf]]
    p = plane(f"floor from z=0.5 to z=1e6, tilted (dy/dz = {k:.6g}) so that row {h // 2} meets it at "
              f"z = {z_h:g} (W = f/Z ~ {f / z_h:.2g}); {lod_mode} LOD; checkerboard 256, repeat",
              poly, [1.0, 0.0, 0.0], unit([0.0, k, 1.0]), [0.0, -1.0, 0.0], 16.0, "checker")
    tex = {"checker": checker(8, 8, 16, [230, 230, 230, 255], [30, 30, 30, 255])}
    return scene(camera(w, h), tex, [p], lod_mode=lod_mode)


def far_origin():
    w, h = 256, 192
    f = focal(h)
    z = 2.0
    s = f / z  # one texel per pixel at the screen centre: LOD 0 (exact form: 0 .. 0.93)
    y0, y1 = -1.2, 1.2
    rect = lambda x0, x1: [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]
    tex = {"grid": grid(8, 8, 32)}
    period = 256.0
    # The anchors carry a fraction of a texel (0.3, 0.7, ...) so that pixel centres fall
    # at arbitrary sub-texel positions, not on texel centres.
    p1 = plane("repeat, u = v ~ +2.56e6 texels (1e4 texture periods) from the anchor, LOD ~0",
               rect(-1.6, -0.5), [1.0, 0.0, 0.0], [0.0, -1.0, 0.0],
               [-(1.0e4 * period + 0.3) / s, (1.0e4 * period + 0.7) / s, z], s, "grid")
    p2 = plane("mirror, u = v ~ -5.12e6 texels (1e4 mirror periods of 512) from the anchor, LOD ~0",
               rect(-0.5, 0.5), [1.0, 0.0, 0.0], [0.0, -1.0, 0.0],
               [(1.0e4 * 2 * period - 0.2) / s, -(1.0e4 * 2 * period - 0.9) / s, z], s, "grid",
               wrap=("mirror", "mirror"))
    # Anchor at x = -9.6e5 (coordinates are limited to 1e6): u ~ 8e7 texels = 3.1e5 periods.
    p3 = plane("repeat, u ~ +8.0e7 texels (3.1e5 periods), v ~ -3.2e5 texels, LOD ~0",
               rect(0.5, 1.6), [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [-9.6e5, -3.2e5 / s, z], s, "grid")
    return scene(camera(w, h), tex, [p1, p2, p3])


def far_origin_clamp():
    w, h = 256, 192
    f = focal(h)
    z = 2.0
    s = f / z
    tex = {"grid": grid(8, 8, 32)}
    # Clamp planes are not re-anchored by the driver (no period): the pipeline divides the
    # full 2.56e6-texel coordinate.
    p = plane("clamp, u ~ -2.56e6 texels (1e4 texture widths) left of the texture, v inside; every u "
              "clamps to column 0, LOD ~0",
              [[-2, -1.2, z], [2, -1.2, z], [2, 1.2, z], [-2, 1.2, z]], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0],
              [1.0e4 * 256 / s, 128 / s, z], s, "grid", wrap=("clamp", "clamp"))
    return scene(camera(w, h), tex, [p])


def tiny_textures():
    w, h = 256, 192
    f = focal(h)
    z = 2.0
    tex = {
        "t1x1": {"solid": {"log2_width": 0, "log2_height": 0, "color": [200, 40, 40, 255]}},
        "t1x64": checker(0, 6, 4, [40, 200, 40, 255], [20, 20, 120, 60]),
        "t4096x1": checker(12, 0, 64, [240, 220, 20, 255], [20, 20, 20, 0]),
        "t64x1": checker(6, 0, 1, [255, 255, 255, 255], [0, 0, 0, 255]),
    }
    top = lambda x0, x1: [[x0, 0.0, z], [x1, 0.0, z], [x1, 1.2, z], [x0, 1.2, z]]
    U, V = [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]
    planes = [
        plane("1x1 solid, repeat, fronto-parallel, minified (LOD ~3: the only level)",
              top(-1.6, -0.5), U, V, [-1.6, 1.2, z], 8 * f / z, "t1x1"),
        plane("1x64 checkerboard (cell 4), repeat, fronto-parallel, magnified (LOD ~-1)",
              top(-0.5, 0.5), U, V, [-0.5, 1.2, z], 0.5 * f / z, "t1x64"),
        plane("4096x1 checkerboard (cell 64), repeat, fronto-parallel, minified (LOD ~2.5)",
              top(0.5, 1.6), U, V, [0.5, 1.2, z], 5.6 * f / z, "t4096x1"),
    ]
    # Lower half: three floor strips (y = -1) receding to z = 1000.
    zn, zf = 0.5, 1000.0
    strip = lambda x0, x1: [[x0, -1.0, zn], [x1, -1.0, zn], [x1, -1.0, zf], [x0, -1.0, zf]]
    R = [0.0, 0.0, 1.0]
    planes += [
        plane("floor strip, 4096x1 along the view (u receding, LOD -1 .. >12: every level to 1x1), mirror",
              strip(-1000.0, -0.5), R, [1.0, 0.0, 0.0], [-0.5, -1.0, zn], 64.0, "t4096x1",
              wrap=("mirror", "mirror")),
        plane("floor strip, 1x64 (v receding), clamp: v beyond 64 texels clamps to the last row",
              strip(-0.5, 0.5), [1.0, 0.0, 0.0], R, [-0.5, -1.0, zn], 8.0, "t1x64",
              wrap=("clamp", "clamp")),
        plane("floor strip, 64x1 1-texel checker along the view (u receding), repeat",
              strip(0.5, 1000.0), R, [1.0, 0.0, 0.0], [0.5, -1.0, zn], 16.0, "t64x1"),
        plane("floor strip behind the others' far end: 1x1 solid, mirror (x > 1000 is never seen: "
              "checks a plane with no fragments)",
              [[1000.0, -1.0, zn], [2000.0, -1.0, zn], [2000.0, -1.0, zn + 1]], [1.0, 0.0, 0.0], R,
              [1000.0, -1.0, zn], 1.0, "t1x1", wrap=("mirror", "mirror")),
    ]
    return scene(camera(w, h), tex, planes)


def contour_x1000(lod_levels, text_uv, name_extra=""):
    w, h = 256, 192
    f = focal(h)
    z = 1.0
    s = f / z * 2.0 ** lod_levels  # LOD = log2(s Z / f) at the screen centre
    u0, v0 = text_uv
    tex = {"glyph": {"contour_text": {"text": "L", "scale": 8, "downsample": 8, "spread": 2.0,
                                      "fill": [200, 20, 20]}}}
    # Screen centre (x = y = 0 at z = 1) on (u0, v0): u = s (x - Ax), v = -s (y - Ay).
    anchor = [-u0 / s, v0 / s, z]
    p = plane(f"contour 'L' (32x32 texels) magnified 2^{-lod_levels:g} = {2.0 ** -lod_levels:g}x "
              f"(LOD {lod_levels:g}); the screen shows {w / 2.0 ** -lod_levels:.3g} x "
              f"{h / 2.0 ** -lod_levels:.3g} texels around the L's inner corner (u, v) = ({u0}, {v0}); "
              f"blend over the background{name_extra}",
              [[-2, -2, z], [2, -2, z], [2, 2, z], [-2, 2, z]], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0],
              anchor, s, "glyph", wrap=("clamp", "clamp"), contour=True, blend=True)
    return scene(camera(w, h), tex, [p], lod_mode="z2", background=(230, 230, 230, 255))


def behind_and_edge_on(with_edge_on=True):
    w, h = 128, 97  # odd height: row 48's centre rays lie exactly in the plane y = 0
    tex = {"checker": checker(6, 6, 8, [230, 230, 230, 255], [30, 30, 30, 255]),
           "grid": grid(7, 7, 32)}
    planes = [
        plane("ordinary: fronto-parallel wall at z = 5 filling the screen, labelled grid",
              [[-10, -10, 5], [10, -10, 5], [10, 10, 5], [-10, 10, 5]], [1.0, 0.0, 0.0],
              [0.0, -1.0, 0.0], [-4.0, 3.0, 5.0], 16.0, "grid"),
        plane("entirely behind the camera: wall at z = -5 facing the eye (its mirror image would fill "
              "the screen): no fragments",
              [[-10, -10, -5], [10, -10, -5], [10, 10, -5], [-10, 10, -5]], [1.0, 0.0, 0.0],
              [0.0, -1.0, 0.0], [0.0, 0.0, -5.0], 16.0, "checker"),
        plane("edge-on: the plane y = 0 contains the eye (row 48's rays lie in it): no fragments",
              [[-5, 0, 1], [5, 0, 1], [5, 0, 4], [-5, 0, 4]], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0],
              [0.0, 0.0, 2.0], 16.0, "checker"),
        plane("floor y = -1 from z = -10 (behind the eye) to z = 4: only its part in front is seen",
              [[-3, -1, -10], [3, -1, -10], [3, -1, 4], [-3, -1, 4]], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0],
              [0.0, -1.0, 0.0], 16.0, "checker"),
    ]
    if not with_edge_on:
        planes = [p for p in planes if not p["name"].startswith("edge-on")]
    return scene(camera(w, h), tex, planes)


def texel_grid(offset, lod_bias, name):
    """Fronto-parallel planes at z = 1 with texels_per_unit = f: one texel per pixel, and at
    pixel (i, j) u = i + offset, v = j + offset (offset 0.5: texel centres; 0: texel edges).
    Z^2 LOD: exactly log2(s Z / f) = 0 over the plane, plus the bias."""
    w, h = 128, 96
    f = focal(h)
    z = 1.0
    s = f
    # u = s (x - Ax) with x = (i + 0.5 - w/2) / f at z = 1: u = i + 0.5 - w/2 - s Ax.
    ax = (offset - 0.5 + w / 2.0) / s * -1.0
    ay = (offset - 0.5 + h / 2.0) / s
    U, V = [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]
    # Left / right halves split at x = 0, between pixel columns 63 and 64.
    left = [[-1, -1, z], [0, -1, z], [0, 1, z], [-1, 1, z]]
    right = [[0, -1, z], [1, -1, z], [1, 1, z], [0, 1, z]]
    if offset == 0.5:
        tex = {
            "checker1": checker(7, 7, 1, [255, 0, 51, 255], [0, 255, 204, 128]),
            "grid32": grid(5, 5, 8),
        }
        planes = [
            plane(f"{name}: 1-texel checkerboard, repeat; pixel centres on texel centres (alpha = beta = 0)",
                  left, U, V, [ax, ay, z], s, "checker1"),
            # Shifted by 80 texels: u = i - 79.5 runs from -15.5 to 47.5, clamping on both sides.
            plane(f"{name}: 32x32 grid, clamp; texel centres, u from -15.5 to 47.5 and v from "
                  "-7.5 to 87.5 clamp on both sides",
                  right, U, V, [ax + 80.0 / s, ay - 8.0 / s, z], s, "grid32", wrap=("clamp", "clamp")),
        ]
    else:
        tex = {
            # a + b even in every channel: the 4-texel average is an exact code.
            "even": checker(7, 7, 1, [240, 16, 100, 255], [16, 240, 200, 255]),
            # a + b odd in R, G, B: the exact average is x.5, no 8-bit code can hit it.
            "odd": checker(7, 7, 1, [255, 0, 101, 255], [0, 255, 0, 254]),
        }
        planes = [
            plane(f"{name}: 1-texel checkerboard with a + b even; pixel centres on texel corners "
                  "(alpha = beta = 1/2): exact average", left, U, V, [ax, ay, z], s, "even"),
            plane(f"{name}: 1-texel checkerboard with a + b odd; pixel centres on texel corners: the "
                  "exact average is x.5 codes", right, U, V, [ax, ay, z], s, "odd"),
        ]
    return scene(camera(w, h), tex, planes, lod_mode="z2", lod_bias=lod_bias)


def default_variant(what, fov=60.0, lod_bias=0.0, size=(160, 120)):
    """The default scene (scenes/default.json), small, with another field of view or LOD
    bias: the extremes of issue 14 (near 0 and near 180 degrees, +-20 levels of bias).
    At 179 degrees the scene shrinks to the middle of the frame (f = 0.5 pixel at 160x120),
    so that one is 320x240."""
    with open(os.path.join(HERE, "..", "default.json")) as f:
        sc = json.load(f)
    sc["camera"] = camera(size[0], size[1], fov)
    sc["lod_bias"] = lod_bias
    for p in sc["planes"]:
        p["name"] = f"{p['name']}; {what}"
    return sc


def main():
    write("grazing_89.json", grazing(89.0, 4.0, 0.5))
    write("grazing_89_9.json", grazing(89.9, 1.0, 0.02))
    write("horizon.json", horizon("exact"))
    write("horizon_z2.json", horizon("z2"))
    write("far_origin.json", far_origin())
    write("far_origin_clamp.json", far_origin_clamp())
    write("tiny_textures.json", tiny_textures())
    write("contour_x1000.json", contour_x1000(-10.0, (14.1, 17.8)))
    # Centred on the straight left edge of the L's stem, where T interpolates from 96
    # (texel 12) to 143 (texel 13) along u on row 14: T = 127.5 at u = 12.5 + 31.5/47.
    write("contour_x1e6.json", contour_x1000(-20.0, (12.5 + 31.5 / 47.0, 14.5),
                                             "; LOD -20 is beyond the 5-bit LOD range (saturates at -16)"))
    write("behind_and_edge_on.json", behind_and_edge_on())
    # The same without the edge-on plane, which the driver rejects (see tests/hard_cases.rs).
    write("behind_camera.json", behind_and_edge_on(with_edge_on=False))
    write("texel_centres.json", texel_grid(0.5, -0.5, "texel centres, LOD -0.5 (bias)"))
    write("texel_centres_lod0.json", texel_grid(0.5, 0.0, "texel centres, LOD exactly 0 (MIP boundary)"))
    write("texel_edges.json", texel_grid(0.0, -0.5, "texel edges, LOD -0.5 (bias)"))
    write("fov_1.json", default_variant("default scene at a 1 degree field of view (telephoto)", fov=1.0))
    write("fov_179.json", default_variant("default scene at a 179 degree field of view", fov=179.0,
                                                size=(320, 240)))
    write("lod_bias_minus20.json", default_variant("default scene with LOD bias -20 (magnified 2^20)", lod_bias=-20.0))
    write("lod_bias_plus20.json", default_variant("default scene with LOD bias +20 (the last level)", lod_bias=20.0))


if __name__ == "__main__":
    main()
