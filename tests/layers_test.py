#!/usr/bin/env python3
"""The layers of docs/architecture.md: a file of a folder includes tofsim headers only from its
own folder and the folders before it, so that no two folders include each other.

    tests/layers_test.py SOURCE_DIR
"""
import os
import re
import sys

# Each folder may include the ones before it ("top" is the simulator and render job, at the
# top of src/ and include/tof/).
ORDER = ["core", "anim", "scene", "import", "render", "sensor", "io", "top", "viewer"]
INCLUDE = re.compile(r'\s*#\s*include\s+"tof/(?:([a-z_]+)/)?[a-z_]+\.h"')


def folder_of(relative):
    parts = relative.split("/")
    if parts[0] == "include":  # include/tof/FOLDER/x.h or include/tof/x.h
        return parts[2] if len(parts) > 3 else "top"
    return parts[1] if len(parts) > 2 else "top"  # src/FOLDER/... or src/x.cpp


def main(root):
    problems = []
    files = 0
    for base in ("include/tof", "src"):
        for directory, _, names in os.walk(os.path.join(root, base)):
            for name in names:
                if not name.endswith((".h", ".cpp")):
                    continue
                path = os.path.join(directory, name)
                relative = os.path.relpath(path, root)
                here = folder_of(relative)
                if here not in ORDER:
                    problems.append(f"{relative}: folder '{here}' has no place in the layers")
                    continue
                files += 1
                with open(path, encoding="utf-8", errors="replace") as f:
                    for number, line in enumerate(f, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        there = m.group(1) or "top"
                        if there not in ORDER:
                            problems.append(f"{relative}:{number}: includes from unknown folder '{there}'")
                        elif ORDER.index(there) > ORDER.index(here):
                            problems.append(f"{relative}:{number}: {here}/ includes {there}/, a layer above it")
    for p in problems:
        print(p)
    print(f"layers: {files} files, {len(problems)} problem(s)")
    return 1 if problems or files == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
