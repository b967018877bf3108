#!/usr/bin/env python3
"""The crate's `use` edges between files, and the cycles among them.

Every path a file names (`use crate::planner::step::Stepper;`, `super::Plan`,
`crate::sim::Mission::new(..)` inline) is resolved to the file that *defines* the
item, following a folder's `pub use` re-exports to their source. A folder's `mod.rs`
that only declares and re-exports its children therefore adds no edge: the rule is that
files import down, and the facade is not an import.

Fails (exit 1) on a cycle among the files of `src/planner/`, `src/train/` or
`src/service/` (the folders ARCHITECTURE.md keeps free of circles); other cycles
(`sim/`'s knot) are listed but allowed. Test modules (`#[cfg(test)] mod …`) and
comments are not read.

Usage: scripts/module-cycles.py [--edges] [--root src]
"""
import argparse
import os
import re
import sys

STRICT = ("planner", "train", "service")
ITEM = re.compile(
    r"^\s*(?:pub(?:\([^)]*\))?\s+)?(?:async\s+|unsafe\s+|const\s+)*"
    r"(?:struct|enum|fn|trait|type|const|static|union|macro_rules!)\s+([A-Za-z_][A-Za-z0-9_]*)",
    re.M,
)
MOD_DECL = re.compile(r"^\s*(?:#\[[^\]]*\]\s*)*(?:pub(?:\([^)]*\))?\s+)?mod\s+([a-z_][a-z0-9_]*)\s*;", re.M)
USE = re.compile(r"^\s*(pub(?:\([^)]*\))?\s+)?use\s+([^;]+);", re.M)
CHILD = re.compile(r"(?<![A-Za-z0-9_:])([a-z_][a-z0-9_]*(?:::[A-Za-z_][A-Za-z0-9_]*)+)")
INLINE = re.compile(r"\b((?:crate|super|self)(?:::[A-Za-z_][A-Za-z0-9_]*)+)")


def strip(text):
    """The file without comments, strings and its test module."""
    m = re.search(r"#\[cfg\(test\)\]\s*(?:#\[[^\]]*\]\s*)*mod\s+\w+\s*\{", text)
    if m:
        text = text[: m.start()]
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r'"(?:[^"\\]|\\.)*"', '""', text)
    return text


def expand(tree, prefix=()):
    """`a::{b, c::{d, e as f}, *}` → [(path, name-bound)]."""
    tree = tree.strip()
    out = []
    depth, start, parts = 0, 0, []
    # Split at the top-level `::{`.
    i = tree.find("{")
    if i == -1:
        path = tuple(p.strip() for p in tree.split(" as ")[0].split("::") if p.strip())
        return [prefix + path]
    head = tuple(p for p in tree[:i].rstrip(":").split("::") if p)
    inner = tree[i + 1 : tree.rfind("}")]
    for j, ch in enumerate(inner):
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(inner[start:j])
            start = j + 1
    parts.append(inner[start:])
    for p in parts:
        if p.strip():
            if p.strip() == "self":
                out.append(prefix + head)
            else:
                out.extend(expand(p, prefix + head))
    return out


class Crate:
    def __init__(self, root):
        self.root = root
        self.files = {}  # module path tuple -> file
        for dirpath, _, names in os.walk(root):
            for n in names:
                if not n.endswith(".rs"):
                    continue
                f = os.path.join(dirpath, n)
                rel = os.path.relpath(f, root)[:-3].split(os.sep)
                if rel[-1] in ("mod", "lib", "main"):
                    rel = rel[:-1]
                if rel and rel[0] == "bin":
                    continue
                if os.path.basename(f) == "main.rs" and dirpath == root:
                    continue
                self.files[tuple(rel)] = f
        self.text = {m: strip(open(f, encoding="utf-8").read()) for m, f in self.files.items()}
        self.items = {m: set(ITEM.findall(t)) | set(MOD_DECL.findall(t)) for m, t in self.text.items()}
        self.reexports = {}
        for m, t in self.text.items():
            r = {}
            for vis, tree in USE.findall(t):
                if not vis:
                    continue
                for path in expand(tree):
                    full = self.absolute(m, path)
                    if full:
                        r[path[-1]] = full
            self.reexports[m] = r

    def absolute(self, module, path):
        """A path as the crate's absolute module path, or None for an outside crate."""
        if not path:
            return None
        head, rest = path[0], list(path[1:])
        if head == "crate":
            return tuple(rest)
        if head in ("self", "super"):
            base = list(module)
            parts = list(path)
            while parts and parts[0] in ("self", "super"):
                if parts.pop(0) == "super":
                    base = base[:-1]
            return tuple(base + parts)
        # A child module named without `self::` (edition 2018 paths).
        if (*module, head) in self.files:
            return tuple((*module, *path))
        return None

    def resolve(self, path, seen=None):
        """The module (file) that defines what `path` names."""
        seen = seen or set()
        if path in seen:
            return None
        seen.add(path)
        # The longest prefix that is a file.
        for k in range(len(path), 0, -1):
            m = path[:k]
            if m not in self.files:
                continue
            if k == len(path):
                return m
            name = path[k]
            if name in self.items[m] and (*m, name) not in self.files:
                return m
            if name in self.reexports[m]:
                target = self.reexports[m][name] + tuple(path[k + 1 :])
                return self.resolve(target, seen) or m
            return m
        return None

    def edges(self):
        out = {m: set() for m in self.files}
        for m, t in self.text.items():
            paths = []
            for vis, tree in USE.findall(t):
                if vis and m in self.files and self.files[m].endswith("mod.rs"):
                    continue  # a folder's facade
                if vis and len(m) == 0:
                    continue  # lib.rs
                paths.extend(expand(tree))
            paths.extend(tuple(p.split("::")) for p in INLINE.findall(t))
            # A child module named inline without `self::` (`step::drive(..)`).
            for p in CHILD.findall(t):
                parts = tuple(p.split("::"))
                if (*m, parts[0]) in self.files:
                    paths.append(parts)
            for p in paths:
                full = self.absolute(m, p)
                if full is None:
                    continue
                target = self.resolve(full)
                if target is not None and target != m:
                    out[m].add(target)
        return out


def cycles(graph):
    """Strongly connected components with more than one file (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def name(m):
    return "/".join(m) or "lib"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=os.path.join(os.path.dirname(__file__), "..", "src"))
    ap.add_argument("--edges", action="store_true", help="print every edge")
    args = ap.parse_args()
    crate = Crate(os.path.normpath(args.root))
    graph = crate.edges()
    if args.edges:
        for m in sorted(graph):
            for t in sorted(graph[m]):
                print(f"{name(m)} -> {name(t)}")
    bad = 0
    for comp in cycles(graph):
        strict = any(c and c[0] in STRICT for c in comp)
        inside = [c for c in comp if c and c[0] in STRICT]
        label = "FAIL" if strict else "allowed"
        # The edges inside the component, so the circle can be seen.
        arrows = [f"{name(a)} -> {name(b)}" for a in comp for b in sorted(graph[a]) if b in comp]
        print(f"{label}: cycle among {len(comp)} files: {', '.join(name(c) for c in comp)}")
        for a in arrows:
            print(f"    {a}")
        if strict:
            bad += 1
            del inside
    n_edges = sum(len(v) for v in graph.values())
    print(f"module-cycles: {len(graph)} files, {n_edges} edges, {bad} cycles in {', '.join(STRICT)}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
