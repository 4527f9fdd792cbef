"""Reading Rust source for the structure checks (check-import-cycles.py,
check-function-length.py): comments and literals blanked out with line
numbers kept, and a crate's module tree from its `mod` declarations.

Not a Rust parser: it knows enough of the lexical grammar (nested block
comments, raw strings, char literals against lifetimes) that braces, `fn`,
`mod` and `use` are seen only where they are code.
"""

import os
import re


def blank(text):
    """Returns (code, comments): `code` is `text` with every comment and the
    contents of every string and char literal replaced by spaces (newlines
    kept, so offsets and line numbers are those of `text`); `comments` maps a
    line number (1-based) to the text of the line comments on it."""
    out = list(text)
    comments = {}
    i, n, line = 0, len(text), 1

    def wipe(a, b):
        for k in range(a, b):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            comments.setdefault(line, []).append(text[i + 2 : j].strip())
            wipe(i, j)
            i = j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            line += text.count("\n", i, j)
            wipe(i, j)
            i = j
        elif (m := re.compile(r'b?r(#*)"').match(text, i)) and (
            i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")
        ):
            close = '"' + m.group(1)
            j = text.find(close, m.end())
            j = n if j < 0 else j + len(close)
            line += text.count("\n", i, j)
            wipe(m.end(), j - len(close))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            line += text.count("\n", i, j)
            wipe(i + 1, j)
            i = j + 1
        elif c == "'":
            # A char literal ('a', '\n', '\u{1F600}') or a lifetime ('a).
            if i + 1 < n and text[i + 1] == "\\":
                j = i + 2
                while j < n and text[j] != "'":
                    j += 1
                wipe(i + 1, j)
                i = j + 1
            elif i + 2 < n and text[i + 2] == "'":
                wipe(i + 1, i + 2)
                i += 3
            else:
                i += 1
        else:
            i += 1
    return "".join(out), comments


def line_of(code, offset):
    return code.count("\n", 0, offset) + 1


def matching_brace(code, open_at):
    """Offset of the `}` that closes the `{` at `open_at`."""
    depth = 0
    for k in range(open_at, len(code)):
        if code[k] == "{":
            depth += 1
        elif code[k] == "}":
            depth -= 1
            if depth == 0:
                return k
    raise ValueError(f"unbalanced brace at offset {open_at}")


MOD_DECL = re.compile(r'(?:#\[path\s*=\s*"([^"]*)"\]\s*)?(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;')


class Module:
    def __init__(self, path, file, is_mod_rs):
        self.path = path  # tuple of names below the crate root
        self.file = file
        self.is_mod_rs = is_mod_rs
        self.text = open(file, encoding="utf-8").read()
        self.code, self.comments = blank(self.text)
        self.children = []


def module_tree(root_file):
    """The crate's file modules, keyed by module path (a tuple), from the
    `mod name;` declarations (with `#[path]`) starting at the crate root."""
    modules = {}

    def visit(path, file, is_mod_rs):
        m = Module(path, file, is_mod_rs)
        modules[path] = m
        base = os.path.dirname(file)
        own_dir = base if is_mod_rs else os.path.join(base, os.path.splitext(os.path.basename(file))[0])
        # The path attribute's text is blanked in `code`: read it from `text`.
        for d in MOD_DECL.finditer(m.code):
            name = d.group(2)
            attr = MOD_DECL.match(m.text, d.start())
            explicit = attr.group(1) if attr else None
            if explicit:
                child = os.path.join(base, explicit)
                child_is_mod_rs = os.path.basename(child) == "mod.rs"
            elif os.path.exists(os.path.join(own_dir, name + ".rs")):
                child, child_is_mod_rs = os.path.join(own_dir, name + ".rs"), False
            else:
                child, child_is_mod_rs = os.path.join(own_dir, name, "mod.rs"), True
            m.children.append(name)
            visit(path + (name,), child, child_is_mod_rs)

    visit((), root_file, True)
    return modules
