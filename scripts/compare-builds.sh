#!/usr/bin/env bash
# Two builds of shearcell on the same scenes: every dataset and attribute of each run file, and
# of the final checkpoint (its state, through the format-1 conversion when the builds write
# different checkpoint formats), must be equal bit for bit (a restructuring that must not change a
# result). Prints one line per scene and exits 1 if any differs.
#
# usage: scripts/compare-builds.sh OLD_BIN NEW_BIN [--work DIR] [--quick]
#   OLD_BIN, NEW_BIN  directories holding shearcell (e.g. /tmp/before/build/bin build/bin)
#   --quick           shorter runs (a smoke check; the default runs each scene ~1 s of CPU or more)
# Scenes: periodic N = 2048 and N = 32000, the default cell, the typical cell with glued particles
# and an oscillating bottom, a stress-controlled bottom, the wide cell, a rotating bottom
# (linear-symmetric), a run stopped and resumed, the cell lists and the shells forced, a Couette
# cell beyond the caches (N = 20000: prefetching and look-ahead), and rough spheres in the box.
set -euo pipefail
[[ $# -ge 2 ]] || { sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
OLD=$1 NEW=$2; shift 2
work="" quick=0
while (($#)); do
  case "$1" in
    --work) work="$2"; shift 2 ;;
    --quick) quick=1; shift ;;
    *) echo "compare-builds: unknown option $1" >&2; exit 2 ;;
  esac
done
for b in "$OLD/shearcell" "$NEW/shearcell"; do [[ -x $b ]] || { echo "compare-builds: $b is not an executable" >&2; exit 2; }; done
/usr/bin/python3 -c "import h5py, numpy" 2>/dev/null || { echo "compare-builds: needs python3-h5py" >&2; exit 2; }
export SHEARCELL_NO_FSYNC=1
keep=1
if [[ -z $work ]]; then work=$(mktemp -d "${TMPDIR:-/tmp}/shearcell-compare.XXXXXX"); keep=0; fi
mkdir -p "$work"
: >"$work/empty.ini"
cat >"$work/compare_lib.py" <<'EOF'
def config_eq(x, y):  # keys either build lacks (added with a default) are not compared
    def keys(t):
        t = t.decode() if isinstance(t, bytes) else str(t)
        sec, out = "", {}
        for line in t.splitlines():
            line = line.strip()
            if line.startswith("[") and line.endswith("]"): sec = line[1:-1]
            elif "=" in line and not line.startswith("#"):
                k, v = line.split("=", 1); out[sec + "." + k.strip()] = v.strip()
        return out
    a, b = keys(x), keys(y)
    return all(a[k] == b[k] for k in a.keys() & b.keys())
EOF
f=1; ((quick)) && f=0.2
t() { awk -v a="$1" -v f="$f" 'BEGIN {print a * f}'; }

# name | settings | until (the resumed scene: stops at half and resumes)
scenes=(
  "periodic-2048|--set cell.geometry=periodic --set particles.n=2048 --set particles.epsilon=1 --set particles.mu=0|$(t 0.5)"
  "periodic-32000|--set cell.geometry=periodic --set particles.n=32000 --set particles.epsilon=1 --set particles.mu=0|$(t 0.02)"
  "periodic-rough|--set cell.geometry=periodic --set particles.n=2048|$(t 0.2)"
  "default|--set output.snapshot_dt=0.1|$(t 1)"
  "glued-oscillating|--set top.glued=100 --set bottom.mode=oscillating --set output.snapshot_dt=0.1|$(t 0.3)"
  "stress|--set bottom.mode=stress --set top.glued=100|$(t 0.5)"
  "wide|--set cell.r_inner=5 --set cell.r_outer=15 --set particles.n=5000 --set output.rbins=8|$(t 0.3)"
  "rotating-bottom|--set top.omega=5 --set bottom.omega=-5 --set side.epsilon=1 --set side.mu=0|$(t 1)"
  "cell-lists|--set top.glued=0|$(t 0.5)"
  "shells-window|--set top.glued=100 --set bottom.mode=oscillating|$(t 0.3)"
  "large-couette|--set particles.n=20000 --set cell.r_inner=16 --set cell.r_outer=32|$(t 0.05)"
)
failed=0
same() {  # every dataset and attribute of two HDF5 files equal (NaN equal to NaN)
  PYTHONPATH="$work" /usr/bin/python3 - "$1" "$2" <<'EOF'
import sys, h5py, numpy as np
from compare_lib import config_eq
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
bad = []
def eq(x, y, name=""):
    if name == "config": return config_eq(x, y)
    x, y = np.asarray(x), np.asarray(y)
    if x.shape != y.shape or x.dtype != y.dtype: return False
    return np.array_equal(x, y, equal_nan=x.dtype.kind == "f")
def named(f, k, v):  # a dimension scale's references (file addresses) as the names they point to
    if k == "DIMENSION_LIST": return [[f[r].name for r in dim] for dim in v]
    if k == "REFERENCE_LIST": return [(f[rec[0]].name, int(rec[1])) for rec in v]
    return v
def visit(name, obj):
    other = b.get(name)
    if other is None: bad.append(name); return
    if isinstance(obj, h5py.Dataset) and not eq(obj[()], other[()]): bad.append(name)
    for k, v in obj.attrs.items():
        if k in ("program_version",): continue
        if k in ("DIMENSION_LIST", "REFERENCE_LIST"):
            if k not in other.attrs or named(a, k, v) != named(b, k, other.attrs[k]): bad.append(name + "@" + k)
        elif k not in other.attrs or not eq(v, other.attrs[k], k): bad.append(name + "@" + k)
visit("/", a); a.visititems(visit)
for k, v in a.attrs.items():
    if k != "program_version" and (k not in b.attrs or not eq(v, b.attrs[k], k)): bad.append("/@" + k)
print("same" if not bad else "differs: " + ", ".join(sorted(set(bad))[:6]))
EOF
}
# Two checkpoints hold the same state: equal files, or, when one is of format 1 (before the typed
# sections), its arrays moved to the sections' names as docs/checkpoints.md's conversion table
# says, and every value equal bit for bit.
same_state() {
  PYTHONPATH="$work" /usr/bin/python3 - "$1" "$2" <<'EOF'
import sys, h5py, numpy as np
def state(path):
    f = h5py.File(path, "r")
    s = {}
    for kind in ("f64", "i64", "u64"):
        if kind in f:
            for k, d in f[kind].items(): s[kind + "/" + k] = np.asarray(d[()])
    for k, v in f.attrs.items():
        if k in ("t", "config"): s["@" + k] = v
    if f.attrs["format_version"] != 1: return s
    def split(key, names, kind):
        v = s.pop(key, None)
        if v is None: return
        i = 0
        for n, size in names:
            s[kind + "/" + n] = v[i:i + size]; i += size
    split("f64/engine.kinetic", [("engine.kinetic_integral", 1), ("engine.kinetic_level", 1), ("engine.kinetic_since", 1)], "f64")
    split("u64/totals.counts", [("totals.events", 1), ("totals.pair_collisions", 1), ("totals.wall_collisions", 4),
                                ("totals.glued_collisions", 1), ("totals.cell_crossings", 1), ("totals.stale_events", 1)], "u64")
    split("f64/totals.scalars", [("totals.work_glued", 1), ("totals.dissipated_glued", 1), ("totals.dissipated_pp", 1),
                                 ("totals.torque_glued", 1), ("totals.virial", 1), ("totals.ke_integral", 1),
                                 ("totals.measure_from", 1)], "f64")
    split("f64/controller.state", [("controller.origin", 1), ("controller.y", 1), ("controller.v", 1), ("controller.impulse", 1)], "f64")
    if "i64/engine.next_sample" in s: s["i64/observers.next_sample"] = s.pop("i64/engine.next_sample")
    if "f64/glued" in s:
        g = s.pop("f64/glued").reshape(-1, 4)
        s["f64/glued.c0"] = g[:, :3].reshape(-1).copy(); s["f64/glued.radius"] = g[:, 3].copy()
    for k in [k for k in s if "/profile." in k]: s[k.replace("/profile.", "/profiles.")] = s.pop(k)
    return s
from compare_lib import config_eq
a, b = state(sys.argv[1]), state(sys.argv[2])
ca, cb = a.pop("@config", ""), b.pop("@config", "")
bad = [] if config_eq(ca, cb) else ["@config"]
bad += sorted(k for k in set(a) | set(b) if k not in a or k not in b or not (
    np.asarray(a[k]).shape == np.asarray(b[k]).shape and
    np.array_equal(a[k], b[k], equal_nan=np.asarray(a[k]).dtype.kind == "f")))
print("same" if not bad else "differs: " + ", ".join(bad[:6]))
EOF
}
newest() { ls "$1"/checkpoints/ckpt-*.h5 | sort | tail -1; }
for entry in "${scenes[@]}" "resumed|--set top.glued=100 --set bottom.mode=oscillating|$(t 0.4)"; do
  IFS='|' read -r name settings until <<<"$entry"
  for side in old new; do
    bin=$OLD; [[ $side == new ]] && bin=$NEW
    d="$work/$name-$side"
    rm -rf "$d"
    env_kind=""
    [[ $name == cell-lists ]] && env_kind="SHEARCELL_NEIGHBOURS=cells"
    [[ $name == shells-window ]] && env_kind="SHEARCELL_NEIGHBOURS=shells"
    if [[ $name == resumed ]]; then
      half=$(awk -v u="$until" 'BEGIN {print u / 2}')
      env $env_kind "$bin/shearcell" run "$work/empty.ini" $settings --set run.checkpoint_every=0.05 --out "$d" --until "$half" >/dev/null 2>&1
      env $env_kind "$bin/shearcell" resume "$d" --until "$until" >/dev/null 2>&1
    else
      env $env_kind "$bin/shearcell" run "$work/empty.ini" $settings --set run.checkpoint_every=0.1 --out "$d" --until "$until" >/dev/null 2>&1
    fi
  done
  r=$(same "$work/$name-old/run.h5" "$work/$name-new/run.h5")
  c=$(same_state "$(newest "$work/$name-old")" "$(newest "$work/$name-new")")
  walls=$(/usr/bin/python3 -c "import h5py,sys; print(h5py.File(sys.argv[1])['/log/walls/t'].shape[0])" "$work/$name-new/run.h5")
  printf '%-18s run.h5 %-10s checkpoint %-10s (%s wall records)\n' "$name" "$r" "$c" "$walls"
  [[ $r == same && $c == same ]] || failed=$((failed + 1))
done
if ((failed)); then echo "compare-builds: $failed scene(s) differ; runs kept in $work" >&2; exit 1; fi
echo "compare-builds: every scene identical"
((keep)) || rm -rf "$work"
