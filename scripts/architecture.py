#!/usr/bin/env python3
"""The architecture of a Rust crate read from its source: the import graph between its files,
its circles, and its long functions.

    scripts/architecture.py [--src DIR ...] [--check] [--tests] [--table | --dot | --write-doc]

A node is a file of the library (`lib.rs` and every module under it; `main.rs` and `bin/` are
crate roots of their own and are left out). A file imports another when its code names a path
into it: `use crate::a::b::{c, d}`, an inline `crate::a::b::f()`, `super::x`, `self::x`, or a
name a `use` brought into scope (`use crate::ros; ros::wire::Wire`). A path resolves to the
longest module prefix it names, so `crate::protocol::topics::topic::CLOCK` is an edge to
`protocol/topics.rs`.
A declaration `mod x;` is not an import. Code inside `#[cfg(test)]` items counts only with
`--tests`.

`--check` fails (exit 1) when docs/ARCHITECTURE.md's import tables (between
`<!-- imports: DIR -->` and `<!-- /imports -->`) are not the measured ones (`--write-doc`
rewrites them), when the graph has a circle (between files, or between the crate's
top-level folders), when a folder imports one that its `mod.rs` does not list on its
`//! May import:` line, or when a non-test function is longer
than 80 lines without a reason written in a `// Long: ...` comment in the lines just above it
(among its doc comments and attributes). `--table` prints each file's imports as the rows of
docs/ARCHITECTURE.md; `--dot` prints the graph for Graphviz.
"""

import argparse
import re
import sys
from pathlib import Path

MAX_LINES = 80


