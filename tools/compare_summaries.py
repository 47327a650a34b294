#!/usr/bin/env python3
"""Compares two phasesync-sim output trees (for example ./scripts/run.sh's out/ before and after a
change): every summary.json as parsed JSON (key order free; numbers compared by value; keys named
like wall times ignored), every table.md as text (the "wall time N s" of its closing line masked,
with a merge's "(sum over K shards)"), and every trials.csv / curves.csv as text (the
"# wall_time_s=" preamble line ignored).

  python3 tools/compare_summaries.py BASELINE_DIR NEW_DIR [--ignore-key KEY ...] [--no-csv]
      [--alias BASELINE_TEXT=NEW_TEXT ...]

--alias maps text that differs for a known reason, such as the checkout a policy path points into
(--alias /work/main=/work/wt/i12): NEW_TEXT in the new tree's files reads as BASELINE_TEXT.

Prints one line per compared file and one per difference; exits 0 when all match, 1 on any
difference or a file present on one side only, 2 on bad arguments. Python 3 standard library only.
"""
import argparse
import json
import os
import re
import sys

DEFAULT_IGNORED_KEYS = ("wall_time_s",)
WALL_TIME_IN_TABLE = re.compile(r"wall time [0-9.]+ s( \(sum over [0-9]+ shards\))?")
WALL_TIME_IN_CSV = re.compile(r"^# wall_time_s=.*$", re.MULTILINE)


def find_files(root, names):
    found = set()
    for dirpath, _, files in os.walk(root):
        for f in files:
            if f in names:
                found.add(os.path.relpath(os.path.join(dirpath, f), root))
    return found


def same_number(a, b):
    return a == b or (a != a and b != b)  # NaN cannot occur in JSON, but stay total


def diff_json(a, b, path, ignored, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in ignored:
                continue
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only in {'new' if k not in a else 'baseline'}")
                continue
            diff_json(a[k], b[k], f"{path}/{k}", ignored, out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} items vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            diff_json(x, y, f"{path}[{i}]", ignored, out)
    elif isinstance(a, bool) or isinstance(b, bool):
        if type(a) is not type(b) or a != b:
            out.append(f"{path}: {a!r} vs {b!r}")
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if not same_number(a, b):
            out.append(f"{path}: {a!r} vs {b!r}")
    elif a != b or type(a) is not type(b):
        out.append(f"{path}: {a!r} vs {b!r}")


def diff_text(a, b, out):
    la, lb = a.splitlines(), b.splitlines()
    if len(la) != len(lb):
        out.append(f"{len(la)} lines vs {len(lb)}")
    for i, (x, y) in enumerate(zip(la, lb)):
        if x != y:
            out.append(f"line {i + 1}: {x!r} vs {y!r}")
            if len(out) > 20:
                out.append("...")
                return


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def compare_file(rel, base, new, ignored, aliases):
    a, b = os.path.join(base, rel), os.path.join(new, rel)
    ta, tb = read(a), read(b)
    for old_text, new_text in aliases:
        tb = tb.replace(new_text, old_text)
    out = []
    name = os.path.basename(rel)
    if name.endswith(".json"):
        try:
            ja, jb = json.loads(ta), json.loads(tb)
        except ValueError as e:
            return [f"not JSON: {e}"]
        diff_json(ja, jb, "", ignored, out)
    elif name == "table.md":
        diff_text(WALL_TIME_IN_TABLE.sub("wall time * s", ta),
                  WALL_TIME_IN_TABLE.sub("wall time * s", tb), out)
    else:
        diff_text(WALL_TIME_IN_CSV.sub("", ta), WALL_TIME_IN_CSV.sub("", tb), out)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("baseline", metavar="BASELINE_JSON", help="the reference summary.json")
    p.add_argument("new", metavar="NEW_JSON", help="the summary.json compared with it")
    p.add_argument("--ignore-key", action="append", default=list(DEFAULT_IGNORED_KEYS),
                   help="JSON key ignored at any depth (default: wall_time_s)")
    p.add_argument("--no-csv", action="store_true", help="compare summaries and tables only")
    p.add_argument("--alias", action="append", default=[], metavar="BASELINE_TEXT=NEW_TEXT",
                   help="read NEW_TEXT in the new tree as BASELINE_TEXT")
    args = p.parse_args()
    aliases = []
    for a in args.alias:
        if "=" not in a:
            print(f"compare_summaries: --alias {a}: expected BASELINE_TEXT=NEW_TEXT", file=sys.stderr)
            return 2
        aliases.append(tuple(a.split("=", 1)))
    for d in (args.baseline, args.new):
        if not os.path.isdir(d):
            print(f"compare_summaries: {d}: not a directory", file=sys.stderr)
            return 2
    names = {"summary.json", "table.md"} | (set() if args.no_csv else {"trials.csv", "curves.csv"})
    fa, fb = find_files(args.baseline, names), find_files(args.new, names)
    differences = 0
    for rel in sorted(fa | fb):
        if rel not in fa or rel not in fb:
            print(f"ONLY IN {'new' if rel not in fa else 'baseline'}  {rel}")
            differences += 1
            continue
        out = compare_file(rel, args.baseline, args.new, set(args.ignore_key), aliases)
        print(f"{'DIFFERENT' if out else 'same     '}  {rel}")
        for line in out:
            print(f"    {line}")
        differences += bool(out)
    print(f"{len(fa | fb)} file(s) compared, {differences} with differences")
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main())
