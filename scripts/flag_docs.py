#!/usr/bin/env python3
"""Keeps the flag tables of docs/CONFIGURATION.md equal to what the
binaries say. Each binary of project_binaries.BINARIES has a table between
`<!-- flags:BINARY begin -->` and `<!-- flags:BINARY end -->`, made from
its --helpfull: every flag defined in a source file of this repository
(Abseil's and gRPC's own flags, such as --flagfile, are left out), with
its default and help text.

  scripts/flag_docs.py [--check] [--build_dir=build]   # fails on any difference
  scripts/flag_docs.py --write [--build_dir=build]     # rewrites the tables
"""
import argparse
import os
import re
import sys

from project_binaries import BINARIES, binary, helpfull

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "docs", "CONFIGURATION.md")
HEADER = ["| flag | default | what |", "|---|---|---|"]
MARKER = re.compile(r"^<!-- flags:([A-Za-z0-9_]+) (begin|end) -->$")


def in_repository(source, build_dir):
    """Whether a --helpfull heading's file is one of this repository's
    sources. The heading is the compiler's path, built anywhere (e.g.
    work/main/cache_service/main.cc, opt/actioncache/server/main.cc):
    some tail of it of two or more parts must be a file here, below a
    top-level folder that is neither the build folder nor vendored code."""
    parts = [p for p in source.replace("\\", "/").split("/")
             if p not in ("", ".", "..")]
    build = os.path.realpath(build_dir)
    for i in range(len(parts) - 1):
        tail = parts[i:]
        path = os.path.realpath(os.path.join(ROOT, *tail))
        if not os.path.isfile(path):
            continue
        return not (path.startswith(build + os.sep)
                    or any(p in ("_deps", "third_party", "external")
                           for p in tail))
    return False


def code(text):
    """`text` as a Markdown code span that survives a table cell."""
    fence = "`" * (max((len(r) for r in re.findall(r"`+", text)), default=0) + 1)
    pad = " " if text.startswith("`") or text.endswith("`") else ""
    return f"{fence}{pad}{text}{pad}{fence}".replace("|", "\\|")


def prose(text):
    """Help text as a table cell: the characters Markdown would take for
    markup (or a cell boundary) escaped; underscores inside words stay."""
    text = re.sub(r"([\\`*<>\[\]|])", r"\\\1", text)
    return re.sub(r"(?<![A-Za-z0-9])_|_(?![A-Za-z0-9])", r"\\_", text)


def default_cell(value):
    if len(value) >= 2 and value.startswith('"') and value.endswith('"'):
        value = value[1:-1]
        return code(value) if value else "(empty)"
    return code(value)


def row(flag):
    return f"| {code('--' + flag.name)} | {default_cell(flag.default)} | {prose(flag.help)} |"


def rows_of(program, build_dir):
    """flag name -> table row, in table (alphabetical) order."""
    path = binary(program, build_dir)
    if path is None:
        raise LookupError(f"{program}: not built (no {BINARIES[program]} "
                          f"under {build_dir})")
    flags = [f for f in helpfull(path) if in_repository(f.source, build_dir)]
    if not flags:
        raise LookupError(f"{program}: --helpfull lists no flag from this "
                          f"repository's sources")
    return {f.name: row(f) for f in sorted(flags, key=lambda f: f.name)}


def blocks(lines):
    """BINARY -> (index of its begin marker, index of its end marker)."""
    found, open_at = {}, {}
    for i, line in enumerate(lines):
        m = MARKER.match(line.strip())
        if not m:
            continue
        name, which = m.groups()
        if which == "begin":
            if name in open_at or name in found:
                raise ValueError(f"line {i + 1}: a second begin marker for {name}")
            open_at[name] = i
        else:
            if name not in open_at:
                raise ValueError(f"line {i + 1}: end marker for {name} "
                                 f"without a begin")
            found[name] = (open_at.pop(name), i)
    if open_at:
        raise ValueError("begin marker without an end: " + ", ".join(open_at))
    return found


