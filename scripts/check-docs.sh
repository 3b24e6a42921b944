#!/usr/bin/env bash
# The documentation's rules (docs/README.md, "Journal"), checked on the text. Prints one line per fault
# and exits 1 if there is any:
# - a relative markdown link in README.md or docs/ whose file (or #anchor) does not exist;
# - a citation `docs/PAGE.md` in the docs, the code, the scripts or the tests naming no page, or a
#   section of it that is not there: `docs/PAGE.md, "Section"` or `*Section*` (a heading, its
#   number left out, or a bold label `**Section.**` opening a line, that begins so) and
#   `docs/PAGE.md §N` or `section N` (a heading numbered N); `docs/PAGE.md, Section)` unquoted
#   where the name is capitalised and ends the parenthesis, clause or string;
# - a page of docs/ that the index, docs/README.md, does not link;
# - a reference page over 200 lines (docs/journal/, the generated docs/bad-input.md and the tutorial,
#   whose length is its transcripts, excepted).
#
# usage: scripts/check-docs.sh [ROOT]   (ROOT: the source tree, default the repository)
set -euo pipefail
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
exec /usr/bin/python3 - "$root" <<'PY'
import os, re, sys

root = sys.argv[1]
MAX_LINES = 200
faults = []

def rel(p):
    return os.path.relpath(p, root)

def slug(heading):
    # GitHub's anchors: lower case, markup and punctuation dropped, spaces to hyphens.
    s = heading.strip().lower()
    s = re.sub(r"[`*]", "", s)
    s = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", s)
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")

def plain(heading):
    s = re.sub(r"[`*_]", "", heading).strip()
    return re.sub(r"\s+", " ", s)

headings, labels, raw = {}, {}, {}   # path -> headings, bold labels (markup dropped), headings
def headings_of(path):
    if path not in headings:
        hs, ls, rs, fence = [], [], [], False
        with open(path, encoding="utf-8") as f:
            for line in f:
                if line.startswith("```"):
                    fence = not fence
                elif not fence and re.match(r"#{1,6} ", line):
                    hs.append(plain(line.lstrip("#")))
                    rs.append(line.lstrip("#").strip())
                elif not fence:
                    m = re.match(r"\s*(?:[-*] )?\*\*([^*]+)\*\*", line)
                    if m:
                        ls.append(plain(m.group(1)))
        headings[path], labels[path], raw[path] = hs, ls, rs
    return headings[path]

def sections_of(path):
    hs = headings_of(path)
    return hs + [re.sub(r"^\d+(\.\d+)*\.? ", "", h) for h in hs] + labels[path]

def anchors_of(path):
    seen, out = {}, set()
    headings_of(path)
    for h in raw[path]:
        a = slug(h)
        n = seen.get(a, 0)
        out.add(a if n == 0 else f"{a}-{n}")
        seen[a] = n + 1
    return out

docs = os.path.join(root, "docs")
pages = [p for p in [os.path.join(root, "README.md")] if os.path.exists(p)]
for d, _, files in os.walk(docs):
    pages += [os.path.join(d, f) for f in sorted(files) if f.endswith(".md")]

# 1. Relative links.
link = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
for page in pages:
    fence = False
    with open(page, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            if line.startswith("```"):
                fence = not fence
                continue
            if fence:
                continue
            for target in link.findall(line):
                if re.match(r"[a-z]+:", target):
                    continue
                path, _, anchor = target.partition("#")
                dest = os.path.normpath(os.path.join(os.path.dirname(page), path)) if path else page
                if not os.path.exists(dest):
                    faults.append(f"{rel(page)}:{n}: link to {target}: no such file")
                elif anchor and dest.endswith(".md") and anchor not in anchors_of(dest):
                    faults.append(f"{rel(page)}:{n}: link to {target}: no such heading in {rel(dest)}")

# 2. Citations by name.
cite = re.compile(r"docs/((?:journal/)?[A-Za-z0-9_-]+\.md)"
                  r"(?:(?:,|:)? ?(?:\"([^\"]+)\"|\*([^*]+)\*)"
                  r"|,? ?(?:§|section )(\d+(?:\.\d+)?)"
                  r"|, ([A-Z][A-Za-z0-9' -]*?)(?=[)\";]|$))?")
trees = ["core", "physics", "checkpoints", "engine", "analysis", "cli", "recipes", "scripts",
         "bench", "tests", "python", "fuzz", "docs"]
sources = [p for p in (os.path.join(root, "README.md"), os.path.join(root, "CMakeLists.txt"))
           if os.path.exists(p)]
for t in trees:
    for d, dirs, files in os.walk(os.path.join(root, t)):
        dirs[:] = [x for x in dirs if x not in ("data", "__pycache__")]
        sources += [os.path.join(d, f) for f in files
                    if re.search(r"\.(hpp|cpp|h|py|sh|md|txt|yaml|ini|cmake)$|^Snakefile$", f)]
for src in sources:
    if src.endswith("check-docs.sh"):
        continue
    try:
        text = open(src, encoding="utf-8").read().splitlines()
    except UnicodeDecodeError:
        continue
    for n, line in enumerate(text, 1):
        for m in cite.finditer(line):
            page = os.path.join(docs, m.group(1))
            if not os.path.exists(page):
                faults.append(f"{rel(src)}:{n}: cites docs/{m.group(1)}: no such page")
                continue
            section = m.group(2) or m.group(3) or m.group(5)
            number = m.group(4)
            hs = headings_of(page)
            if section and not any(h.lower().startswith(plain(section).lower())
                                   for h in sections_of(page)):
                faults.append(f"{rel(src)}:{n}: cites {m.group(0)}: no such section")
            if number and not any(re.match(re.escape(number) + r"[. ]", h) for h in hs):
                faults.append(f"{rel(src)}:{n}: cites {m.group(0)}: no such section")

# 3. The index lists every page.
index = os.path.join(docs, "README.md")
listed = {os.path.normpath(os.path.join(docs, t.partition("#")[0]))
          for t in link.findall(open(index, encoding="utf-8").read())} if os.path.exists(index) else set()
for page in pages:
    if page != index and os.path.dirname(page).startswith(docs) and page not in listed:
        faults.append(f"docs/README.md: does not list {rel(page)}")

# 4. Length of the reference pages.
for page in pages:
    r = rel(page)
    if r.startswith("docs/journal/") or r in ("docs/bad-input.md", "docs/tutorial.md", "README.md"):
        continue
    lines = sum(1 for _ in open(page, encoding="utf-8"))
    if lines > MAX_LINES:
        faults.append(f"{r}: {lines} lines (a reference page has at most {MAX_LINES})")

for f in faults:
    print("check-docs:", f)
sys.exit(1 if faults else 0)
PY
