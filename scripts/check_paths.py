#!/usr/bin/env python3
"""Fails if a file of the repository reads anything outside the repository.

Every tracked file (git ls-files; without git, every file below the root but build trees
and node_modules) is scanned for the name of the sibling data folder (SIBLING below) and for relative paths (`../` runs)
that, resolved from the file's own folder, leave the repository. The fuzz and
hostile-input corpora are left out: escaping paths are what they test; so are the hostile
names tests feed the loaders (HOSTILE below) and any line that says `hostile` (a test's
comment naming a deliberate escape). Prints each
offence as FILE:LINE: PATH and exits 1, or prints `paths: N files, 0 outside` and exits 0.
"""
import os
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXCLUDED = ("fuzz/corpus/", "fuzz/regressions/", "fuzz/hostile/")
SKIP_DIRS = {".git", "node_modules", "build", "build-asan"}
SIBLING = "/".join(["..", "shared"])  # spelled so that no file, this one included, names it
HOSTILE = {"../../x"}  # a name the loaders must refuse (tests/test_scenario.cpp, test_sim.cpp)
RELATIVE = re.compile(r"(?<![\w.])((?:\.\./)+)([\w.\-/]*)")


def files():
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z"], capture_output=True, check=True).stdout
        return [p for p in out.decode().split("\0") if p]
    except (OSError, subprocess.CalledProcessError):
        found = []
        for d, dirs, names in os.walk(ROOT):
            dirs[:] = [x for x in dirs if x not in SKIP_DIRS and not x.startswith("build")]
            found += [os.path.relpath(os.path.join(d, n), ROOT) for n in names]
        return found


def scan():
    bad, count = [], 0
    for rel in files():
        if rel.startswith(EXCLUDED) or rel == "scripts/check_paths.py":
            continue
        path = ROOT / rel
        try:
            text = path.read_bytes()
        except OSError:
            continue
        if b"\0" in text:
            continue
        count += 1
        for n, line in enumerate(text.decode("utf-8", "replace").splitlines(), 1):
            if SIBLING in line:
                bad.append(f"{rel}:{n}: names {SIBLING}")
                continue
            if "hostile" in line.lower():
                continue
            for m in RELATIVE.finditer(line):
                if m.group(0) in HOSTILE:
                    continue
                target = (path.parent / (m.group(1) + m.group(2))).resolve()
                if target != ROOT and ROOT not in target.parents:
                    bad.append(f"{rel}:{n}: {m.group(0)} leaves the repository")
    return bad, count


def self_test():
    """The check catches what it is for: a tree with both offences and one clean file."""
    global ROOT
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        ROOT = pathlib.Path(d).resolve()
        (ROOT / "sub").mkdir()
        (ROOT / "sub" / "a.yaml").write_text("urdf: ../../" + SIBLING + "/data/urdf/baxter.urdf\n")
        (ROOT / "sub" / "b.cmake").write_text("set(x ${CMAKE_SOURCE_DIR}/../../elsewhere/data)\n../../outside.txt\n")
        (ROOT / "sub" / "c.txt").write_text("../sub/c.txt stays inside\n")
        bad, count = scan()
    expected = ["sub/a.yaml:1: names " + SIBLING, "sub/b.cmake:1: ../../elsewhere/data leaves the repository",
                "sub/b.cmake:2: ../../outside.txt leaves the repository"]
    ok = count == 3 and sorted(bad) == expected
    print(f"paths self-test: {'ok' if ok else 'FAILED'}: {bad}")
    return 0 if ok else 1


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    if sys.argv[1:]:
        global ROOT
        ROOT = pathlib.Path(sys.argv[1]).resolve()
    bad, count = scan()
    for b in bad:
        print(b)
    print(f"paths: {count} files, {len(bad)} outside")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
