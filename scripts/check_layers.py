#!/usr/bin/env python3
"""Fails when a module includes a module it does not link: the build holds the layers.

Reads the layer table the build writes (juggler_layers.txt: `module: the modules it may
use`, made from the juggler_add_module() calls of CMakeLists.txt, so the table has one
source), then every header under include/juggler/<module>/ and every source under
src/<module>/, and checks each `#include <juggler/X/...>` (or "juggler/X/...") against it.
Usage: check_layers.py SOURCE_DIR LAYERS_FILE. Prints each offence and exits 1, or prints
`layers: N modules, M files, 0 offences`.
"""
import pathlib
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]juggler/([a-z_]+)/')


def main():
    root, table = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    reach = {}
    for line in table.read_text().splitlines():
        if ":" in line:
            module, deps = line.split(":", 1)
            reach[module.strip()] = set(deps.split())
    bad, files = [], 0
    for module, allowed in sorted(reach.items()):
        for base in (root / "include" / "juggler" / module, root / "src" / module):
            for path in sorted(base.rglob("*")) if base.is_dir() else []:
                if path.suffix not in (".h", ".hpp", ".cpp"):
                    continue
                files += 1
                for n, line in enumerate(path.read_text().splitlines(), 1):
                    m = INCLUDE.match(line)
                    if m and m.group(1) not in allowed:
                        bad.append(f"{path.relative_to(root)}:{n}: {module} includes {m.group(1)}, "
                                   f"which it does not link (it may use: {' '.join(sorted(allowed))})")
    for b in bad:
        print(b)
    print(f"layers: {len(reach)} modules, {files} files, {len(bad)} offences")
    return 1 if bad or not reach else 0


if __name__ == "__main__":
    sys.exit(main())
