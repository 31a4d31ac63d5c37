#!/usr/bin/env python3
"""Writes the defocus validation scenes into samples/scenes/ (run from anywhere):
   defocus_pinhole.json     the pinhole camera: its deep render is the input of the defocus
   defocus_focus_far.json   the same camera with a thin lens focused on the background
   defocus_focus_near.json  the same camera focused on the foreground objects
A sharp-edged foreground (a tilted card and a disk, depth 1.2 m) in front of a textured
background: a wall of small coloured quads at depth 6 m (the renderer has no textures). 50 mm lens
on a 36 mm filmback at f/1: the out-of-focus layer's circle of confusion is 7.4 pixels at 320 x 180.
And the fog validation:
   defocus_fog_pinhole.json a lit haze (9 m deep, a point light behind the camera) crossed by two
                            gobo spots, one at 1.6 m and one at 7.5 m, a post at 4 m, a wall at 10 m
   defocus_fog_lens.json    the same through an 85 mm lens at f/1.4 focused on the post at 4 m:
                            circles of confusion of 4.3 px at the near shaft, 1.3 px at the far one
                            and 1.7 px on the wall at 160 x 90."""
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


fog_objects = [
    {"name": "floor", "type": "quad", "size": [12, 14], "material": {"color": [0.45, 0.45, 0.48]},
     "transform": {"rotate": [-90, 0, 0], "translate": [0, -0.8, -5]}, "id": 1},
    {"name": "wall", "type": "quad", "size": [12, 6], "material": {"color": [0.7, 0.66, 0.6]},
     "transform": {"translate": [0, 2, -10]}, "id": 2},
    {"name": "post", "type": "box", "size": [0.12, 1.6, 0.12], "material": {"color": [0.8, 0.3, 0.15]},
     "transform": {"translate": [-0.35, 0.0, -4.0]}, "id": 3}]
fog_lights = [
    {"type": "point", "position": [0.3, 1.2, 1.0], "intensity": 10, "color": [1, 1, 1]},
    {"type": "spot", "position": [-0.2, 0.7, -1.6], "look_at": [-0.2, -0.8, -1.6], "cone_angle": 8,
     "falloff": 4, "intensity": 30, "color": [1, 0.9, 0.75], "texture": "../textures/gobo.png"},
    {"type": "spot", "position": [0.6, 3.2, -7.5], "look_at": [0.6, -0.8, -7.5], "cone_angle": 10,
     "falloff": 4, "intensity": 300, "color": [0.8, 0.9, 1.0], "texture": "../textures/gobo.png"}]
fog_media = [{"name": "haze", "type": "box", "size": [8, 4, 9], "transform": {"translate": [0, 1.2, -5.5]},
              "scattering": 0.12, "absorption": 0.02, "g": 0.3, "id": 20}]

for name, lens in [("defocus_fog_pinhole", False), ("defocus_fog_lens", True)]:
    cam = {"resolution": [160, 90], "focal_length": 85, "filmback": [36, 20.25], "position": [0, 0, 0],
           "look_at": [0, 0, -1]}
    if lens:
        cam["aperture"] = {"fstop": 1.4, "focus_distance": 4.0}
    with open(os.path.join(out_dir, name + ".json"), "w") as f:
        f.write("{\n  \"camera\": " + json.dumps(cam) + ",\n  \"lights\": [\n")
        f.write(",\n".join("    " + json.dumps(o) for o in fog_lights))
        f.write("\n  ],\n  \"objects\": [\n")
        f.write(",\n".join("    " + json.dumps(o) for o in fog_objects))
        f.write("\n  ],\n  \"media\": [\n")
        f.write(",\n".join("    " + json.dumps(o) for o in fog_media))
        f.write("\n  ]\n}\n")
