#!/usr/bin/env python3
"""The docs' code snippets are complete programs that run (README.md, docs/*.md).

A snippet in a Markdown file is marked by a comment on the line before its code block:

    <!-- snippet: examples/snippets/impact_plan.cpp; prints: v_plus = (-1.550312, -->

with the path of the program, relative to the repository, and (optional) the text its
output must contain (everything after "prints: ", to the end of the comment; " ... "
stands for anything, the parts in order). Checks:

  1. each marked block is the file's text, verbatim;
  2. no C++ or Python block is unmarked;
  3. with --run BUILD_DIR: each C++ snippet's program (BUILD_DIR/examples/snippets/
     snippet_<name>) and each Python snippet (/usr/bin/python3, PYTHONPATH=BUILD_DIR/python)
     runs in a fresh temporary folder, exits 0 and prints its "prints:" text.

Exit status 0 when every check passes, 1 otherwise (each failure named).
"""
import os
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
# every C++ / Python block of README.md and docs/*.md is a snippet
MARK = re.compile(r"<!-- snippet: (?P<path>[^;>]+?)(?:; prints: (?P<prints>.*?))? -->\s*\n```(?P<lang>\w*)\n(?P<body>.*?)```",
                  re.S)
BLOCK = re.compile(r"^```(cpp|c\+\+|python|py)\s*$", re.M)


def snippets(doc):
    text = doc.read_text(encoding="utf-8")
    found = [m for m in MARK.finditer(text)]
    marked_starts = {text.index("```", m.start()) for m in found}
    unmarked = [text.count("\n", 0, b.start()) + 1 for b in BLOCK.finditer(text) if b.start() not in marked_starts]
    return found, unmarked


def run(path, prints, build):
    with tempfile.TemporaryDirectory(prefix="snippet-") as tmp:
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
        if path.suffix == ".py":
            env["PYTHONPATH"] = str(pathlib.Path(build) / "python")
            cmd = ["/usr/bin/python3", str(ROOT / path)]
        else:
            cmd = [str(pathlib.Path(build) / "examples" / "snippets" / f"snippet_{path.stem}")]
        try:
            p = subprocess.run(cmd, cwd=tmp, env=env, capture_output=True, text=True, timeout=300)
        except (OSError, subprocess.TimeoutExpired) as e:
            return f"{path}: did not run: {e}"
        if p.returncode != 0:
            return f"{path}: exit status {p.returncode}: {p.stderr.strip()[-400:]}"
        at = 0
        for part in prints.split(" ... ") if prints else []:  # " ... ": anything between, in order
            at = p.stdout.find(part, at)
            if at < 0:
                return f"{path}: the output lacks {part!r} (of {prints!r}): {p.stdout.strip()[-400:]!r}"
            at += len(part)
    return None


def main(argv):
    build = os.path.abspath(argv[argv.index("--run") + 1]) if "--run" in argv else None
    failures, count = [], 0
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        found, unmarked = snippets(doc)
        rel = doc.relative_to(ROOT).as_posix()
        failures += [f"{rel}:{line}: a code block that is not a snippet (mark it <!-- snippet: FILE -->)"
                     for line in unmarked]
        for m in found:
            count += 1
            path = pathlib.Path(m["path"].strip())
            f = ROOT / path
            if not f.is_file():
                failures.append(f"{rel}: snippet {path} does not exist")
                continue
            if m["body"] != f.read_text(encoding="utf-8"):
                failures.append(f"{rel}: the block marked {path} is not the file's text")
            if build:
                why = run(path, (m["prints"] or "").strip(), build)
                if why:
                    failures.append(f"{rel}: {why}")
    for f in failures:
        print("FAIL " + f)
    print(f"RESULT snippets checked={count} ran={count if build else 0} failures={len(failures)}")
    return 1 if failures or count == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
