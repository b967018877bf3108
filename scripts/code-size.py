#!/usr/bin/env python3
"""Files and functions too long to read in one sitting.

Fails (exit 1) on a file of `src/` over 500 lines (its test module and generated code
not counted) or a function over 80 lines whose doc comment does not say why it is
long (a line saying "long because", "long on purpose" or "kept whole", any case). Generated files are those whose
first lines say so (`@generated`, "generated from").

Also fails on a module name (a file's stem or a folder's name) used twice in `src/`
unless `SHARED_NAMES` lists it with the one resource both serve: a name says what a file
does, so two files doing different jobs get different names.

Usage: scripts/code-size.py [--root src]
"""
import argparse
import os
import re
import sys

FILE_MAX = 500
FN_MAX = 80
# Module names used twice on purpose: one resource or job, in two layers.
SHARED_NAMES = {
    "plan": "POST /plan: its wire types (api/plan/) and its handler (routes/plan.rs)",
    "scenarios": "GET /scenarios: its wire types (api/) and its handler (routes/)",
    "train": "the trainer (train/) and the command that runs it (cli/train.rs)",
}
FN = re.compile(r"^(\s*)(?:pub(?:\([^)]*\))?\s+)?(?:async\s+|const\s+|unsafe\s+)*fn\s+(\w+)")


def code_of(text):
    """The file without its test module."""
    m = re.search(r"^#\[cfg\(test\)\]\s*\n\s*mod\s+\w+\s*\{", text, re.M)
    return text[: m.start()] if m else text


def blank(text):
    """Comments, strings and char literals emptied, line breaks kept."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                i += 1
        elif c == '"':
            i += 1
            while i < n and text[i] != '"':
                if text[i] == "\\":
                    i += 1
                if i < n and text[i] == "\n":
                    out.append("\n")
                i += 1
            i += 1
            out.append('""')
        elif c == "'" and i + 2 < n and (text[i + 2] == "'" or (text[i + 1] == "\\" and text[i + 3] == "'")):
            i += 3 if text[i + 2] == "'" else 4
            out.append("''")
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(lines, code):
    """(name, first line, length, doc) of every fn with a body."""
    out = []
    code_lines = code
    for i, line in enumerate(lines):
        m = FN.match(line)
        if not m:
            continue
        # The body: from the first `{` to its matching `}` (strings and chars with braces
        # are rare enough in this code base to ignore).
        depth, started, j = 0, False, i
        while j < len(lines):
            code = code_lines[j]
            for ch in code:
                if ch == "{":
                    depth += 1
                    started = True
                elif ch == "}":
                    depth -= 1
            if not started and code.rstrip().endswith(";"):
                break  # a declaration without a body
            if started and depth <= 0:
                break
            j += 1
        if not started:
            continue
        k, doc = i - 1, []
        while k >= 0 and (lines[k].strip().startswith("///") or lines[k].strip().startswith("#[")):
            doc.append(lines[k])
            k -= 1
        out.append((m.group(2), i + 1, j - i + 1, "\n".join(doc)))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=os.path.join(os.path.dirname(__file__), "..", "src"))
    args = ap.parse_args()
    bad = []
    seen = {}
    for dirpath, dirs, names in os.walk(os.path.normpath(args.root)):
        rust_dirs = [d for d in dirs if any(f.endswith(".rs") for _, _, fs in os.walk(os.path.join(dirpath, d)) for f in fs)]
        for n in rust_dirs + [n for n in names if n.endswith(".rs") and n not in ("mod.rs", "lib.rs", "main.rs")]:
            seen.setdefault(n.removesuffix(".rs"), []).append(os.path.join(dirpath, n))
        for n in sorted(names):
            if not n.endswith(".rs"):
                continue
            path = os.path.join(dirpath, n)
            text = open(path, encoding="utf-8").read()
            if "@generated" in text[:2000] or "generated from" in text[:2000].lower():
                continue
            lines = code_of(text).split("\n")
            code = blank(code_of(text)).split("\n")
            if len(lines) > FILE_MAX:
                bad.append(f"{path}: {len(lines)} lines (over {FILE_MAX}, tests not counted)")
            for name, at, length, doc in functions(lines, code):
                if length > FN_MAX and not re.search(r"long because|long on purpose|kept whole", doc, re.I):
                    bad.append(f"{path}:{at}: fn {name} is {length} lines (over {FN_MAX}) "
                               "and its doc does not say why")
    for name, paths in sorted(seen.items()):
        if len(paths) > 1 and name not in SHARED_NAMES:
            bad.append(f"module name `{name}` used {len(paths)} times: {', '.join(sorted(paths))}")
    for b in bad:
        print(b)
    print(f"code-size: {len(bad)} problems")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
