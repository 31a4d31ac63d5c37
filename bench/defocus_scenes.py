#!/usr/bin/env python3
"""Writes the defocus validation scenes into samples/scenes/ (run from anywhere):
   defocus_pinhole.json     the pinhole camera: its deep render is the input of the defocus
   defocus_focus_far.json   the same camera with a thin lens focused on the background
   defocus_focus_near.json  the same camera focused on the foreground objects
A sharp-edged foreground (a tilted card and a disk, depth 1.2 m) in front of a textured
background: a wall of small coloured quads at depth 6 m (the renderer has no textures). 50 mm lens
on a 36 mm filmback at f/1: the out-of-focus layer's circle of confusion is 7.4 pixels at 320 x 180."""
import json
import os

here = os.path.dirname(os.path.abspath(__file__))
out_dir = os.path.join(here, "..", "samples", "scenes")

palette = [[0.85, 0.2, 0.15], [0.95, 0.75, 0.2], [0.2, 0.6, 0.3], [0.15, 0.35, 0.85],
           [0.7, 0.3, 0.75], [0.9, 0.9, 0.85], [0.1, 0.1, 0.12]]
cell = 0.125
objects = []
nx, ny = 40, 24  # 5 x 3 m: the frame at 6 m (4.32 x 2.43 m) with a margin
for j in range(ny):
    for i in range(nx):
        c = palette[(i * 3 + j * 5 + (i * j) % 3) % len(palette)]
        if (i + j) % 2:
            c = [round(v * 0.55, 3) for v in c]
        objects.append({
            "name": f"tile_{i}_{j}", "type": "quad", "size": [cell, cell], "material": {"color": c},
            "transform": {"translate": [round((i - nx / 2 + 0.5) * cell, 4),
                                        round((j - ny / 2 + 0.5) * cell, 4), -6]},
            "id": 1})
objects.append({"name": "card", "type": "box", "size": [0.2, 0.28, 0.02],
                "material": {"color": [0.95, 0.85, 0.55]},
                "transform": {"rotate": [0, 20, 15], "translate": [-0.08, 0.0, -1.2]}, "id": 2})
objects.append({"name": "disk", "type": "disk", "radius": 0.045,
                "material": {"color": [0.3, 0.85, 0.95]},
                "transform": {"translate": [0.14, 0.04, -1.2]}, "id": 3})


def camera(focus):
    cam = {"resolution": [320, 180], "focal_length": 50, "filmback": [36, 20.25],
           "position": [0, 0, 0], "look_at": [0, 0, -1]}
    if focus is not None:
        cam["aperture"] = {"fstop": 1.0, "focus_distance": focus}
    return cam


for name, focus in [("defocus_pinhole", None), ("defocus_focus_far", 6.0), ("defocus_focus_near", 1.2)]:
    scene = {"camera": camera(focus), "objects": objects}
    with open(os.path.join(out_dir, name + ".json"), "w") as f:
        f.write("{\n  \"camera\": " + json.dumps(scene["camera"]) + ",\n  \"objects\": [\n")
        f.write(",\n".join("    " + json.dumps(o) for o in objects))
        f.write("\n  ]\n}\n")
