#!/usr/bin/env python3
"""Writes scenes/volume_mpr.json, scenes/volume_slices.json and its post-classified twin
scenes/volume_slices_post.json (docs/ARCHITECTURE.md 15.7, 15.9).

The committed JSON is this script's output; run it again after changing it:
    python3 tools/make_volume_scenes.py
Polygons are left empty: the loader cuts each plane with its volume's data box.
"""
import json, math, os

def rot(axis, deg):
    a = math.radians(deg); c, s = math.cos(a), math.sin(a)
    x, y, z = axis
    return [[c + x*x*(1-c), x*y*(1-c) - z*s, x*z*(1-c) + y*s],
            [y*x*(1-c) + z*s, c + y*y*(1-c), y*z*(1-c) - x*s],
            [z*x*(1-c) - y*s, z*y*(1-c) + x*s, c + z*z*(1-c)]]

def mul(m, v):
    return [sum(m[i][k] * v[k] for k in range(3)) for i in range(3)]

def r6(v):
    return [round(x, 6) + 0.0 for x in v]

def plane(name, texture, centre, u, v, wrap, wrap_r, blend):
    return {"name": name, "polygon": [], "u_axis": r6(u), "v_axis": r6(v), "anchor": r6(centre),
            "texels_per_unit": 1.0, "texture": texture, "wrap": wrap, "wrap_r": wrap_r, "blend": blend}

def placed(source, centre, axes, dims, vpu, classify=None):
    origin = list(centre)
    for a in range(3):
        for k in range(3):
            origin[k] -= 0.5 * dims[a] / vpu[a] * axes[a][k]
    v = {"source": source, "origin": r6(origin), "axes": [r6(e) for e in axes], "voxels_per_unit": vpu}
    if classify:
        v["classify"] = classify
    return v

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")

# --- MPR: four panels of the Shepp-Logan phantom (128^3, 2 units wide), each a plane
# through its own placement of the phantom, tilted 25 degrees about the vertical so the
# (u, v, r) of every pixel is perspective-correct, not constant-W.
n = 128
dims = [n, n, n]
vpu = [n / 2.0] * 3
tilt = rot([0, 1, 0], 25)
U, V, N = mul(tilt, [1, 0, 0]), mul(tilt, [0, -1, 0]), mul(tilt, [0, 0, -1])
obl = rot(U, 30)
obl = [[sum(rot(V, 35)[i][k] * obl[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
frames = {
    "axial (z)": [U, V, N],
    "coronal (y)": [U, N, V],
    "sagittal (x)": [N, U, V],
    "oblique": [mul(obl, U), mul(obl, V), mul(obl, N)],
}
volumes, planes = {}, []
for k, (name, axes) in enumerate(frames.items()):
    c = [(-1.15 if k % 2 == 0 else 1.15), (1.15 if k < 2 else -1.15), 6.0]
    key = "phantom_%d" % k
    volumes[key] = placed({"shepp_logan": {"dims": dims}}, c, axes, dims, vpu)
    # MPR reads grey values: the scalars are stored and classified after filtering (15.9).
    volumes[key]["post_classify"] = True
    planes.append(plane(name, key, c, U, V, ["clamp", "clamp"], "clamp", False))
mpr = {"version": 0, "camera": {"width": 256, "height": 256, "fov_y_deg": 44},
       "background": [20, 20, 30, 255], "textures": {}, "volumes": volumes, "planes": planes}

# --- Texture-based volume rendering of a real MRI (nibabel's example4d: 128x96x24
# voxels of 2 x 2 x 2.2 mm): 8 view-aligned planes (the default plane table's size),
# blended back to front over black. The slab is turned 12 degrees about the vertical and
# tipped 10 degrees so the planes cut it obliquely and every sample is a true 3-D
# (trilinear) one.
mdims = [128, 96, 24]
mm = 1.0 / 96.0  # units per mm: the head's 256 mm become 2.67 units
mvpu = [1.0 / (2.0 * mm), 1.0 / (2.0 * mm), 1.0 / (2.2 * mm)]
m = rot([0, 1, 0], 12)
m = [[sum(rot([1, 0, 0], -10)[i][k] * m[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
axes = [mul(m, [1, 0, 0]), mul(m, [0, -1, 0]), mul(m, [0, 0, 1])]
centre = [0.0, 0.0, 4.0]
# The slab's depth range: its corners' z.
half = max(abs(sum(0.5 * sx * d / s * e[2] for sx, d, s, e in zip((a, b, c), mdims, mvpu, axes)))
           for a in (-1, 1) for b in (-1, 1) for c in (-1, 1))
slices = []
K = 8
for k in range(K):
    z = centre[2] - half + (k + 0.5) * 2 * half / K
    slices.append(plane("slice %d" % k, "mri", [0.0, 0.0, round(z, 6)], [1, 0, 0], [0, -1, 0],
                        ["clamp", "clamp"], "clamp", True))
vr = {"version": 0, "camera": {"width": 256, "height": 256, "fov_y_deg": 40},
      "background": [0, 0, 0, 255], "textures": {},
      "volumes": {"mri": placed({"nifti": "../data/volumes/example4d.nii.gz"}, centre, axes, mdims, mvpu,
                                {"low": 25, "high": 110, "color": [255, 236, 214], "opacity": 0.45})},
      "planes": slices}

def dump(sc):
    """One line per top-level field, per volume and per plane."""
    one = lambda x: json.dumps(x, separators=(", ", ": "))
    out = []
    for k, v in sc.items():
        if k == "volumes":
            items = ["    %s: %s" % (json.dumps(n), one(x)) for n, x in v.items()]
            out.append('  "volumes": {\n' + ",\n".join(items) + "\n  }")
        elif k == "planes":
            out.append('  "planes": [\n' + ",\n".join("    " + one(x) for x in v) + "\n  ]")
        else:
            out.append("  %s: %s" % (json.dumps(k), one(v)))
    return "{\n" + ",\n".join(out) + "\n}\n"

# The same rendering with the scalars stored and classified after filtering (docs 15.9).
import copy
vr_post = copy.deepcopy(vr)
vr_post["volumes"]["mri"]["post_classify"] = True

for name, sc in [("volume_mpr.json", mpr), ("volume_slices.json", vr), ("volume_slices_post.json", vr_post)]:
    with open(os.path.join(root, "scenes", name), "w") as f:
        f.write(dump(sc))
