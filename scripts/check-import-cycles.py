#!/usr/bin/env python3
"""Fails on an import cycle between the files of a crate.

Usage: scripts/check-import-cycles.py CRATE_ROOT... (e.g. src/lib.rs)

A file depends on another when it names an item of it: in a `use`
declaration or a path in the code, through `crate::`, `super::`, `self::`
or a child module's name. A re-export (`pub use child::Item;`) is not a
dependency of the file that declares it (its own code need not use the
item), and a name reached through one counts as the child's; nor is the
declaration `mod child;` a dependency. Prints each cycle (a strongly connected set of files) with the
lines that close it.
"""

import re
import sys

from rust_source import line_of, module_tree

USE = re.compile(r"\b(pub(?:\([^)]*\))?\s+)?use\s+([^;]+);")
PATH = re.compile(r"\b(crate|super)((?:\s*::\s*\w+)+)")
INLINE_MOD = re.compile(r"\bmod\s+(\w+)\s*\{")


def use_tree(text):
    """The paths of a use tree, each a list of names (`self` kept, aliases
    dropped): `a::{b, c::{d as e}}` -> [a, b], [a, c, d]."""
    tokens = re.findall(r"::|\{|\}|,|\*|\w+", text)
    pos = 0

    def tree(prefix):
        nonlocal pos
        path = list(prefix)
        while pos < len(tokens):
            t = tokens[pos]
            if t == "{":
                pos += 1
                return group(path)
            if t in ("}", ","):
                break
            if t == "as":
                pos += 2  # the alias
            elif t in ("::", "*"):  # a glob names the module itself
                pos += 1
            else:
                path.append(t)
                pos += 1
        return [path]

    def group(prefix):
        nonlocal pos
        paths = []
        while pos < len(tokens) and tokens[pos] != "}":
            if tokens[pos] == ",":
                pos += 1
            else:
                paths += tree(prefix)
        pos += 1
        return paths

    return tree([])


def inline_context(module, code):
    """For each offset range of an inline `mod name { ... }`, its names: a
    function from an offset to the module path there."""
    spans = []
    for m in INLINE_MOD.finditer(code):
        depth = 0
        for k in range(m.end() - 1, len(code)):
            if code[k] == "{":
                depth += 1
            elif code[k] == "}":
                depth -= 1
                if depth == 0:
                    spans.append((m.end(), k, m.group(1)))
                    break

    def at(offset):
        names = [name for a, b, name in spans if a <= offset < b]
        return module.path + tuple(names)

    return at


def absolute(path, ctx, module, in_use):
    """The crate-absolute form of `path` written in module `ctx`, or None
    for an external path."""
    head, rest = path[0], path[1:]
    if head == "crate":
        return tuple(rest)
    if head in ("super", "self"):
        base = list(ctx)
        while path and path[0] in ("super", "self"):
            if path[0] == "super":
                base.pop()
            path = path[1:]
        return tuple(base) + tuple(path)
    if in_use and ctx == module.path and head in module.children:
        return module.path + tuple(path)
    return None


def main(roots):
    failed = False
    for root in roots:
        modules = module_tree(root)
        reexports = {}  # module path -> {name: absolute path}
        uses = {}  # module path -> [(absolute path, line)]
        for mpath, m in modules.items():
            ctx_at = inline_context(m, m.code)
            found, spans = [], []
            for u in USE.finditer(m.code):
                spans.append((u.start(), u.end()))
                ctx = ctx_at(u.start())
                for p in use_tree(u.group(2)):
                    if p and p[-1] == "self":
                        p = p[:-1]
                    a = absolute(p, ctx, m, True) if p else None
                    if a is None:
                        continue
                    if u.group(1) and ctx == mpath and a:
                        reexports.setdefault(mpath, {})[p[-1]] = a
                    elif not u.group(1):
                        found.append((a, line_of(m.code, u.start())))
            for r in PATH.finditer(m.code):
                if any(a <= r.start() < b for a, b in spans):
                    continue
                p = [r.group(1)] + re.findall(r"\w+", r.group(2))
                a = absolute(p, ctx_at(r.start()), m, False)
                if a is not None:
                    found.append((a, line_of(m.code, r.start())))
            if m.children:
                child = re.compile(r"(?<![\w:])(" + "|".join(m.children) + r")((?:\s*::\s*\w+)+)")
                for r in child.finditer(m.code):
                    if any(a <= r.start() < b for a, b in spans) or ctx_at(r.start()) != mpath:
                        continue
                    p = [r.group(1)] + re.findall(r"\w+", r.group(2))
                    found.append((mpath + tuple(p), line_of(m.code, r.start())))
            uses[mpath] = found

        def target(a, depth=0):
            """The file module that defines what absolute path `a` names."""
            k = len(a)
            while k > 0 and a[:k] not in modules:
                k -= 1
            owner = a[:k]
            if k < len(a) and depth < 8:
                item = a[k]
                via = reexports.get(owner, {}).get(item)
                if via is not None and via != a:
                    return target(via + a[k + 1 :], depth + 1)
            return owner

        edges = {}  # file module -> {file module: first line}
        for mpath, found in uses.items():
            for a, line in found:
                t = target(a)
                if t != mpath:
                    edges.setdefault(mpath, {}).setdefault(t, line)

        for scc in strongly_connected(list(modules), edges):
            if len(scc) < 2:
                continue
            failed = True
            members = set(scc)
            print(f"import cycle between {len(scc)} files:")
            for a in sorted(scc):
                for b, line in sorted(edges.get(a, {}).items()):
                    if b in members:
                        print(f"  {modules[a].file}:{line} uses {modules[b].file}")
        n_edges = sum(len(v) for v in edges.values())
        if not failed:
            print(f"{root}: no import cycle ({len(modules)} files, {n_edges} dependencies)")
    return 1 if failed else 0


def strongly_connected(nodes, edges):
    """Tarjan's algorithm, iterative."""
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = 0
    for start in nodes:
        if start in index:
            continue
        work = [(start, iter(edges.get(start, {})))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    scc = []
                    while True:
                        x = stack.pop()
                        on_stack.discard(x)
                        scc.append(x)
                        if x == v:
                            break
                    out.append(scc)
            elif w not in index:
                index[w] = low[w] = counter
                counter += 1
                stack.append(w)
                on_stack.add(w)
                work.append((w, iter(edges.get(w, {}))))
            elif w in on_stack:
                low[v] = min(low[v], index[w])
    return out


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:] or ["src/lib.rs"]))
