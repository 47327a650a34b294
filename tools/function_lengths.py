#!/usr/bin/env python3
"""Lists the longest function bodies in C++ sources: the lines from a function's signature to its
closing brace (lambdas count as part of the function that holds them).

  python3 tools/function_lengths.py [--top N] [--over LINES] PATH...

PATH may be files or folders (*.cpp, *.hpp, *.h, *.cc). A heuristic, not a parser: it strips
comments, strings and character literals, then takes a brace that opens at namespace or class
level after a ")" (optionally followed by const, noexcept, override, final, -> type or a
constructor's initializer list) as a function body. Exits 1 when --over is given and a function is
longer. Python 3 standard library only.
"""
import argparse
import os
import re
import sys

EXTS = (".cpp", ".hpp", ".h", ".cc")
TOKEN = re.compile(r'//[^\n]*|/\*.*?\*/|R"([^(]*)\(.*?\)\1"|"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n])*\'',
                   re.S)


def strip(text):
    def blank(m):
        return re.sub(r"[^\n]", " ", m.group(0))
    return TOKEN.sub(blank, text)


def functions(path):
    text = strip(open(path, encoding="utf-8", errors="replace").read())
    out = []
    # Stack of (kind, start line, name): kind "scope" (namespace/class/struct/enum/extern) or
    # "function" or "block" (inside a function).
    stack = []
    i, line = 0, 1
    n = len(text)
    last_stmt = 0  # index after the last ; { or } at scope level
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
        elif c == "{":
            head = text[last_stmt:i]
            inside_function = any(k != "scope" for k, _, _ in stack)
            if inside_function:
                stack.append(("block", line, ""))
            else:
                h = " ".join(head.split())
                is_scope = re.search(r"\b(namespace|class|struct|union|enum)\b[^()]*$", h) or \
                    re.search(r'\bextern\s*$', h) or h.endswith("=") or not h
                if not is_scope and ")" in h and not re.search(r"=\s*$", h):
                    name = re.findall(r"([~\w:<>]+)\s*\(", h)
                    first = head.lstrip()
                    start = line - head.count("\n") + head[:len(head) - len(first)].count("\n")
                    stack.append(("function", start, name[0] if name else "?"))
                else:
                    stack.append(("scope", line, ""))
            last_stmt = i + 1
        elif c == "}":
            if stack:
                kind, start, name = stack.pop()
                if kind == "function":
                    out.append((line - start + 1, path, start, name))
            last_stmt = i + 1
        elif c == ";":
            last_stmt = i + 1
        elif c == ":" and i + 1 < n and text[i + 1] != ":" and (i == 0 or text[i - 1] != ":"):
            # access specifiers end a statement at class level
            if re.search(r"\b(public|private|protected)\s*$", text[last_stmt:i]):
                last_stmt = i + 1
        elif c == "#" and (i == 0 or text[i - 1] == "\n"):
            j = text.find("\n", i)
            while j != -1 and text[j - 1] == "\\":
                j = text.find("\n", j + 1)
            j = n if j == -1 else j
            line += text.count("\n", i, j)
            i = j
            last_stmt = i
            continue
        i += 1
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("paths", nargs="+", metavar="PATH", help="source files or folders to scan")
    p.add_argument("--top", type=int, default=15, metavar="N",
                   help="list the N longest functions (default 15)")
    p.add_argument("--over", type=int, default=None, metavar="LINES",
                   help="list only functions longer than LINES (at most --top), and exit 1 if "
                        "there is one")
    args = p.parse_args()
    found = []
    for root in args.paths:
        files = [root] if os.path.isfile(root) else [
            os.path.join(d, f) for d, _, fs in os.walk(root) for f in fs if f.endswith(EXTS)]
        for f in sorted(files):
            found.extend(functions(f))
    found.sort(reverse=True)
    shown = [x for x in found if args.over is None or x[0] > args.over] if args.over else found
    for length, path, start, name in shown[: args.top]:
        print(f"{length:5d}  {path}:{start}  {name}")
    return 1 if args.over is not None and any(x[0] > args.over for x in found) else 0


if __name__ == "__main__":
    sys.exit(main())
