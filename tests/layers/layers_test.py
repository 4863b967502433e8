"""The layers of sim/ (ARCHITECTURE.md): twin <- harness <- studies.

Each source of sim/CMakeLists.txt's libraries twip_link, twip_twin,
twip_harness and twip_studies may include the headers of its own library
and of those below it, never of one above; render/ may not include the
studies. A header belongs to the library of the .cc of its name; the
header-only ones are listed here. Exit 1 naming every include that breaks
the order.
    python3 tests/layers/layers_test.py SOURCE_DIR
"""
import pathlib
import re
import sys

ORDER = ["twip_link", "twip_twin", "twip_harness", "twip_studies"]
HEADER_ONLY = {
    "robot_clock.h": "twip_link",
    "mujoco_ptr.h": "twip_twin", "output_file.h": "twip_twin", "parallel.h": "twip_twin",
    "scenario_json.h": "twip_twin",
    "run_observer.h": "twip_harness",
}


def main():
    src = pathlib.Path(sys.argv[1])
    cmake = (src / "sim" / "CMakeLists.txt").read_text()
    layer = dict(HEADER_ONLY)
    for lib, files in re.findall(r"add_library\((twip_\w+) STATIC ([^)]*)\)", cmake):
        if lib not in ORDER:
            sys.exit(f"sim/CMakeLists.txt: library {lib} is not one of the layers {ORDER}: add it here")
        for f in files.split():
            layer[f] = lib
            layer[f.replace(".cc", ".h")] = lib
    files = sorted(p.name for p in (src / "sim").glob("*.[ch]*"))
    unassigned = [f for f in files if f not in layer]
    bad = [f"sim/{f}: in no library of sim/CMakeLists.txt (nor HEADER_ONLY here)" for f in unassigned]
    include = re.compile(r'#include "sim/(\w+\.h)"')
    for f in files:
        if f not in layer:
            continue
        rank = ORDER.index(layer[f])
        for h in include.findall((src / "sim" / f).read_text()):
            if h in layer and ORDER.index(layer[h]) > rank:
                bad.append(f"sim/{f} ({layer[f]}) includes sim/{h} ({layer[h]}), a layer above it")
    for p in sorted((src / "render").glob("*.[ch]*")):
        for h in include.findall(p.read_text()):
            if layer.get(h) == "twip_studies":
                bad.append(f"render/{p.name} includes sim/{h} (twip_studies): render/ sits below the studies")
    if bad:
        print("\n".join(bad))
        sys.exit(1)
    print(f"{len(files)} files of sim/ in {len(ORDER)} layers, every include downwards")


if __name__ == "__main__":
    main()
