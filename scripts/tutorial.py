#!/usr/bin/python3
"""Run docs/tutorial.md: every ```sh block in order, and its transcript against the page.

The blocks run in one bash session (so `export` and `$!` carry over, with `set -o pipefail`) in a
scratch directory laid out as a clone: `build/bin` links to --bindir, every other top-level entry
of the repository (`recipes`, `python`, `scripts`, ...) to the source tree, so the page's commands
run as a user types them at the root of a clone. A command that exits non-zero stops the run,
named with its line in the page. The ```text block right under a ```sh block is that block's
output (stdout and stderr together); the check compares the two after masking what differs from
run to run (`normalise`): dates, wall and CPU times, rates, peak memory, process ids, snakemake's log names,
and the lines `shearcell watch` prints while the run is still going (their number and content
depend on the machine's speed; the final line is compared). Everything else, the engine's event
counts, the analyses' numbers, the files written, must be what the page shows: the engine is
bit-reproducible, so a stale transcript fails.

A block preceded by `<!-- tutorial: needs slurm -->` runs only where Slurm answers (`sbatch` on
PATH and `sinfo` replying); elsewhere it is skipped, and said so.

  scripts/tutorial.py [--bindir build/bin] [--doc docs/tutorial.md]   # run and check
  scripts/tutorial.py --transcript           # run, then rewrite the page's text blocks
  scripts/tutorial.py --work DIR             # scratch in DIR (kept); default a temporary
                                             # directory, removed unless something failed
Prints `tutorial: ok ...` last when every block ran and matched; exit status 1 otherwise.
"""
import argparse
import difflib
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FENCE = re.compile(r"^```(\S*)\s*$")
NEEDS = re.compile(r"^<!--\s*tutorial:\s*needs\s+(\w+)\s*-->\s*$")
HEREDOC = re.compile(r"<<-?\s*(['\"]?)([A-Za-z_][A-Za-z0-9_]*)\1")
MARK = re.compile(r"\n?@@tutorial (block|fail) (\d+) (\d+) ([0-9.]+)@@\n")
HOME_SHOWN = "~/shearcell"  # the scratch clone's path as the page shows it
MASKS = [
    (re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?Z"), "<date>"),
    (re.compile(r"\bpid \d+"), "pid <pid>"),
    (re.compile(r"\b(wall|CPU) [0-9.e+-]+ s\b"), r"\1 <s> s"),
    (re.compile(r"[0-9.e+-]+ events/s"), "<rate> events/s"),
    (re.compile(r"\bpeak memory [0-9.e+-]+ MB"), "peak memory <MB> MB"),
    (re.compile(r"\bETA [^,]*"), "ETA <s>"),
    (re.compile(r"\.snakemake/log/\S+\.snakemake\.log"), ".snakemake/log/<date>.snakemake.log"),
    (re.compile(r"^\[\w{3} \w{3} [ \d]\d \d\d:\d\d:\d\d \d{4}\]$", re.M), "[<date>]"),
    (re.compile(r"external jobid '?\d+'?"), "external jobid <id>"),
    # watch's refreshes of a run still going: as many as the machine's speed allows
    (re.compile(r"^running \(pid <pid>\): .*\n?", re.M), ""),
]


def normalise(text):
    for pattern, repl in MASKS:
        text = pattern.sub(repl, text)
    return text.rstrip("\n")


class Block:
    def __init__(self, line, body, needs):
        self.line = line          # 1-based line of the opening fence
        self.body = body          # lines between the fences
        self.needs = needs        # None or "slurm"
        self.commands = split_commands(body, line + 1)
        self.transcript = None    # (first, last) line indices (0-based) of the text block's fences

    def expected(self, lines):
        if self.transcript is None:
            return ""
        a, b = self.transcript
        return "\n".join(lines[a + 1:b])


def split_commands(body, first_line):
    """Commands of a block: a line, with its `\\` continuations and here-documents; (line, text)."""
    out, i = [], 0
    while i < len(body):
        line = body[i]
        if not line.strip() or line.lstrip().startswith("#"):
            i += 1
            continue
        start, cmd = i, [line]
        while cmd[-1].endswith("\\") and i + 1 < len(body):
            i += 1
            cmd.append(body[i])
        heredoc = HEREDOC.search(line)
        if heredoc:
            delim = heredoc.group(2)
            while i + 1 < len(body):
                i += 1
                cmd.append(body[i])
                if body[i].strip() == delim:
                    break
            else:
                sys.exit(f"tutorial: line {first_line + start}: here-document without its {delim}")
        out.append((first_line + start, "\n".join(cmd)))
        i += 1
    return out


def parse(lines):
    blocks, i, needs, last = [], 0, None, None
    while i < len(lines):
        m = NEEDS.match(lines[i])
        if m:
            needs = m.group(1)
            i += 1
            continue
        m = FENCE.match(lines[i])
        if not m:
            if lines[i].strip():
                needs, last = None, None
            i += 1
            continue
        j = i + 1
        while j < len(lines) and lines[j].rstrip() != "```":
            j += 1
        if j == len(lines):
            sys.exit(f"tutorial: line {i + 1}: a ``` block that does not end")
        if m.group(1) == "sh":
            last = Block(i + 1, lines[i + 1:j], needs)
            blocks.append(last)
        elif m.group(1) == "text" and last is not None and last.transcript is None:
            last.transcript = (i, j)
        else:
            last = None
        needs = None
        i = j + 1
    return blocks


def slurm_answers():
    if not shutil.which("sbatch") or not shutil.which("sinfo"):
        return False, "no sbatch or sinfo on PATH"
    try:
        r = subprocess.run(["sinfo", "-h"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=20)
    except subprocess.TimeoutExpired:
        return False, "sinfo did not answer in 20 s"
    return (r.returncode == 0), f"sinfo exited with {r.returncode}"


def lay_out(work, bindir):
    """The scratch clone: build/bin -> bindir, every top-level entry of the source tree linked."""
    os.makedirs(os.path.join(work, "build"))
    os.symlink(bindir, os.path.join(work, "build", "bin"))
    for name in sorted(os.listdir(ROOT)):
        if name.startswith((".", "build")) or name in ("results", "runs"):
            continue
        os.symlink(os.path.join(ROOT, name), os.path.join(work, name))


def session_script(blocks, skip):
    out = ["set -o pipefail", "trap '__tutorial_jobs=$(jobs -p); [ -z \"$__tutorial_jobs\" ] || kill $__tutorial_jobs' EXIT"]
    for k, b in enumerate(blocks):
        if k in skip:
            continue
        for c, (_, cmd) in enumerate(b.commands):
            if c == 0:
                out.append(f"printf '\\n@@tutorial block {k} {c} %s@@\\n' \"${{EPOCHREALTIME:-0}}\"")
            out.append(cmd)
            out.append(f"__tutorial_rc=$?; if [ $__tutorial_rc -ne 0 ]; then "
                       f"printf '\\n@@tutorial fail {k} {c} %s@@\\n' $__tutorial_rc; exit 1; fi")
    out.append(f"printf '\\n@@tutorial block {len(blocks)} 0 %s@@\\n' \"${{EPOCHREALTIME:-0}}\"")
    return "\n".join(out) + "\n"


def run_session(script, work, timeout):
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.Popen(["bash", "--noprofile", "--norc", "-c", script], cwd=work, env=env,
                         stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         start_new_session=True)
    try:
        out, _ = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        return out.decode("utf-8", "replace"), f"timed out after {timeout} s"
    return out.decode("utf-8", "replace"), None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "tutorial.md"))
    ap.add_argument("--bindir", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--work", help="scratch directory (made, must not exist; kept)")
    ap.add_argument("--transcript", action="store_true", help="rewrite the text blocks with the outputs")
    ap.add_argument("--timeout", type=float, default=900, help="for the whole session, s (900)")
    args = ap.parse_args()
    bindir = os.path.abspath(args.bindir)
    for prog in ("shearcell", "shearcell-analyze"):
        if not os.access(os.path.join(bindir, prog), os.X_OK):
            sys.exit(f"tutorial: {bindir}/{prog}: no such program (build it, or give --bindir)")
    with open(args.doc, encoding="utf-8") as f:
        lines = f.read().split("\n")
    blocks = parse(lines)
    if not blocks:
        sys.exit(f"tutorial: {args.doc}: no ```sh blocks")
    doc_name = os.path.relpath(os.path.abspath(args.doc), ROOT)
    if doc_name.startswith(".."):
        doc_name = os.path.abspath(args.doc)
    skip = {}
    for k, b in enumerate(blocks):
        if b.needs == "slurm":
            ok, why = slurm_answers()
            if not ok:
                skip[k] = why
        elif b.needs is not None:
            sys.exit(f"tutorial: {doc_name}:{b.line - 1}: unknown need '{b.needs}'")

    if args.work:
        os.makedirs(args.work)
        scratch, keep = os.path.abspath(args.work), True
    else:
        scratch, keep = tempfile.mkdtemp(prefix="shearcell-tutorial-"), False
    work = os.path.join(scratch, "shearcell")
    lay_out(work, bindir)

    t0 = time.monotonic()
    out, timed_out = run_session(session_script(blocks, skip), work, args.timeout)
    elapsed = time.monotonic() - t0
    parts = MARK.split(out)
    # parts: [before, kind, k, c, value, text, kind, k, c, value, text, ...]
    outputs, starts, failure = {}, {}, None
    for i in range(1, len(parts), 5):
        kind, k, c, value, text = parts[i], int(parts[i + 1]), int(parts[i + 2]), parts[i + 3], parts[i + 4]
        if kind == "block":
            starts[k] = float(value)
            if k < len(blocks):
                outputs[k] = text
        else:
            failure = (k, c, int(value))
    failed = False
    if failure or timed_out or len(blocks) not in starts:
        failed = True
        if failure:
            k, c, rc = failure
        else:
            k = max(outputs) if outputs else 0
            c, rc = None, None
        b = blocks[k]
        if c is not None:
            line, cmd = b.commands[c]
            print(f"tutorial: {doc_name}:{line}: `{cmd.splitlines()[0]}` exited with status {rc}", file=sys.stderr)
        else:
            print(f"tutorial: {doc_name}:{b.line}: the block did not finish ({timed_out or 'the session ended'})",
                  file=sys.stderr)
        print(f"its block's output:\n{outputs.get(k, out)}", file=sys.stderr)

    shown = {k: text.replace(work, HOME_SHOWN).replace(scratch, HOME_SHOWN).rstrip("\n")
             for k, text in outputs.items()}
    for k, why in skip.items():
        print(f"tutorial: {doc_name}:{blocks[k].line}: skipped (needs slurm: {why})")
    ends = sorted(starts)
    times = ", ".join(f"line {blocks[k].line} {starts[n] - starts[k]:.1f} s" for k, n in zip(ends, ends[1:]))
    if not failed:
        print(f"tutorial: blocks' wall times: {times}")

    if args.transcript and not failed:
        rewrite(args.doc, lines, blocks, shown, skip)
        print(f"tutorial: rewrote the transcripts of {doc_name} ({len(shown)} blocks, {elapsed:.1f} s)")
    elif not failed:
        stale = 0
        for k, b in enumerate(blocks):
            if k in skip:
                continue
            want, got = normalise(b.expected(lines)), normalise(shown[k])
            if want != got:
                stale += 1
                diff = difflib.unified_diff(want.split("\n"), got.split("\n"), "page", "run", lineterm="")
                print(f"tutorial: {doc_name}:{b.line}: the output differs from the page's transcript "
                      f"(masked as the check compares them):\n" + "\n".join(diff), file=sys.stderr)
        if stale:
            failed = True
            print(f"tutorial: {stale} transcript(s) stale; after checking the new output, "
                  f"`scripts/tutorial.py --bindir BINDIR --transcript` rewrites them", file=sys.stderr)
        else:
            ran = sum(len(b.commands) for k, b in enumerate(blocks) if k not in skip)
            print(f"tutorial: ok: {ran} commands in {len(blocks) - len(skip)} blocks matched their transcripts, "
                  f"{len(skip)} skipped, in {elapsed:.1f} s")
    if failed or keep:
        print(f"tutorial: scratch {'kept' if failed else 'in'}: {scratch}", file=sys.stderr)
    else:
        shutil.rmtree(scratch, ignore_errors=True)
    return 1 if failed else 0


def rewrite(path, lines, blocks, shown, skip):
    """Each run block's text block set to its output (none when the output is empty)."""
    new, i = [], 0
    edits = {}
    for k, b in enumerate(blocks):
        if k in skip:
            continue
        close = b.line + len(b.body)  # 0-based index of the sh block's closing fence
        text = ["```text"] + shown[k].split("\n") + ["```"] if shown[k] else []
        end = b.transcript[1] if b.transcript else close
        edits[close] = (end, text)
    while i < len(lines):
        new.append(lines[i])
        if i in edits:
            end, text = edits[i]
            new.extend(text)
            i = end
        i += 1
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write("\n".join(new))
    os.replace(tmp, path)


if __name__ == "__main__":
    sys.exit(main())
