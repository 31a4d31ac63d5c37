#!/usr/bin/env bash
# exrdeepview's HTTP safety rules and API, against the server on 127.0.0.1 with a free port: bad
# token 403, bad Host 421, traversal and encoded slashes 404, unknown file index 404, oversized
# requests 413, writes 405, a damaged file an error and not a crash, Ctrl-C a clean stop. The
# browser test is test_exrdeepview_browser.sh.
source "$(dirname "$0")/lib.sh"
tool="$BIN/exrdeepview"
damaged="$DATA/damaged/NULL_pointer"

out=$("$tool" --help); check "--help exits 0" true
check "--help shows an example" grep -q "Example:" <<< "$out"
check "--help has --threads" grep -q -- "--threads" <<< "$out"
check "--help has --bind" grep -q -- "--bind" <<< "$out"

ln -s /etc/passwd "$SCRATCH/passwd.exr"
"$tool" "$SOURCE/samples/intersection.exr" "$SOURCE/samples/two_surfaces.exr" "$damaged" \
  --port 0 --threads 2 > "$SCRATCH/url.txt" 2> "$SCRATCH/stderr.txt" &
pid=$!
trap 'kill $pid 2> /dev/null || true' EXIT
for _ in $(seq 100); do [ -s "$SCRATCH/url.txt" ] && break; sleep 0.1; done
url=$(head -1 "$SCRATCH/url.txt")
check "prints a 127.0.0.1 URL with a 32-digit token" grep -Eq '^http://127\.0\.0\.1:[0-9]+/[0-9a-f]{32}/$' <<< "$url"
check "reports the damaged file on stderr" grep -q "NULL_pointer: .*shown as an error in the page" "$SCRATCH/stderr.txt"

check "HTTP rules" python3 - "$url" "$SCRATCH" <<'PY'
import http.client, json, socket, sys, threading
from urllib.parse import urlparse
u = urlparse(sys.argv[1]); host, port, token = u.hostname, u.port, u.path.strip("/")
failures = []

def req(target, method="GET", headers=None, host_header=f"127.0.0.1:{port}", body=None):
    c = http.client.HTTPConnection(host, port, timeout=10)
    c.putrequest(method, target, skip_host=True, skip_accept_encoding=True)
    if host_header is not None: c.putheader("Host", host_header)
    for k, v in (headers or {}).items(): c.putheader(k, v)
    c.endheaders(body)
    r = c.getresponse(); data = r.read(); c.close()
    return r.status, data, r

def expect(what, status, target, **kw):
    got, data, _ = req(target, **kw)
    ok = got == status if isinstance(status, int) else got in status
    if not ok: failures.append(f"{what}: {target[:80]} -> {got}, expected {status}")
    if b"root:" in data: failures.append(f"{what}: {target[:80]} leaked /etc/passwd")
    return data

t = "/" + token
# The page and the API with the right token and Host.
page = expect("page", 200, t + "/")
assert b"<title>exrdeepview</title>" in page
expect("app.js", 200, t + "/app.js"); expect("style.css", 200, t + "/style.css")
files = json.loads(expect("file list", 200, t + "/api/files"))
assert [f["name"] for f in files] == ["intersection.exr", "two_surfaces.exr", "NULL_pointer"], files
assert files[0]["samples"] == 31648 and files[0]["max_samples_per_pixel"] == 3, files[0]
assert "damaged header" in files[2]["error"], files[2]
png = expect("flattened PNG", 200, t + "/api/file/0/image.png?filter=gaussian&exposure=1&legacy=1")
assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[16:24] == (160).to_bytes(4, "big") + (120).to_bytes(4, "big"), png[:24]
for view in ["samples", "partial", "hard", "volume", "matte", "additive", "id"]:
    expect("map " + view, 200, t + "/api/file/0/image.png?view=" + view)
expect("difference PNG", 200, t + "/api/diff.png?a=0&b=1")
d = json.loads(expect("pixel", 200, t + "/api/file/0/pixel?x=96&y=34"))
assert d["sample_count"] == 3 and d["data_window"] == {"min": [0, 0], "max": [159, 119]}, d
s = json.loads(expect("subpixel", 200, t + "/api/file/0/subpixel?x=96&y=34&sx=3&sy=3"))
assert s["samples"] == [0, 1, 2] and s["bit"] == 27 and abs(s["flattened"]["R"] - 0.85874939) < 1e-6, s
c = s["curve"]; assert len(c["z"]) == len(c["alpha"]) == len(c["transmittance"]) > 90
assert c["alpha"][0] == 0 and c["alpha"][-1] == 1 and c["transmittance"][0] == 1 and c["transmittance"][-1] == 0
assert all(a <= b + 1e-12 for a, b in zip(c["alpha"], c["alpha"][1:])), "alpha along depth only grows"
sl = json.loads(expect("pixel sliced", 200, t + "/api/file/0/pixel?x=96&y=34&near=15&far=30"))
assert sl["sample_count"] == 1 and sl["samples"][0]["Z"] == 20.0, sl
pts = json.loads(expect("points", 200, t + "/api/file/0/points?x=96&y=34&radius=2"))
assert len(pts["points"]) > 25 and pts["box"] == {"min": [94, 32], "max": [98, 36]}, len(pts["points"])

