#!/usr/bin/env python3
"""Runs the test binaries that cargo's JSON build messages (stdin, from
`cargo test --no-run --message-format=json...`) name, each from its
package's directory: the binaries named on the command line in the
background, from the start, the others one after the other; prints each
binary's output (the background ones' at the end) and the summary line
"tests: N passed, M failed"; exits non-zero if any binary failed.

Usage: cargo test --no-run --message-format=json ... | run_test_binaries.py NAME...
"""

import json
import os
import re
import subprocess
import sys
import tempfile

RESULT = re.compile(r"^test result: \w+\. (\d+) passed; (\d+) failed", re.M)


def binaries(lines):
    """(target name, executable, package directory) of every test binary."""
    out = []
    for line in lines:
        try:
            m = json.loads(line)
        except ValueError:
            continue
        if m.get("reason") == "compiler-artifact" and m.get("profile", {}).get("test") \
                and m.get("executable"):
            out.append((m["target"]["name"], m["executable"],
                        os.path.dirname(m["manifest_path"])))
    return out


def main():
    background = set(sys.argv[1:])
    found = binaries(sys.stdin)
    if not found:
        sys.exit("run_test_binaries: no test binary was built")
    missing = background - {name for name, _, _ in found}
    if missing:
        sys.exit(f"run_test_binaries: no test binary named {sorted(missing)}")
    started = []
    for name, exe, cwd in found:
        if name in background:
            log = tempfile.TemporaryFile(mode="w+")
            started.append((name, exe, log, subprocess.Popen(
                [exe], cwd=cwd, stdout=log, stderr=subprocess.STDOUT)))
    passed = failed = 0
    bad = []

    def tally(name, exe, text, code):
        nonlocal passed, failed
        for p, f in RESULT.findall(text):
            passed += int(p)
            failed += int(f)
        if code != 0:
            bad.append(name)

    for name, exe, cwd in found:
        if name in background:
            continue
        print(f"     Running {name} ({exe})", flush=True)
        p = subprocess.Popen([exe], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True)
        text = []
        for line in p.stdout:
            sys.stdout.write(line)
            text.append(line)
        sys.stdout.flush()
        tally(name, exe, "".join(text), p.wait())
    for name, exe, log, p in started:
        code = p.wait()
        log.seek(0)
        text = log.read()
        print(f"     Running {name} ({exe}), started with the first binary", flush=True)
        sys.stdout.write(text)
        tally(name, exe, text, code)
    print(f"tests: {passed} passed, {failed} failed")
    if bad:
        print(f"failed binaries: {', '.join(bad)}")
        sys.exit(1)


if __name__ == "__main__":
    main()
