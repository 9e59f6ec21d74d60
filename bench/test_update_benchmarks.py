#!/usr/bin/python3
"""Checks bench/update_benchmarks.py on hand-made documents: a block whose source exists is
replaced by it (with the source's time) and nothing else changes, a block whose source is missing or
older than the block is kept, --check tells a
stale document from a current one, and malformed markers (unclosed, nested, a closing marker
alone, no source) fail with the document's name and line without touching the file.
Exit 0 when every check holds (ctest bench_update_benchmarks)."""
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
TOOL = os.path.join(HERE, "update_benchmarks.py")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL: " + what)


def run(*args):
    r = subprocess.run([sys.executable, TOOL, *args], capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def read(path):
    with open(path) as f:
        return f.read()


DOC = """# Benchmarks

Intro text stays.

<!-- bench-table: results/a/table.md (make bench-a) -->
| old | a |
|---|---|
<!-- /bench-table -->

Between the blocks.

<!-- bench-table: results/missing/table.md -->
| kept | table |
<!-- /bench-table -->

End.
"""

with tempfile.TemporaryDirectory() as root:
    doc = os.path.join(root, "benchmarks.md")
    write(doc, DOC)
    write(os.path.join(root, "results/a/table.md"), "| new | a |\n|---|---|\n| 1 | 2 |\n\n\n")
    os.utime(os.path.join(root, "results/a/table.md"), (1_766_300_000, 1_766_300_000))  # 2025-12-21T06:53:20Z

    rc, out = run("--doc", doc, "--root", root, "--check")
    check(rc == 1 and "stale" in out and "results/a/table.md" in out, f"--check on a stale document: rc {rc}, {out!r}")
    check(read(doc) == DOC, "--check wrote the document")

    rc, out = run("--doc", doc, "--root", root)
    text = read(doc)
    check(rc == 0, f"refresh: rc {rc}, {out!r}")
    check("| new | a |\n|---|---|\n| 1 | 2 |\n<!-- /bench-table -->" in text, f"block a not replaced:\n{text}")
    check("| old | a |" not in text, "old content of block a still there")
    check("| kept | table |" in text, "the block with a missing source was not kept")
    check("missing" in out and "results/missing/table.md" in out, f"missing source not reported: {out!r}")
    expected = DOC.replace("| old | a |\n|---|---|\n", "| new | a |\n|---|---|\n| 1 | 2 |\n").replace(
        "(make bench-a) -->", "(make bench-a) as of 2025-12-21T06:53:20Z -->")
    check(text == expected, f"something outside block a changed:\n{text}")

    rc, out = run("--doc", doc, "--root", root, "--check")
    check(rc == 0 and "current" in out, f"--check after the refresh: rc {rc}, {out!r}")
    rc, out = run("--doc", doc, "--root", root)
    check(rc == 0 and read(doc) == expected and "wrote" not in out, f"a second refresh changed something: {out!r}")

    # A block newer than its source (results of an earlier run left in the checkout) is kept.
    newer = os.path.join(root, "newer.md")
    newer_text = "<!-- bench-table: results/a/table.md as of 2026-01-01T00:00:00Z -->\n| newer figures |\n<!-- /bench-table -->\n"
    write(newer, newer_text)
    rc, out = run("--doc", newer, "--root", root)
    check(rc == 0 and read(newer) == newer_text and "older" in out, f"an older source replaced newer figures: {out!r}")
    rc, out = run("--doc", newer, "--root", root, "--check")
    check(rc == 0, f"--check calls a block stale because its source is older: rc {rc}, {out!r}")

    bad_cases = {
        "unclosed": ("a\n<!-- bench-table: x.md -->\n| t |\n", ":2:", "never closed"),
        "nested": ("<!-- bench-table: x.md -->\n<!-- bench-table: y.md -->\n<!-- /bench-table -->\n", ":2:", "inside"),
        "lonely end": ("text\n\n<!-- /bench-table -->\n", ":3:", "without an opening"),
        "no source": ("<!-- bench-table: -->\n<!-- /bench-table -->\n", ":1:", "without a source"),
        "malformed": ("<!-- bench-table x.md\n", ":1:", "malformed"),
    }
    for name, (text, where, words) in bad_cases.items():
        bad = os.path.join(root, f"bad_{name.replace(' ', '_')}.md")
        write(bad, text)
        rc, out = run("--doc", bad, "--root", root)
        check(rc == 1 and os.path.basename(bad) + where in out and words in out,
              f"{name}: rc {rc}, message {out!r} (want {os.path.basename(bad)}{where} ... {words})")
        check(read(bad) == text, f"{name}: the malformed document was modified")

    rc, out = run("--doc", os.path.join(root, "nope.md"))
    check(rc == 1 and "nope.md" in out, f"missing document: rc {rc}, {out!r}")
    rc, out = run("--no-such-option")
    check(rc == 2, f"bad command line: rc {rc}")

print("ok" if not failures else f"{len(failures)} check(s) failed")
sys.exit(1 if failures else 0)
