#!/usr/bin/env bash
# The layers of docs/architecture.md, checked on the includes: each folder may include only its
# own layer's folders and those below. Prints one line per include that breaks the order and
# exits 1 if there is any.
#
# usage: scripts/check-layers.sh [ROOT]   (ROOT: the source tree, default the repository)
set -euo pipefail
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
physics="core physics"
io="$physics checkpoints"
engine="$io engine/scene engine/init engine/scheduler engine/simulation engine/observers"
app="$engine cli engine/app"
declare -A allowed=(
  [core]="core"
  [physics]="$physics"
  [checkpoints]="$io"
  [cli]="core cli"
  [engine/scene]="$engine" [engine/init]="$engine" [engine/scheduler]="$engine"
  [engine/simulation]="$engine" [engine/observers]="$engine"
  [engine/app]="$app"
  [engine/main]="$app"
  [analysis]="$io cli analysis"
)
bad=0
for folder in "${!allowed[@]}"; do
  [[ -d $root/$folder ]] || continue
  out=$(grep -rHoE '^\s*#include "(core|physics|cli|engine|checkpoints|analysis)/[^"]+"' "$root/$folder" \
          --include='*.hpp' --include='*.cpp' --include='*.h' |
        awk -v root="$root/" -v folder="$folder" -v allowed="${allowed[$folder]}" '
          BEGIN { n = split(allowed, a, " "); for (i = 1; i <= n; i++) ok[a[i]] = 1 }
          {
            file = substr($0, 1, index($0, ":") - 1); sub("^" root, "", file)
            inc = $0; sub(/^[^"]*"/, "", inc); sub(/"$/, "", inc)
            target = inc; sub(/\/[^\/]*$/, "", target)
            if (target ~ /^analysis\//) target = "analysis"
            if (!(target in ok)) printf "check-layers: %s includes %s (layer of %s may include: %s)\n", file, inc, folder, allowed
          }')
  if [[ -n $out ]]; then echo "$out"; bad=1; fi
done
exit $bad
