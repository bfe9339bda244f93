#!/usr/bin/env python3
"""Writes scenes/meshes/instanced.json: ducks and tori in rows receding from 6 to 68 units
(LOD from about 1 to 7 levels on the 512x512 duck map), every instance sharing the two
fetched textures, so texel reuse across instances shows in a cache study. Deterministic:
run it again and the file is byte-identical.

Usage: python3 scenes/meshes/gen_instanced.py
"""
import json
import os

FLOOR_Y = -3.0
ROWS = [6.0, 8.5, 12.0, 16.0, 21.0, 28.0, 37.0, 50.0, 68.0]
TAN_HALF_X = 0.414 * 640 / 480  # tan(22.5 deg) times the aspect ratio


def main():
    meshes = []
    k = 0
    for r, z in enumerate(ROWS):
        half = z * TAN_HALF_X * 0.85
        n = min(3 + r // 2, 7)
        for c in range(n):
            x = -half + 2 * half * (c + 0.5) / n
            yaw = (37 * k) % 360
            if k % 2 == 0:
                meshes.append({"name": f"duck r{r} c{c}", "obj": "../../data/meshes/duck.obj",
                               "transform": {"rotate_deg": [0, yaw, 0],
                                             "translate": [round(x, 3), FLOOR_Y - 0.1, z]}})
            else:
                meshes.append({"name": f"torus r{r} c{c}",
                               "obj": "../../data/meshes/torus/torus_textured.obj",
                               "transform": {"rotate_deg": [50, yaw, 0],
                                             "translate": [round(x, 3), FLOOR_Y + 0.75, z]}})
            k += 1
    scene = {
        "version": 1,
        "camera": {"width": 640, "height": 480, "fov_y_deg": 45},
        "background": [60, 90, 130, 255],
        "textures": {"floor": {"checkerboard": {"log2_width": 6, "log2_height": 6, "cell": 8,
                                                "a": [200, 200, 190, 255], "b": [90, 90, 80, 255]}}},
        "planes": [{"name": "floor",
                    "polygon": [[-60, FLOOR_Y, 1], [60, FLOOR_Y, 1], [60, FLOOR_Y, 120], [-60, FLOOR_Y, 120]],
                    "u_axis": [1, 0, 0], "v_axis": [0, 0, 1], "anchor": [0, FLOOR_Y, 0],
                    "texels_per_unit": 16.0, "texture": "floor"}],
        "meshes": meshes,
    }
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "instanced.json")
    with open(out, "w") as f:
        f.write("{\n")
        items = list(scene.items())
        for i, (key, val) in enumerate(items):
            sep = "," if i + 1 < len(items) else ""
            if key in ("planes", "meshes"):
                f.write(f'  "{key}": [\n')
                for j, m in enumerate(val):
                    f.write("    " + json.dumps(m) + ("," if j + 1 < len(val) else "") + "\n")
                f.write(f"  ]{sep}\n")
            else:
                f.write(f'  "{key}": {json.dumps(val)}{sep}\n')
        f.write("}\n")
    print(f"{out}: {len(meshes)} instances")


if __name__ == "__main__":
    main()
