"""exrdeepview's responsiveness: open time and pixel-query latency (docs/inspector.md).

    /usr/bin/python3 bench/inspector_latency.py BIN_DIR SCRATCH [FILE...]

For each file: starts exrdeepview on 127.0.0.1 (a free port), measures the time from launch to
the first flattened PNG delivered (read + flatten + PNG encode: what the page waits for), the
server's own read time, the PNG's size, then 100 pixel queries at random pixels with samples
(one keep-alive connection, fixed seed) and reports their median and 95th percentile. Without
files: LeftView_Trunks and a comp merged from the three LowResLeftView elements.
"""
import http.client
import json
import os
import random
import statistics
import subprocess
import sys
import time
from urllib.parse import urlparse

bindir, scratch = sys.argv[1:3]
files = sys.argv[3:]
data = os.environ.get("DEEP_SHARED_DATA", "/work/shared/data")
os.makedirs(scratch, exist_ok=True)
if not files:
    comp = os.path.join(scratch, "comp_merged.exr")
    images = os.path.join(data, "openexr-images")
    subprocess.run([os.path.join(bindir, "exrdeepmerge"), "--force", "-o", comp] +
                   [os.path.join(images, f"LowResLeftView_{n}.exr") for n in ("Balls", "Leaves", "Trunks")],
                   check=True, stdout=subprocess.DEVNULL)
    files = [os.path.join(images, "LeftView_Trunks.exr"), comp]

for path in files:
    start = time.perf_counter()
    server = subprocess.Popen([os.path.join(bindir, "exrdeepview"), path, "--port", "0"],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        url = urlparse(server.stdout.readline().strip())
        conn = http.client.HTTPConnection(url.hostname, url.port, timeout=60)
        get = lambda target: (conn.request("GET", url.path + target), conn.getresponse().read())[1]
        png = get("api/file/0/image.png")
        opened = time.perf_counter() - start
        info = json.loads(get("api/files"))[0]
        counts = None
        dw = info["data_window"]
        rng = random.Random(18)
        queries = []
        while len(queries) < 100:
            x = rng.randint(dw["min"][0], dw["max"][0])
            y = rng.randint(dw["min"][1], dw["max"][1])
            t0 = time.perf_counter()
            d = json.loads(get(f"api/file/0/pixel?x={x}&y={y}"))
            t1 = time.perf_counter()
            if d["sample_count"]:
                queries.append((t1 - t0) * 1000)
        queries.sort()
        print(json.dumps({
            "file": os.path.basename(path), "samples": info["samples"],
            "pixels": (dw["max"][0] - dw["min"][0] + 1) * (dw["max"][1] - dw["min"][1] + 1),
            "read_ms": round(info["open_ms"], 1), "open_to_first_image_ms": round(opened * 1000, 1),
            "png_bytes": len(png), "pixel_query_median_ms": round(statistics.median(queries), 2),
            "pixel_query_p95_ms": round(queries[94], 2)}))
    finally:
        server.send_signal(2)
        server.wait(10)