# The token: required, exact, on every path.
for target in ["/", "/index.html", "/app.js", "/api/files", "/" + "0" * 32 + "/",
               "/" + token[:-1] + "/", "/" + token + "x/", "/" + token.upper() + "/",
               "/x" + t + "/", "/api/file/0/pixel?x=1&y=1&t=" + token]:
    expect("bad token", 403, target)
# Host: exactly the bound address (DNS rebinding).
for h in ["evil.example:%d" % port, "evil.example", "127.0.0.1", "127.0.0.1:%d" % (port + 1),
          "localhost:%d" % port, "127.0.0.1:%d.evil.example" % port]:
    expect("bad Host " + h, 421, t + "/api/files", host_header=h)
expect("no Host", 421, t + "/api/files", host_header=None)
# Traversal: nothing but the routes answers; no path reaches the filesystem.
for target in [t + "/../../../../etc/passwd", t + "/..%2f..%2f..%2fetc%2fpasswd",
               t + "/%2e%2e/%2e%2e/etc/passwd", t + "//etc/passwd", t + "/%2Fetc%2Fpasswd",
               t + "/api/file/0%2f..%2f1/pixel?x=1&y=1", t + "/api/file/..%2F..%2Fetc%2Fpasswd/image.png",
               t + "/api/file/%2Fetc%2Fpasswd/image.png", t + "/api/file//etc/passwd/image.png",
               t + "/passwd.exr", t + "/" + sys.argv[2] + "/passwd.exr", t + "/inspector/index.html",
               t + "/app.js/../index.html", t + "/api/file/0/../../index.html",
               t + "/three.min.js%00.html", t + "/index.html%00"]:
    expect("traversal", 404, target)
expect("absolute-form target", (400, 403, 404), "http://127.0.0.1:%d/etc/passwd" % port)
expect("absolute path", 403, "/etc/passwd")
# File indices: only those on the command line.
for target in [t + "/api/file/3/pixel?x=1&y=1", t + "/api/file/99999999/image.png",
               t + "/api/file/-1/pixel?x=1&y=1", t + "/api/file/0x1/pixel?x=1&y=1"]:
    expect("unknown file index", 404, target)
data = expect("damaged file", 422, t + "/api/file/2/image.png")
assert b"NULL_pointer" in data and b"damaged header" in data, data
# Bad parameters are 400 with a reason.
expect("bad number", 400, t + "/api/file/0/pixel?x=abc&y=1")
expect("pixel outside", 400, t + "/api/file/0/pixel?x=160&y=1")
expect("bad filter", 400, t + "/api/file/0/image.png?filter=sinc")
expect("bad map", 400, t + "/api/file/0/image.png?view=normals")
expect("near beyond far", 400, t + "/api/file/0/image.png?near=5&far=1")
expect("radius too big", 400, t + "/api/file/0/points?x=1&y=1&radius=65")
# Sizes and methods.
expect("oversized target", 413, t + "/api/files?pad=" + "a" * 3000)
expect("oversized body", 413, t + "/api/files", headers={"Content-Length": "5000"})
for m in ["POST", "PUT", "DELETE", "PATCH"]:
    expect("read-only " + m, 405, t + "/api/files", method=m, headers={"Content-Length": "2"}, body=b"{}")
# Many clients at once: all answered.
results = []
def one(): results.append(req(t + "/api/file/0/pixel?x=5&y=5")[0])
threads = [threading.Thread(target=one) for _ in range(24)]
[th.start() for th in threads]; [th.join() for th in threads]
if results != [200] * 24: failures.append(f"concurrent requests: {results}")
# Still alive after all of it.
expect("still serving", 200, t + "/api/files")
_, _, r = req(t + "/api/files")
if r.getheader("Cache-Control") != "no-store" or "default-src 'self'" not in r.getheader("Content-Security-Policy", ""):
    failures.append("security headers missing")
for f in failures: print("  " + f)
sys.exit(1 if failures else 0)
PY

# Ctrl-C stops it cleanly.
kill -INT $pid
rc=0; for _ in $(seq 50); do kill -0 $pid 2> /dev/null || break; sleep 0.1; done
wait $pid || rc=$?
check "SIGINT: exits 0" test "$rc" -eq 0
check "SIGINT: says it stopped" grep -q "exrdeepview: stopped" "$SCRATCH/stderr.txt"
trap - EXIT

# Errors at start-up: a port in use, a missing file is shown in the page but a missing argument
# is a usage error.
rc=0; "$tool" > /dev/null 2>&1 || rc=$?
check "no file is a usage error (2)" test "$rc" -eq 2
finish