def strip(text):
    """Blanks comments, string and char literals, keeping every newline and offset."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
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
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            hashes = re.match(r"r(#*)\"", text[i:]).group(1)
            end = text.find('"' + hashes, i + 2 + len(hashes))
            end = n if end < 0 else end + 1 + len(hashes)
            out.append(re.sub(r"[^\n]", " ", text[i:end]))
            i = end
        elif c == '"' or (c == "b" and text.startswith('b"', i) and not (i and text[i - 1].isalnum())):
            j = i + (2 if c == "b" else 1)
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append(re.sub(r"[^\n]", " ", text[i:j + 1]))
            i = j + 1
        elif c == "'":
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:i + 12])
            if m:
                out.append(" " * len(m.group(0)))
                i += len(m.group(0))
            else:  # a lifetime
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def matching(text, open_at):
    """The offset just past the brace that closes the one at `open_at`."""
    depth = 0
    for j in range(open_at, len(text)):
        if text[j] == "{":
            depth += 1
        elif text[j] == "}":
            depth -= 1
            if depth == 0:
                return j + 1
    return len(text)


def body_start(code, at):
    """The offset of a function's `{` after its name at `at`, or None when `;` ends it first
    (brackets and parentheses in the signature, as in `-> [u8; 7]`, are stepped over)."""
    depth = 0
    for j in range(at, len(code)):
        ch = code[j]
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        elif depth == 0 and ch == "{":
            return j
        elif depth == 0 and ch == ";":
            return None
    return None


def test_spans(code):
    """Offsets of the items under `#[cfg(test)]`."""
    spans = []
    for m in re.finditer(r"#\[cfg\(test\)\]", code):
        brace = code.find("{", m.end())
        semi = code.find(";", m.end())
        if brace < 0 or (0 <= semi < brace):
            spans.append((m.start(), semi + 1))
        else:
            spans.append((m.start(), matching(code, brace)))
    return spans


def inline_spans(code):
    """Offsets of the inline modules (`mod x { ... }`) of a file."""
    spans = []
    for m in re.finditer(r"\bmod\s+\w+\s*\{", code):
        spans.append((m.end() - 1, matching(code, m.end() - 1)))
    return spans


def inline_here(mod, inline, at):
    """The module path at offset `at` of file `mod`: one level deeper per inline module around
    it (so that `super::` inside `mod topic { }` names the file's own module)."""
    depth = sum(1 for a, b in inline if a <= at < b)
    return mod + ("<inline>",) * depth


def inside(spans, at):
    return any(a <= at < b for a, b in spans)


def expand(tree):
    """`a::{b, c::{d, e}}` -> ['a::b', 'a::c::d', 'a::c::e']; `x as y` keeps x."""
    tree = re.sub(r"\s+", "", re.sub(r"\s+as\s+\w+", "", tree))
    out = []

    def walk(prefix, s):
        parts, depth, start = [], 0, 0
        for i, ch in enumerate(s):
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
            elif ch == "," and depth == 0:
                parts.append(s[start:i])
                start = i + 1
        parts.append(s[start:])
        for part in parts:
            if not part:
                continue
            if "{" in part:
                head, rest = part.split("{", 1)
                walk(prefix + head, rest[:-1])
            else:
                out.append(prefix + part)
    walk("", tree)
    return out


def modules(src):
    """Module path (tuple) -> file, for lib.rs and everything under it."""
    mods = {}
    for path in sorted(src.rglob("*.rs")):
        rel = path.relative_to(src)
        if rel.parts[0] == "bin" or rel.as_posix() == "main.rs":
            continue
        parts = list(rel.with_suffix("").parts)
        if parts[-1] in ("mod", "lib"):
            parts = parts[:-1]
        mods[tuple(parts)] = path
    return mods


def resolve(mods, here, path):
    """The module a path names, as a tuple, or None when it leaves the crate."""
    segs = [s for s in path.split("::") if s]
    if not segs:
        return None
    if segs[0] == "crate":
        base, segs = (), segs[1:]
    elif segs[0] in ("self", "super"):
        base = here
        while segs and segs[0] in ("self", "super"):
            if segs[0] == "super":
                base = base[:-1]
            segs = segs[1:]
    else:
        return None
    best = base if base in mods else None
    for k in range(1, len(segs) + 1):
        cand = base + tuple(segs[:k])
        if cand in mods:
            best = cand
    return best


def analyse(src, with_tests):
    mods = modules(src)
    edges = {m: set() for m in mods}
    for mod, path in mods.items():
        text = path.read_text()
        code = strip(text)
        tests = test_spans(code)
        inline = inline_spans(code)
        aliases = {}  # a name a `use` brought into scope -> the module it names
        for m in re.finditer(r"\buse\s+([^;]+);", code):
            if inside(tests, m.start()) and not with_tests:
                continue
            for item in expand(m.group(1)):
                target = resolve(mods, inline_here(mod, inline, m.start()), item)
                if target is not None and target != mod:
                    edges[mod].add(target)
                last = item.rsplit("::", 1)[-1]
                if target is not None and last not in ("*", "self") and target[-1:] == (last,):
                    aliases[last] = target
                if last == "self" and target is not None:
                    aliases[target[-1]] = target
        for m in re.finditer(r"\b((?:crate|super|self)(?:::\w+)+)", code):
            if inside(tests, m.start()) and not with_tests:
                continue
            target = resolve(mods, inline_here(mod, inline, m.start()), m.group(1))
            if target is not None and target != mod:
                edges[mod].add(target)
        for m in re.finditer(r"(?<![:\w])(\w+)((?:::\w+)+)", code):
            if m.group(1) in aliases and not (inside(tests, m.start()) and not with_tests):
                target = resolve(mods, mod, "crate::" + "::".join(aliases[m.group(1)]) + m.group(2))
                if target is not None and target != mod:
                    edges[mod].add(target)
    return mods, edges


def circles(edges):
    """Strongly connected components with more than one file (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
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
    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def summary_of(path):
    """The first sentence of a file's module doc (`//!`), for the table."""
    para = []
    for line in path.read_text().splitlines():
        if not line.startswith("//!"):
            break
        text = line[3:].strip()
        if not text:
            if para:
                break
            continue
        para.append(text)
    doc = " ".join(para)
    m = re.search(r"(?<!e\.g)(?<!i\.e)(?<!etc)(?<!Sec)(?<!Fig)(?<!cf)\.(\s|$)", doc)
    doc = doc[: m.start() + 1] if m else doc
    return doc.replace("|", "\\|")


def table(mods, edges, src):
    """The rows of docs/ARCHITECTURE.md's file table: each file, what its module doc says it
    is, and the files it imports."""
    rel = lambda m: name(m, mods, src)  # noqa: E731
    rows = ["| file | what it is (its module doc) | imports |", "|---|---|---|"]
    for mod in sorted(mods, key=rel):
        deps = ", ".join(f"`{rel(d)}`" for d in sorted(edges[mod], key=rel) if d != ())
        rows.append(f"| `{rel(mod)}` | {summary_of(mods[mod])} | {deps or '—'} |")
    return "\n".join(rows)


def doc_tables(doc, root, with_tests):
    """The blocks of `doc` between `<!-- imports: DIR -->` and `<!-- /imports -->` that differ
    from the table measured for DIR now: (DIR, measured table) for each stale one."""
    stale = []
    text = doc.read_text()
    for m in re.finditer(r"<!-- imports: (\S+) -->\n(.*?)<!-- /imports -->", text, re.S):
        src = root / m.group(1)
        mods, edges = analyse(src, with_tests)
        want = table(mods, edges, src)
        if m.group(2).strip() != want:
            stale.append((m.group(1), want))
    return stale


def name(mod, mods, src):
    return mods[mod].relative_to(src).as_posix()


CRATES = ["src", "robot_node/src", "arena_sim/src", "msgs/src"]


def long_functions(src):
    """Every function over MAX_LINES lines in any file under `src` (crate roots too)."""
    out = []
    for path in sorted(src.rglob("*.rs")):
        text = path.read_text()
        code = strip(text)
        tests = test_spans(code)
        lines_of = text.splitlines()
        for m in re.finditer(r"\bfn\s+(\w+)", code):
            if inside(tests, m.start()):
                continue
            brace = body_start(code, m.end())
            if brace is None:
                continue  # a declaration without a body
            first = code.count("\n", 0, m.start()) + 1
            last = code.count("\n", 0, matching(code, brace)) + 1
            if last - first + 1 <= MAX_LINES:
                continue
            reason = False
            for line in reversed(lines_of[max(0, first - 30):first - 1]):
                t = line.strip()
                if not t.startswith(("//", "#[")):
                    break
                reason = reason or t.startswith("// Long:")
            out.append((path, m.group(1), last - first + 1, reason))
    return out


def folders(mods, edges):
    """The graph collapsed to the crate's top-level modules (a folder and everything in it)."""
    top = {m: m[:1] for m in mods}
    out = {t: set() for t in set(top.values())}
    for m, ds in edges.items():
        for d in ds:
            if top[d] != top[m]:
                out[top[m]].add(top[d])
    return out


def allowed_imports(mods, src):
    """What each folder's `mod.rs` says it may import: the backticked names on its
    `//! May import:` line ("nothing of this crate": none; "everything else": any)."""
    out = {}
    for mod, path in mods.items():
        if len(mod) != 1 or path.name != "mod.rs":
            continue
        doc = " ".join(l[3:].strip() for l in path.read_text().splitlines() if l.startswith("//!"))
        m = re.search(r"May import:(.*?)(?:\.|$)", doc)
        if m is None:
            out[mod] = None  # says nothing: reported
        elif "everything else" in m.group(1):
            out[mod] = "any"
        else:
            out[mod] = {(n,) for n in re.findall(r"`(\w+)`", m.group(1))}
    return out


def layering(mods, edges, src):
    """Imports between top-level folders that the importing folder's `mod.rs` does not allow."""
    rules = allowed_imports(mods, src)
    bad = []
    for top, allowed in sorted(rules.items()):
        if allowed is None:
            bad.append(f"{'::'.join(top)}/mod.rs has no `May import:` line")
            continue
        if allowed == "any":
            continue
        for m, ds in sorted(edges.items()):
            if m[:1] != top:
                continue
            for d in sorted(ds):
                if d[:1] != top and d[:1] not in allowed and d != ():
                    bad.append(f"{name(m, mods, src)} imports {name(d, mods, src)}, which "
                               f"{'::'.join(top)}/mod.rs does not allow")
    return bad


def example(edges, comp):
    """One concrete circle through a strongly connected component."""
    comp_set, start = set(comp), comp[0]
    # breadth-first from start back to start inside the component
    prev, frontier, seen = {}, [start], {start}
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(edges[v]):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(prev[path[-1]])
                    return list(reversed(path)) + [start]
                if w in comp_set and w not in seen:
                    seen.add(w)
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    return comp


def main():
    root = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--src", type=Path, action="append",
                    help="a crate's source folder (default: every crate of the workspace)")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--tests", action="store_true", help="count imports made by test code too")
    ap.add_argument("--table", action="store_true", help="the import table of the first --src")
    ap.add_argument("--dot", action="store_true", help="the import graph of the first --src")
    ap.add_argument("--doc", type=Path,
                    help="the page whose `<!-- imports: DIR -->` tables --check compares and "
                         "--write-doc rewrites (default: docs/ARCHITECTURE.md, unless --src "
                         "names other crates)")
    ap.add_argument("--write-doc", action="store_true", help="rewrite those tables as measured")
    args = ap.parse_args()
    srcs = args.src or [root / c for c in CRATES]
    if args.doc is None and not args.src:
        args.doc = root / "docs" / "ARCHITECTURE.md"
    failed = False
    for src in srcs:
        mods, edges = analyse(src, args.tests)
        rel = lambda m: name(m, mods, src)  # noqa: E731
        if args.table:
            print(table(mods, edges, src))
        if args.dot:
            print("digraph imports {")
            for mod in sorted(mods, key=rel):
                for d in sorted(edges[mod], key=rel):
                    print(f'  "{rel(mod)}" -> "{rel(d)}";')
            print("}")
        if args.table or args.dot:
            return
        found = circles(edges)
        tops = folders(mods, edges)
        top_found = circles(tops)
        longs = long_functions(src)
        bad = [f for f in longs if not f[3]]
        layers = layering(mods, edges, src)
        print(f"{src.relative_to(root) if src.is_relative_to(root) else src}: {len(mods)} files, "
              f"{sum(len(e) for e in edges.values())} imports, {len(found)} circle(s) between files, "
              f"{len(top_found)} between top-level modules, {len(layers)} against a folder's `May import:`, {len(longs)} function(s) over "
              f"{MAX_LINES} lines ({len(bad)} without a reason)")
        for comp in found:
            print("  circle: " + " -> ".join(rel(m) for m in example(edges, comp)))
        for comp in top_found:
            print("  circle of modules: " + " -> ".join("::".join(m) or "crate" for m in example(tops, comp)))
        for b in layers:
            print("  layering: " + b)
        for path, fn, lines, reason in longs:
            print(f"  long function: {path.relative_to(src)} {fn} ({lines} lines)"
                  + (", reason written" if reason else ""))
        failed = failed or bool(found or top_found or bad or layers)
    if args.write_doc and args.doc:
        text = args.doc.read_text()
        for d, want in doc_tables(args.doc, root, args.tests):
            text = re.sub(r"(<!-- imports: " + re.escape(d) + r" -->\n).*?(<!-- /imports -->)",
                          lambda m: m.group(1) + want + "\n" + m.group(2), text, flags=re.S)
        args.doc.write_text(text)
    elif args.check and args.doc and args.doc.exists():
        for d, _ in doc_tables(args.doc, root, args.tests):
            print(f"{args.doc.name}: the import table of {d} is not the measured one "
                  f"(scripts/architecture.py --write-doc)")
            failed = True
    if args.check and failed:
        sys.exit(1)


if __name__ == "__main__":
    main()
