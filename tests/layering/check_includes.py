#!/usr/bin/env python3
"""Checks that dependencies point one way: tools and bindings -> renderer -> libdeep.

Every #include of a project header in libdeep/, renderer/, tools/ and python/ is resolved to the
part it comes from (a quoted name: the including file's folder first, then the project's header
folders; <deep/...>: libdeep) and checked against the allowed directions. Unit tests beside the
sources (*_test.cpp) may also include the test support headers in tests/support.

    check_includes.py ROOT          exit 1 and one line a violation when any
    check_includes.py --self-test   plants violations in a scratch tree and expects them found
"""
import os
import re
import sys
import tempfile

PARTS = ("libdeep", "renderer", "tools", "python", "tests")
# What each part may include, besides itself.
ALLOWED = {
    "libdeep": set(),
    "renderer": {"libdeep"},
    "tools": {"renderer", "libdeep"},
    "python": {"renderer", "libdeep"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')
SOURCES = (".h", ".hpp", ".cpp", ".cc")


def part_of(root, path):
    rel = os.path.relpath(path, root).split(os.sep)
    return rel[0] if rel[0] in PARTS else None


def header_index(root):
    """Base name -> the project headers of that name (outside the include/deep public folder)."""
    index = {}
    for part in PARTS:
        for folder, _, files in os.walk(os.path.join(root, part)):
            for f in files:
                if f.endswith((".h", ".hpp")):
                    index.setdefault(f, []).append(os.path.join(folder, f))
    return index


def violations(root):
    index = header_index(root)
    found = []
    for part in ALLOWED:
        for folder, _, files in os.walk(os.path.join(root, part)):
            for f in files:
                if not f.endswith(SOURCES):
                    continue
                path = os.path.join(folder, f)
                allowed = ALLOWED[part] | {part}
                if f.endswith("_test.cpp"):
                    allowed = allowed | {"tests"}
                with open(path, encoding="utf-8", errors="replace") as src:
                    for n, line in enumerate(src, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        kind, name = m.groups()
                        if kind == "<":
                            if name.startswith("deep/"):
                                continue  # libdeep's public headers: allowed everywhere
                            continue      # system and third-party headers
                        local = os.path.normpath(os.path.join(folder, name))
                        if os.path.exists(local):
                            targets = [local]
                        else:
                            targets = index.get(os.path.basename(name), [])
                        for t in targets[:1] if len(targets) == 1 else targets:
                            tp = part_of(root, t)
                            if tp and tp not in allowed:
                                found.append("%s:%d: includes \"%s\" from %s/ (%s may use %s)" % (
                                    os.path.relpath(path, root), n, name, tp, part,
                                    ", ".join(sorted(allowed - {part})) or "nothing else"))
    return found


def self_test():
    with tempfile.TemporaryDirectory() as root:
        def write(rel, text):
            p = os.path.join(root, rel)
            os.makedirs(os.path.dirname(p), exist_ok=True)
            with open(p, "w") as f:
                f.write(text)
        write("renderer/src/render.h", "#pragma once\n")
        write("tools/common/cli.h", "#pragma once\n")
        write("tests/support/compare.h", "#pragma once\n")
        write("libdeep/src/ok.cpp", '#include <deep/flatten.h>\n#include "op_support.h"\n')
        write("libdeep/src/op_support.h", "#pragma once\n")
        write("libdeep/src/ok_test.cpp", '#include "compare.h"\n')
        write("libdeep/src/bad.cpp", '#include "render.h"\n')
        write("libdeep/src/bad2.cpp", '#include "compare.h"\n')
        write("renderer/src/bad.cpp", '#include "cli.h"\n#include "render.h"\n')
        write("tools/x/main.cpp", '#include "render.h"\n#include "cli.h"\n')
        got = sorted(v.split(":")[0] for v in violations(root))
        want = ["libdeep/src/bad.cpp", "libdeep/src/bad2.cpp", "renderer/src/bad.cpp"]
        if got != want:
            print("check_includes self-test: found %s, expected %s" % (got, want))
            return 1
    print("check_includes self-test: the planted violations are found")
    return 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    root = os.path.abspath(sys.argv[1])
    found = violations(root)
    for v in found:
        print(v)
    if found:
        print("%d include(s) against the direction tools -> renderer -> libdeep" % len(found))
        return 1
    print("includes: every part depends only on the parts below it")
    return 0


if __name__ == "__main__":
    sys.exit(main())
