#!/usr/bin/python3
"""Refresh the generated tables of docs/benchmarks.md from the bench scripts' result files.

A generated table sits between two marker lines that name the file it comes from (relative to
the repository root) and the command that writes that file:

    <!-- bench-table: build/bench-suite-hard/table.md (make bench-suite SUITE=hard) as of 2026-12-21T06:48:48Z -->
    | sequence | mode | ... |
    <!-- /bench-table -->

For every block whose source exists and is at least as new as the block's "as of" time (the
source's modification time when the block was last generated), the lines between the markers are
replaced by the source's contents (trailing blank lines dropped) and the time is updated; a block
whose source is missing, or older than the block (results of an earlier run left in this
checkout), is kept as it is and listed, so a checkout that has run only some benchmarks
refreshes only those and never replaces figures with older ones. The document is
written atomically (a temporary file renamed over it), and only when something changed.

  --check   write nothing; exit 1 when a block differs from its (present) source, i.e. the
            document is stale against the results on this machine.

Exit status: 0 done (or, with --check, up to date); 1 a malformed document (an unclosed or
nested marker, an empty source name: the message names the file and line) or, with --check, a
stale block; 2 a bad command line.
"""
import argparse
import os
import re
import sys
import tempfile
import time

BEGIN = re.compile(r"^<!-- bench-table:\s*(?P<src>\S*)(?:\s+\((?P<cmd>[^)]*)\))?"
                   r"(?:\s+as of (?P<stamp>\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ))?\s*-->\s*$")
STAMP = "%Y-%m-%dT%H:%M:%SZ"
END = re.compile(r"^<!-- /bench-table -->\s*$")


class DocError(Exception):
    pass


def parse(lines, doc):
    """Blocks as (begin index, end index, source path, command, stamp or None); raises DocError
    naming doc:line."""
    blocks = []
    open_at = None
    for i, line in enumerate(lines):
        m = BEGIN.match(line)
        if m:
            if open_at is not None:
                raise DocError(f"{doc}:{i + 1}: bench-table marker inside the block opened at line {open_at[0] + 1}")
            if not m.group("src"):
                raise DocError(f"{doc}:{i + 1}: bench-table marker without a source file")
            open_at = (i, m.group("src"), m.group("cmd") or "", m.group("stamp"))
        elif END.match(line):
            if open_at is None:
                raise DocError(f"{doc}:{i + 1}: '<!-- /bench-table -->' without an opening marker")
            blocks.append((open_at[0], i) + open_at[1:])
            open_at = None
        elif line.lstrip().startswith("<!-- bench-table") or line.lstrip().startswith("<!-- /bench-table"):
            raise DocError(f"{doc}:{i + 1}: malformed bench-table marker: {line.strip()}")
    if open_at is not None:
        raise DocError(f"{doc}:{open_at[0] + 1}: bench-table block for {open_at[1]} is never closed")
    return blocks


def source_lines(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    out = text.rstrip("\n").split("\n") if text.strip() else []
    for n, line in enumerate(out):
        if BEGIN.match(line) or END.match(line):
            raise DocError(f"{path}:{n + 1}: a source file may not contain bench-table markers")
    return out


def marker(src, cmd, stamp):
    return f"<!-- bench-table: {src}" + (f" ({cmd})" if cmd else "") + (f" as of {stamp}" if stamp else "") + " -->"


def refresh(doc, root, build="build"):
    """Returns (new lines, refreshed sources, missing sources, changed sources, older sources). A
    source under build/ is looked up under `build` instead (make's BUILD)."""
    with open(doc, encoding="utf-8") as f:
        lines = f.read().split("\n")
    blocks = parse(lines, doc)
    out, refreshed, missing, changed, older = [], [], [], [], []
    pos = 0
    for begin, end, src, cmd, stamp in blocks:
        out.extend(lines[pos:begin])
        rel = os.path.join(build, src[len("build/"):]) if src.startswith("build/") else src
        path = rel if os.path.isabs(rel) else os.path.join(root, rel)
        source_stamp = None
        if os.path.isfile(path):
            source_stamp = time.strftime(STAMP, time.gmtime(int(os.path.getmtime(path))))
        if source_stamp is not None and (stamp is None or source_stamp >= stamp):
            new = source_lines(path)
            if new != lines[begin + 1:end] or source_stamp != stamp:
                changed.append(src)
            out.append(marker(src, cmd, source_stamp))
            out.extend(new)
            refreshed.append(src)
        else:
            out.extend(lines[begin:end])
            (missing if source_stamp is None else older).append(src)
        pos = end
    out.extend(lines[pos:])
    return out, refreshed, missing, changed, older


def write_atomically(path, text):
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".update_benchmarks.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def main(argv=None):
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--doc", default=os.path.join(here, "docs", "benchmarks.md"), help="the document (default: docs/benchmarks.md)")
    p.add_argument("--root", default=here, help="where the source paths start (default: the repository root)")
    p.add_argument("--build", default="build", help="the build folder that sources under build/ are read from (default: build)")
    p.add_argument("--check", action="store_true", help="write nothing; exit 1 when a block is stale")
    args = p.parse_args(argv)
    if not os.path.isfile(args.doc):
        print(f"update_benchmarks: {args.doc}: no such file", file=sys.stderr)
        return 1
    try:
        lines, refreshed, missing, changed, older = refresh(args.doc, args.root, args.build)
    except (DocError, UnicodeDecodeError, OSError) as e:
        print(f"update_benchmarks: {e}", file=sys.stderr)
        return 1
    for src in refreshed:
        if src not in changed:
            status = "current  "
        else:
            status = "stale    " if args.check else "refreshed"
        print(f"{status} {src}")
    for src in missing:
        print(f"missing   {src} (block kept as it is; run its benchmark to refresh it)")
    for src in older:
        print(f"older     {src} (older than the block's figures: kept as it is)")
    if args.check:
        return 1 if changed else 0
    if changed:
        write_atomically(args.doc, "\n".join(lines))
        print(f"wrote {args.doc} ({len(changed)} block(s) changed)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
