#!/usr/bin/env python3
"""Checks that vgm's includes follow docs/architecture.md's arrows: every core library shares one
the core libraries have include folders of their own, so the compiler refuses an include that
points up a core layer; the other trees share include paths through their links, and this checks
every tree (the core's too, so that a misplaced header is caught).
usage: layers.py SOURCE_DIR   (exit 1 listing each include that breaks a rule)"""
import os
import re
import sys

# Header folders (vgm/<folder>/...) by library.
CORE = {
    "common": "geometry", "io": "geometry", "camera": "geometry", "arm": "geometry",
    "stereo": "geometry", "imaging": "imaging", "algorithms": "algorithms", "sim": "sim",
}
# What each library's sources may include (besides itself and the standard library).
ALLOWED = {
    "geometry": {"geometry"},
    "imaging": {"geometry", "imaging"},
    "algorithms": {"geometry", "algorithms"},
    "sim": {"geometry", "imaging", "algorithms", "sim"},
    "storage": {"geometry", "storage"},
    "hw": {"geometry", "hw", "rpc", "v1"},
    "testbed": {"geometry", "imaging", "algorithms", "sim", "hw", "testbed"},
    "rover": {"geometry", "hw", "storage", "plan", "rpc", "v1", "rover"},
    "server": {"geometry", "imaging", "algorithms", "storage", "plan", "rpc", "v1", "server"},
}
# Source trees by library; a main.cc wires parts and may include what its program links.
TREES = [
    ("storage", "storage"), ("hw/include", "hw"), ("hw/src", "hw"),
    ("hw/testbed/include", "testbed"), ("hw/testbed/src", "testbed"),
    ("rover_daemon/include", "rover"), ("rover_daemon/src", "rover"),
    ("server/include", "server"), ("server/src", "server"),
]
INCLUDE = re.compile(r'^\s*#include "vgm/([a-z0-9_]+)/')


def layer_of_folder(folder):
    if folder in CORE:
        return CORE[folder]
    return {"storage": "storage", "hw": "hw", "testbed": "testbed", "rover": "rover",
            "server": "server", "plan": "plan", "rpc": "rpc", "v1": "v1"}.get(folder, folder)


def main():
    top = sys.argv[1]
    problems = []
    files = []
    trees = [(base + folder, library) for folder, library in CORE.items()
             for base in (f"core/{library}/include/vgm/", f"core/{library}/src/")] + TREES
    for tree, library in trees:
        for root, _, names in os.walk(os.path.join(top, tree)):
            for name in names:
                if name.endswith((".h", ".cc")) and name != "main.cc":
                    files.append((os.path.relpath(os.path.join(root, name), top), library))
    for path, library in files:
        with open(os.path.join(top, path)) as f:
            for number, line in enumerate(f, 1):
                m = INCLUDE.match(line)
                if m and layer_of_folder(m.group(1)) not in ALLOWED[library]:
                    problems.append(f"{path}:{number}: {library} includes vgm/{m.group(1)}/ "
                                    f"({layer_of_folder(m.group(1))}), which it may not")
    for p in problems:
        print(p)
    print(f"layers: {len(files)} files, {len(problems)} includes against the arrows")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