def cells(line):
    """The cells of a table row (split on unescaped `|`)."""
    parts = re.split(r"(?<!\\)\|", line.strip())
    return [p.strip() for p in parts[1:-1]]


def compare(program, documented, expected):
    """Differences between a table's lines and the expected rows, one
    message each, naming the binary and the flag."""
    errors, doc_rows = [], {}
    for line in documented:
        c = cells(line) if line.startswith("|") else []
        m = re.fullmatch(r"`--([A-Za-z0-9_]+)`", c[0]) if c else None
        if m:
            if m.group(1) in doc_rows:
                errors.append(f"{program} --{m.group(1)}: listed twice")
            doc_rows[m.group(1)] = line
    for name, want in expected.items():
        have = doc_rows.get(name)
        if have is None:
            errors.append(f"{program} --{name}: not in the table (the binary "
                          f"has it)")
            continue
        if have == want:
            continue
        h, w = cells(have), cells(want)
        for i, what in ((1, "default"), (2, "help")):
            if i >= len(h) or h[i] != w[i]:
                errors.append(f"{program} --{name}: {what} in the table is "
                              f"{h[i] if i < len(h) else '(missing)'!r}, the "
                              f"binary says {w[i]!r}")
        if len(h) != len(w):
            errors.append(f"{program} --{name}: the row has {len(h)} cells, "
                          f"not {len(w)}")
    for name in doc_rows:
        if name not in expected:
            errors.append(f"{program} --{name}: in the table, but the binary "
                          f"has no such flag")
    if not errors and documented != HEADER + list(expected.values()):
        errors.append(f"{program}: the table is not in its generated form "
                      f"(header, order or extra lines); run "
                      f"scripts/flag_docs.py --write")
    return errors


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true",
                      help="fail if a table differs from the binaries (default)")
    mode.add_argument("--write", action="store_true",
                      help="rewrite the tables from the binaries")
    ap.add_argument("--build_dir", default=os.path.join(ROOT, "build"))
    ap.add_argument("--doc", default=DOC, help=argparse.SUPPRESS)
    args = ap.parse_args()

    with open(args.doc, encoding="utf-8") as f:
        lines = f.read().split("\n")
    errors = []
    try:
        found = blocks(lines)
    except ValueError as e:
        sys.exit(f"{args.doc}: {e}")
    for name in found:
        if name not in BINARIES:
            errors.append(f"{name}: a table in the page, but no such binary "
                          f"in scripts/project_binaries.py")
    expected = {}
    for program in BINARIES:
        if program not in found:
            errors.append(f"{program}: no <!-- flags:{program} begin --> / "
                          f"end markers in {os.path.relpath(args.doc, ROOT)}")
            continue
        try:
            expected[program] = rows_of(program, args.build_dir)
        except (LookupError, RuntimeError, ValueError) as e:
            errors.append(str(e))
        except OSError as e:
            errors.append(f"{program}: cannot run it: {e}")

    if args.write:
        if errors:
            sys.exit("flag_docs: nothing written\n" + "\n".join(errors))
        # Replace from the last block up, so earlier indices stay valid.
        for program, (begin, end) in sorted(found.items(),
                                             key=lambda kv: -kv[1][0]):
            lines[begin + 1:end] = HEADER + list(expected[program].values())
        with open(args.doc, "w", encoding="utf-8") as f:
            f.write("\n".join(lines))
        total = sum(len(r) for r in expected.values())
        print(f"flag_docs: wrote {total} flags of {len(expected)} binaries "
              f"to {os.path.relpath(args.doc, ROOT)}")
        return

    differences = []
    for program, rows in expected.items():
        begin, end = found[program]
        differences += compare(program, lines[begin + 1:end], rows)
    if differences:
        errors += differences + [
            f"flag_docs: {os.path.relpath(args.doc, ROOT)} differs from the "
            "binaries; run scripts/flag_docs.py --write (and update the text "
            "around the tables)"]
    if errors:
        sys.exit("\n".join(errors))
    total = sum(len(r) for r in expected.values())
    print(f"flag_docs: {total} flags of {len(expected)} binaries match")


if __name__ == "__main__":
    main()
