"""The steady window's blocks (recipes/registry.py `blocked`, the validation's batch means), for
tests/test_recipes.cpp.

usage: check_blocks.py RESULTS_DIR SCALE BINDIR
    For every analysis made over the steady window and over its BLOCKS blocks:
    - the blocks follow one another from the window's start: block 1 starts where the window
      does, each later one at or after the end of the one before, the last ends at the window's
      end at the latest (for averaged analyses, whose windows report their last whole interval's
      end, within one interval of it);
    - snapshots re-binned (profiles --source snapshots): the blocks' samples are the window's
      (their counts add up), and the samples-weighted mean of the blocks' volume fractions is the
      window's in every bin, to round-off (the pool's nu is the mean over its samples);
    - averaging windows (stress, corr): the blocks hold the window's averaging intervals but at
      most one per boundary between blocks (each block starts its own grid of intervals).
    Properties of the partition, not values of a run.

Exit 0 and "ok ..." when everything holds; 1 with every fault.
"""
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "recipes"))
sys.path.insert(0, os.path.join(ROOT, "python"))
import registry  # noqa: E402
from shearcell import load_result  # noqa: E402


def main(results, scale, bindir):
    R = registry.Registry(scale, results=results, bindir=bindir)
    n = registry.Registry.BLOCKS
    faults, checked = [], 0
    for (scene, name) in sorted(R.analyses):
        if not name.endswith("-block1"):
            continue
        base = name[:-len("-block1")]
        path = R.analysis_file(scene, base)
        paths = [R.analysis_file(scene, f"{base}-block{b}") for b in range(1, n + 1)]
        if not all(os.path.exists(p + ".json") for p in [path] + paths):
            faults.append(f"{scene} {base}: a result of the window or its blocks is missing")
            continue
        whole = json.load(open(path + ".json"))
        blocks = [json.load(open(p + ".json")) for p in paths]
        where = f"{scene} {base}"
        eps = 1e-9 * max(1.0, abs(whole["t_to"]))
        if abs(blocks[0]["t_from"] - whole["t_from"]) > eps:
            faults.append(f"{where}: block 1 starts at {blocks[0]['t_from']}, the window at {whole['t_from']}")
        for a, b in zip(blocks, blocks[1:]):
            if b["t_from"] < a["t_to"] - eps:
                faults.append(f"{where}: a block starts at {b['t_from']} before the one before ends ({a['t_to']})")
        # An averaged analysis reports the end of its last whole interval (within dt of the
        # window's end): the last block's own grid of intervals may end up to dt later.
        if blocks[-1]["t_to"] > whole["t_to"] + whole.get("dt", 0.0) + eps:
            faults.append(f"{where}: the last block ends at {blocks[-1]['t_to']}, after the window ({whole['t_to']})")
        if whole.get("source") == "snapshots":
            if sum(b["samples"] for b in blocks) != whole["samples"]:
                faults.append(f"{where}: the blocks hold {sum(b['samples'] for b in blocks)} snapshots, "
                              f"the window {whole['samples']}")
            nu = np.array([load_result(p)["profiles/steady/y_nu"] for p in paths])
            w = np.array([b["samples"] for b in blocks], float)
            pooled = (w[:, None] * nu).sum(axis=0) / w.sum()
            ref = load_result(path)["profiles/steady/y_nu"]
            m = np.isfinite(ref)
            if not np.allclose(pooled[m], ref[m], rtol=1e-12, atol=1e-15) or not np.array_equal(m, np.isfinite(pooled)):
                faults.append(f"{where}: the blocks' weighted nu {pooled} is not the window's {ref}")
        if "n_windows" in whole:
            got = sum(b["n_windows"] for b in blocks)
            if not whole["n_windows"] - (n - 1) <= got <= whole["n_windows"]:
                faults.append(f"{where}: the blocks hold {got} averaging intervals, the window {whole['n_windows']}")
        checked += 1
    if checked == 0:
        faults.append("no analysis over the steady window's blocks found")
    for f in faults:
        print("check_blocks:", f)
    if faults:
        return 1
    print(f"check_blocks: ok: {checked} analyses and their {n} blocks")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    sys.exit(main(*sys.argv[1:]))
