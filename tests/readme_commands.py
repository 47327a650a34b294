#!/usr/bin/env python3
"""Runs the README's shell blocks as a user would after the README's two commands (CTest
readme_commands, label readme).

    readme_commands.py --source REPO --build BUILD_DIR

A temporary folder stands in for the clone: every top-level entry of REPO is linked into it, and
`build` links to BUILD_DIR (the tree run.sh would have built; CTest's own). HOME is a folder inside
it, so an install to "$HOME/.local" stays there. Then, in README order:

- a ```sh block runs with `bash -euo pipefail`, in the temporary folder; a failing command fails
  the test with the block's README line;
- a ```cpp block right after `<!-- readme-test: file NAME -->` is appended to NAME (the C++ quick
  start becomes main.cpp, which a later block compiles against the installed package);
- a ```sh block right after `<!-- readme-test: skip (why) -->` is not run: the two commands
  themselves, the full studies (minutes each), what reads run.sh's out/ or rebuilds its build/.
  The reason is required, and printed.

Other blocks (cmake, python, output listings) are not shell commands; the Python quick start has
its own test (tests/python/test_readme.py). The temporary folder is removed at the end.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

FENCE = re.compile(r"^```(\w*)\s*$")
MARKER = re.compile(r"^<!-- readme-test: (skip \((?P<why>[^)]+)\)|file (?P<file>[\w.]+)) -->$")


def blocks(readme):
    """(line number, language, marker match or None, text) of every fenced block."""
    lines = readme.splitlines()
    out = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start = i
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        before = next((lines[k] for k in range(start - 1, -1, -1) if lines[k].strip()), "")
        marker = MARKER.match(before.strip())
        if before.strip().startswith("<!-- readme-test") and not marker:
            raise SystemExit(f"README.md:{start}: malformed marker {before.strip()!r} (expected "
                             "'<!-- readme-test: skip (why) -->' or "
                             "'<!-- readme-test: file NAME -->')")
        out.append((start + 1, m.group(1), marker, "\n".join(lines[start + 1:j]) + "\n"))
        i = j + 1
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", required=True, help="the repository (README.md, data/, tools/)")
    ap.add_argument("--build", required=True, help="the build tree that stands for ./build")
    args = ap.parse_args()
    source = os.path.abspath(args.source)
    with open(os.path.join(source, "README.md"), encoding="utf-8") as f:
        readme = f.read()

    work = tempfile.mkdtemp(prefix="phasesync-readme-")
    try:
        for name in os.listdir(source):
            if name in ("build", "out") or name.startswith("build-") or name.startswith("."):
                continue
            os.symlink(os.path.join(source, name), os.path.join(work, name))
        os.symlink(os.path.abspath(args.build), os.path.join(work, "build"))
        home = os.path.join(work, "home")
        os.mkdir(home)
        env = dict(os.environ, HOME=home)
        ran = skipped = 0
        for line, lang, marker, text in blocks(readme):
            if marker and marker.group("file"):
                if lang != "cpp":
                    raise SystemExit(f"README.md:{line}: a 'file' marker before a {lang} block")
                with open(os.path.join(work, marker.group("file")), "a", encoding="utf-8") as f:
                    f.write(text)
                continue
            if lang != "sh":
                continue
            if marker:
                print(f"README.md:{line}: skipped ({marker.group('why')})")
                skipped += 1
                continue
            print(f"README.md:{line}: running\n{text}", flush=True)
            t0 = time.monotonic()
            r = subprocess.run(["bash", "-euo", "pipefail", "-c", text], cwd=work, env=env)
            if r.returncode != 0:
                print(f"FAILED: README.md:{line}: the block exits {r.returncode}")
                return 1
            print(f"README.md:{line}: ok in {time.monotonic() - t0:.1f} s", flush=True)
            ran += 1
        if ran == 0:
            print("FAILED: README.md has no shell block to run")
            return 1
        print(f"README shell blocks: {ran} run, {skipped} skipped with a reason")
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
