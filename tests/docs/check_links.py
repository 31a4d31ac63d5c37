#!/usr/bin/env python3
"""Checks that the relative links of the project's Markdown resolve.

Every tracked *.md (git ls-files; every *.md under ROOT when ROOT is not a git work tree) is read
for inline links and images, [text](path) and ![alt](path), and reference definitions
([name]: path). A link with a scheme (http:, https:, mailto:, ...), a bare #anchor or an absolute
path is skipped; a relative one, without its #anchor or ?query, must name a file or folder that
exists, taken from the folder of the page. Fenced code blocks and `code spans` are not read.

    check_links.py ROOT          exit 1 and one line a dangling link when any
    check_links.py --self-test   plants dangling links in a scratch tree and expects them found
"""
import os
import re
import subprocess
import sys
import tempfile
from urllib.parse import unquote

INLINE = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*(<[^>]*>|[^)\s]+)(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*(<[^>]*>|\S+)")
SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")
FENCE = re.compile(r"^\s{0,3}(```|~~~)")
CODE_SPAN = re.compile(r"(`+).*?\1")


def markdown_files(root):
    """The tracked *.md files of ROOT, relative to it."""
    if os.path.exists(os.path.join(root, ".git")):
        out = subprocess.run(["git", "-C", root, "ls-files", "-z", "--", "*.md"], check=True,
                             capture_output=True).stdout.decode()
        return sorted(p for p in out.split("\0") if p)
    found = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if not d.startswith(".")]
        found += [os.path.relpath(os.path.join(folder, f), root) for f in files if f.endswith(".md")]
    return sorted(found)


def links(text):
    """(line number, target) of every link outside code."""
    fenced = None
    for n, line in enumerate(text.splitlines(), 1):
        fence = FENCE.match(line)
        if fence:
            if fenced is None:
                fenced = fence.group(1)
            elif fence.group(1) == fenced:
                fenced = None
            continue
        if fenced:
            continue
        line = CODE_SPAN.sub("", line)
        for m in INLINE.finditer(line):
            yield n, m.group(1)
        m = REFERENCE.match(line)
        if m:
            yield n, m.group(1)


def dangling(root):
    found = []
    for page in markdown_files(root):
        with open(os.path.join(root, page), encoding="utf-8", errors="replace") as f:
            text = f.read()
        for n, target in links(text):
            target = target.strip("<>")
            if not target or target.startswith(("#", "/")) or SCHEME.match(target):
                continue
            path = unquote(re.split(r"[#?]", target, maxsplit=1)[0])
            if not path:
                continue
            resolved = os.path.normpath(os.path.join(root, os.path.dirname(page), path))
            if not os.path.exists(resolved):
                found.append("%s:%d: link to %s: no such file" % (page, n, target))
    return found


def self_test():
    with tempfile.TemporaryDirectory() as root:
        def write(rel, text):
            p = os.path.join(root, rel)
            os.makedirs(os.path.dirname(p), exist_ok=True)
            with open(p, "w") as f:
                f.write(text)
        write("docs/guide.md", "# Guide\n\n[results](results/page.md), ![plot](results/plot.png),\n"
              "[anchor](#guide), [web](https://example.org/x.md), [here](guide.md#guide)\n"
              "`[in code](missing-in-span.md)`\n\n```\n[in a fence](missing-in-fence.md)\n```\n"
              "[gone](results/gone.md) and ![gone plot](plot.png)\n")
        write("docs/results/page.md", "[guide](../guide.md), [folder](../results/)\n"
              "[old path](guide.md#x)\n\n[ref]: ../missing-ref.md\n")
        write("docs/results/plot.png", "")
        write("README.md", "[docs](docs/guide.md), [moved](docs/page.md)\n")
        got = sorted(dangling(root))
        want = ["README.md:1: link to docs/page.md: no such file",
                "docs/guide.md:10: link to results/gone.md: no such file",
                "docs/guide.md:10: link to plot.png: no such file",
                "docs/results/page.md:2: link to guide.md#x: no such file",
                "docs/results/page.md:4: link to ../missing-ref.md: no such file"]
        if got != sorted(want):
            print("check_links self-test: found %s, expected %s" % (got, sorted(want)))
            return 1
    print("check_links self-test: the planted dangling links are found, the good ones pass")
    return 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    root = os.path.abspath(sys.argv[1])
    if not os.path.isdir(root):
        print("check_links: %s: not a folder" % sys.argv[1])
        return 2
    found = dangling(root)
    for v in found:
        print(v)
    if found:
        print("%d dangling link(s) in the Markdown" % len(found))
        return 1
    print("links: every relative link in the Markdown resolves")
    return 0


if __name__ == "__main__":
    sys.exit(main())
