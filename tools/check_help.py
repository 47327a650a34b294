#!/usr/bin/env python3
"""Checks the --help text of a CLI11 program (and of its subcommands): every option and positional
has a description, a typed placeholder (not CLI11's TEXT) and, when a default is shown next to a
stated range, a default inside that range.

    check_help.py PROGRAM [SUBCOMMAND ...]

Runs `PROGRAM --help` and `PROGRAM SUBCOMMAND --help` for each SUBCOMMAND, prints one line per
problem (program, option, what is wrong) and exits 1 if there was any, else prints a count and
exits 0. The ranges it reads are CLI11's own ("INT in [1 - 256]") and add_number_option's
("(an integer in [1, 256])", sim/include/phasesync_sim/strict_number.hpp).
"""

import re
import subprocess
import sys

# CLI11 2.x pads "  --name TYPE:VALIDATOR=DEFAULT" to column 30 and starts the description
# there; a wider left part ends its line, and the description follows on the next line, indented
# by 30 spaces (as are a description's own further lines).
COLUMN = 30
RANGE_CLI11 = re.compile(r"in \[(?P<lo>[-+0-9.eE]+) - (?P<hi>[-+0-9.eE]+)\]")
RANGE_SIM = re.compile(r"in \[(?P<lo>[-+0-9.eE]+), (?P<hi>[-+0-9.eE]+)\]")


def options(help_text):
    """(left part, description) of every option and positional line."""
    lines = help_text.splitlines()
    out = []
    in_section = False
    for i, line in enumerate(lines):
        if re.match(r"^(Options|Positionals):\s*$", line):
            in_section = True
            continue
        if re.match(r"^\S", line):
            in_section = False
            continue
        if not in_section or not line.strip() or not line.startswith("  ") or line[2] == " ":
            continue
        following = lines[i + 1] if i + 1 < len(lines) else ""
        if re.match(r"^ {%d}\S" % COLUMN, following) and (len(line) < COLUMN or
                                                          line[COLUMN - 1] != " "):
            out.append((line.strip(), following.strip()))
        else:
            out.append((line[:COLUMN].strip(), line[COLUMN:].strip()))
    return out


def problems(program, help_text):
    found = []
    for left, desc in options(help_text):
        name = left.split()[0]
        if name.startswith("-h,--help") or name == "--version":
            continue
        words = left.split()[1:]
        placeholder = " ".join(words)
        if not desc:
            found.append(f"{program}: {name}: no description")
        if re.search(r"\bTEXT\b", placeholder):
            found.append(f"{program}: {name}: placeholder TEXT (give ->type_name)")
        default = None
        m = re.search(r"=(\S+)", placeholder)
        if m:
            default = m.group(1)
        rng = RANGE_CLI11.search(placeholder) or RANGE_SIM.search(desc)
        if default is not None and rng:
            # A list option (CLI11 shows its default as [a,b,c]): the range holds for each element.
            elements = default.strip("[]").split(",") if default.startswith("[") else [default]
            for element in elements:
                try:
                    value = float(element)
                except ValueError:
                    found.append(f"{program}: {name}: default '{default}' is not a number in "
                                 f"[{rng.group('lo')}, {rng.group('hi')}]")
                    break
                if not float(rng.group("lo")) <= value <= float(rng.group("hi")):
                    found.append(f"{program}: {name}: default {default} outside "
                                 f"[{rng.group('lo')}, {rng.group('hi')}]")
                    break
    return found


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    program, subcommands = argv[1], argv[2:]
    found = []
    checked = 0
    for sub in [None] + subcommands:
        cmd = [program] + ([sub] if sub else []) + ["--help"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        label = " ".join(cmd[:-1])
        if r.returncode != 0:
            found.append(f"{label} --help: exit {r.returncode}: {r.stderr.strip()[:200]}")
            continue
        opts = options(r.stdout)
        if not opts:
            found.append(f"{label} --help: no options found in the help text")
        checked += len(opts)
        found += problems(label, r.stdout)
    for p in found:
        print(p)
    if found:
        return 1
    print(f"help text: {checked} options of {len(subcommands) + 1} command(s) checked, no problem")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
