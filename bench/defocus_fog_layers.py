#!/usr/bin/env python3
"""Writes the fog validation scene split by depth into OUT_DIR (argument 1): the haze of
defocus_fog_*.json cut into three slabs along the view (near: 1 to 3 m, the near spot; mid: 3 to
5.5 m, the focus plane and the post; far: 5.5 to 10 m, the far spot and the wall), and one scene
per part of the light:
   fog_<slab>_{pinhole,lens}.json  only that slab scatters; the other slabs absorb with the same
                                   extinction and the surfaces are black, without specular (they still occlude)
   fog_surfaces_{pinhole,lens}.json  the surfaces' light; every slab absorbs, none scatters
   fog_all_{pinhole,lens}.json     the three slabs all scattering: the original scene
The renderer integrates single scattering with every medium's extinction toward the light, so the
four parts' renders add up to the whole one; the defocus is linear in colour for fixed alphas, so
the signed errors of the parts add up to the whole one's."""
import json
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
scenes = os.path.join(here, "..", "samples", "scenes")
out_dir = sys.argv[1]
slabs = {"near": (1.0, 3.0), "mid": (3.0, 5.5), "far": (5.5, 10.0)}

for cam in ("pinhole", "lens"):
    with open(os.path.join(scenes, f"defocus_fog_{cam}.json")) as f:
        base = json.load(f)
    for l in base["lights"]:
        if "texture" in l:
            l["texture"] = os.path.normpath(os.path.join(scenes, l["texture"]))
    (haze,) = base["media"]
    for part in ("near", "mid", "far", "surfaces", "all"):
        s = json.loads(json.dumps(base))
        if part not in ("surfaces", "all"):
            for o in s["objects"]:
                o["material"] = {"color": [0, 0, 0], "specular": 0}
        media = []
        for name, (z0, z1) in slabs.items():
            m = json.loads(json.dumps(haze))
            m["name"] = "haze_" + name
            m["size"][2] = z1 - z0
            m["transform"]["translate"][2] = -(z0 + z1) / 2
            if part != "all" and part != name:
                m["absorption"] = haze["scattering"] + haze["absorption"]
                m["scattering"] = 0
            media.append(m)
        s["media"] = media
        with open(os.path.join(out_dir, f"fog_{part}_{cam}.json"), "w") as f:
            json.dump(s, f, indent=1)
