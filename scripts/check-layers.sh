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
app="$engine engine/app"
declare -A allowed=(
  [core]="core"
  [physics]="$physics"
  [checkpoints]="$io"
  [engine/scene]="$engine" [engine/init]="$engine" [engine/scheduler]="$engine"
  [engine/simulation]="$engine" [engine/observers]="$engine"
  [engine/app]="$app"
  [engine/main]="$app"
  [analysis]="$io analysis"
)
bad=0
for folder in "${!allowed[@]}"; do
  [[ -d $root/$folder ]] || continue
  while IFS= read -r hit; do
    file=${hit%%:*}
    inc=$(sed -E 's/.*#include "([^"]+)".*/\1/' <<<"$hit")
    target=$(dirname "$inc")
    [[ $target == analysis/* ]] && target=analysis
    ok=0
    for a in ${allowed[$folder]}; do [[ $target == "$a" ]] && ok=1; done
    if ((!ok)); then
      echo "check-layers: ${file#$root/} includes $inc (layer of $folder may include: ${allowed[$folder]})"
      bad=1
    fi
  done < <(grep -rHE '^\s*#include "(core|physics|engine|checkpoints|analysis)/' "$root/$folder" --include='*.hpp' --include='*.cpp' --include='*.h' || true)
done
exit $bad
