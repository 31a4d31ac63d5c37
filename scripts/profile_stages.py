#!/usr/bin/env python3
# The self time of a `perf record` profile of deeprender bucketed into the renderer's stages by
# symbol name (docs/renderer.md, "Where the time goes"). Usage: profile_stages.py PERF_DATA [x]
# (x: also the largest symbols left in "other").
import subprocess, sys, re, collections
f = sys.argv[1]
out = subprocess.run(["perf","report","-i",f,"--no-children","--sort","dso,symbol","--stdio","-g","none","--percent-limit","0"],capture_output=True,text=True).stdout
# First match wins, so the order matters: the media's rule takes volume grids before the second
# micropolygon rule's "Grid", and the collapse's last rule takes the rest of deep::detail.
rules = [
 ("embree traversal", lambda d,s: "embree" in d or "rtcore" in d),
 ("hit filter/allHits", lambda d,s: "collectFilter" in s or "RayTracer::allHits" in s or "quadNormal" in s or ("introsort" in s and "SurfaceHit" in s) or "insertion_sort" in s and "SurfaceHit" in s),
 ("camera samples", lambda d,s: "SamplePattern" in s or "CameraModel::ray" in s or "tileCameraSamples" in s or "__sincosf" in s or "hash4" in s),
 ("micropolygons", lambda d,s: "Micropolygon" in s or "CameraModel" in s or "barycentric" in s or "evaluate" in s),
 ("media (integration, spot light, gobo)", lambda d,s: "PixelMedia" in s or "volume" in s.lower() or "Volume" in s or "Medium" in s or "LookupImage" in s or "LightSet" in s or "binSegments" in s or "coneIntervals" in s or "sortUnique" in s or "pixelDepthGrid" in s or "float*" in s or re.match(r"__(exp|expm1|cos|tan|atan|log1p|sin|pow|log)f?_fma", s)),
 ("shading", lambda d,s: "renderRayTile" in s or "Shader" in s or "brdf" in s.lower() or "Light" in s or "shadow" in s.lower() or "sh_" in s or "Vpl" in s or "hbao" in s.lower() or "ggx" in s.lower() or "lights" in s.lower()),
 ("micropolygons", lambda d,s: "Micropolygon" in s or "micropoly" in s.lower() or "dice" in s.lower() or "Grid" in s or "split" in s.lower()),
 ("pre-clusters", lambda d,s: "HitPreclusters" in s),
 ("accumulator addHit", lambda d,s: "addHit" in s or "addSurface" in s or "addVolume" in s),
 ("collapse: order/sort", lambda d,s: "PixelCollapser::order" in s or ("introsort" in s and "PixelCollapser" in s) or ("insertion" in s and "PixelCollapser" in s)),
 ("collapse: form/layering", lambda d,s: "ClusterFormer" in s),
 ("collapse: values/refine", lambda d,s: "ClusterValues" in s or "refineByValue" in s or "composite" in s.lower() or "Kernel" in s),
 ("collapse: volume bins", lambda d,s: "VolumeBin" in s or "volume_bins" in s),
 ("collapse: other", lambda d,s: "PixelCollapser" in s or "TileAccumulator::collapse" in s or "deep::detail" in s or "popcount" in s),
 ("assemble+merge", lambda d,s: "assembleDeepImage" in s or "merge" in s.lower() or "writeSamples" in s),
 ("exr write/deflate", lambda d,s: "deflate" in s.lower() or "Exr" in s or "exr" in d.lower() or "libz" in d or "Imf" in s or "write" in s.lower()),
 ("kernel (page faults)", lambda d,s: "kernel" in d),
 ("malloc/memcpy", lambda d,s: "malloc" in s or "free" in s or "memmove" in s or "memcpy" in s or "memset" in s or "cfree" in s or "_M_range_insert" in s or "_M_fill" in s),
 ("dynamic loader", lambda d,s: "ld-linux" in d),
]
acc = collections.Counter(); unk = collections.Counter()
for line in out.splitlines():
    m = re.match(r"\s+([\d.]+)%\s+(\S+)\s+\[.\]\s+(.*)", line)
    if not m: continue
    p, d, s = float(m.group(1)), m.group(2), m.group(3)
    for name, fn in rules:
        if fn(d, s): acc[name] += p; break
    else:
        acc["other"] += p; unk[s[:90]] += p
for k, v in sorted(acc.items(), key=lambda x:-x[1]): print(f"{v:6.1f}% {k}")
if len(sys.argv) > 2:
    for k, v in unk.most_common(12): print(f"   other {v:5.1f}% {k}")
