#!/usr/bin/env python3
"""Lists the functions over 100 lines in a crate; fails on any that does not
say why it may be long.

Usage: scripts/check-function-length.py CRATE_ROOT... (e.g. src/lib.rs)

A function's length runs from its `fn` line to its closing brace, closures
and nested items included. A function may be longer only if it is a single
table, template or textbook algorithm, and says so in a line comment just
above its signature (among its doc comments and attributes):

    // long-function: one match over every CalculiX card the deck holds
"""

import re
import sys

from rust_source import line_of, matching_brace, module_tree

LIMIT = 100
FN = re.compile(r"\bfn\s+(\w+)")
MARK = "long-function:"


def body_start(code, after):
    """Offset of the `{` that opens the body of the fn whose name ends at
    `after`, or None for a declaration without a body (`;`)."""
    depth = 0  # (), [] and <> of the signature
    for k in range(after, len(code)):
        c = code[k]
        if c in "([":
            depth += 1
        elif c in ")]":
            depth -= 1
        elif c == ";" and depth == 0:
            return None
        elif c == "{" and depth == 0:
            return k
    return None


def reason(module, fn_line):
    """The `long-function:` reason written just above line `fn_line`."""
    lines = module.text.split("\n")
    k = fn_line - 2
    while k >= 0:
        t = lines[k].strip()
        if t.startswith("//") and MARK in t:
            return t.split(MARK, 1)[1].strip()
        if not (t.startswith("///") or t.startswith("#[") or t.startswith("//")):
            return None
        k -= 1
    return None


def main(roots):
    long, unexplained = [], []
    for root in roots:
        for m in module_tree(root).values():
            for f in FN.finditer(m.code):
                start = body_start(m.code, f.end())
                if start is None:
                    continue
                first = line_of(m.code, f.start())
                last = line_of(m.code, matching_brace(m.code, start))
                n = last - first + 1
                if n > LIMIT:
                    why = reason(m, first)
                    long.append((m.file, first, f.group(1), n, why))
                    if not why:
                        unexplained.append(f.group(1))
    for file, line, name, n, why in long:
        print(f"{file}:{line} {name}: {n} lines" + (f" ({why})" if why else " (no reason given)"))
    if unexplained:
        print(
            f"{len(unexplained)} function(s) over {LIMIT} lines without a reason: split them into "
            f"named steps, or, for a single table, template or textbook algorithm, say so in a "
            f"`// {MARK} ...` line above the signature",
            file=sys.stderr,
        )
        return 1
    print(f"no function over {LIMIT} lines without a reason ({len(long)} with one)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:] or ["src/lib.rs", "solver/src/lib.rs"]))
