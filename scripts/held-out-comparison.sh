#!/usr/bin/env bash
# The paper's discriminators and the calibrated limits on people they never saw, with the
# training subjects only (S8 is never read): leave one of S1, S5, S6, S7 out, build both sets
# from the other three — the paper's maps and discriminators (`train maps`, `train table`), the
# calibrated limits with their own leave-one-out over those three (`train maps --limits
# calibrated`) — and judge both on the one left out (`train eval`). Then, per joint:
# - the discriminators' mean held-out acceptance (lowest fold) and mean volume;
# - the calibrated map's mean volume at that same mean held-out acceptance, read off its mean
#   held-out acceptance–volume curve (the eight coverages each build keeps, linear between);
# - the calibrated map at its default coverage 0.99: mean held-out acceptance (lowest), volume;
# - its discriminators (`train table` on the calibrated maps): mean held-out acceptance
#   (lowest), mean volume, and per fold the points of acceptance they differ from their map by.
# A last line counts the (fold, joint) pairs whose discriminator accepts within 0.2 points of
# its map, and those whose volume is within 15 % of its map's, with the range of the volumes
# against the map's (from the printed two-decimal figures).
#
# Usage: scripts/held-out-comparison.sh [H36M_DIR] [OUT_DIR]
# Defaults: $JOINT_LIMITS_DATA/h36m, else ../shared/data/h36m beside the repository;
# target/held-out. Relative paths are taken from the current folder. About 16 minutes on
# 2 cores; prints a markdown table on stdout, progress on stderr.
set -euo pipefail
export LC_ALL=C
here=$PWD
root=$(cd "$(dirname "$0")/.." && pwd)
absolute() { case $1 in /*) echo "$1" ;; *) echo "$here/$1" ;; esac; }
if [ $# -ge 1 ]; then
  data=$(absolute "$1")
elif [ -n "${JOINT_LIMITS_DATA:-}" ]; then
  data=$(absolute "$JOINT_LIMITS_DATA")/h36m
else
  data=$root/../shared/data/h36m
fi
out=$(absolute "${2:-$root/target/held-out}")
subjects=(S1 S5 S6 S7)
mkdir -p "$out"
cd "$root"
cargo build --release -q -p train
train=${CARGO_TARGET_DIR:-$root/target}/release/train

# Runs train with its arguments, its stderr kept in the log named first, shown if it fails.
run() {
  local log=$1
  shift
  "$train" "$@" </dev/null 2>"$log" || { cat "$log" >&2; echo "failed: train $*" >&2; exit 1; }
}

# The first markdown table whose header cell 1 is `joint` and has a cell `name`: "joint value"
# per row. The eval output's second table (the calibrated curve) has no such cell. Fails,
# naming the column, when no table has it (a renamed column of `train eval`).
column() {
  awk -F'|' -v name="$1" '
    /^\| joint/ { c = 0; for (i = 2; i < NF; i++) { h = $i; gsub(/^ +| +$/, "", h); if (h == name) c = i }; found = found || c; next }
    /^\|---/ { next }
    /^\| / && c { j = $2; v = $c; gsub(/ /, "", j); gsub(/ /, "", v); print j, v; next }
    c && !/^\|/ { exit }
    END { if (!found) { print "train eval printed no column \"" name "\"" > "/dev/stderr"; exit 1 } }'
}

# The calibrated curve of an eval output: "joint curve USED a1 v1 a2 v2 …" per row, the
# coverages in the header's order, USED the position of the one the limits use (in brackets).
curve() {
  awk -F'|' '
    /^\| joint \| \[?0\./ { on = 1; for (i = 3; i < NF; i++) if ($i ~ /\[/) used = i - 2; next }
    on && /^\|---/ { next }
    on && /^\| / { j = $2; gsub(/ /, "", j); line = j " curve " used
      for (i = 3; i < NF; i++) { split($i, p, "/"); line = line " " p[1] + 0 " " p[2] + 0 }
      print line; next }
    on { exit }'
}

for held in "${subjects[@]}"; do
  rest=$(printf '%s\n' "${subjects[@]}" | grep -vx "$held" | paste -sd,)
  fold=$out/$held
  mkdir -p "$fold"
  echo "fold $held: both sets from $rest, judged on $held" >&2
  run "$fold/maps.log" maps --data "$data" --subjects "$rest" --out "$fold/paper" >/dev/null
  run "$fold/table.log" table --maps "$fold/paper" --out "$fold/paper" >/dev/null
  run "$fold/eval.log" eval --data "$data/$held" --limits "$fold/paper" --samples 1000000 >"$fold/paper.md"
  run "$fold/calibrated.log" maps --data "$data" --subjects "$rest" --limits calibrated --coverage 0.99 --out "$fold/calibrated" >/dev/null
  run "$fold/table-calibrated.log" table --maps "$fold/calibrated" --out "$fold/calibrated" >/dev/null
  run "$fold/eval-calibrated.log" eval --data "$data/$held" --limits "$fold/calibrated" --samples 1000000 \
    >"$fold/calibrated.md"
  column "net accept" <"$fold/paper.md" | awk '{ print $1, "paper", $2 }'
  column "net volume" <"$fold/paper.md" | awk '{ print $1, "paper-volume", $2 }'
  curve <"$fold/calibrated.md"
  for name in "map accept" "net accept" "map volume" "net volume"; do
    column "$name" <"$fold/calibrated.md" | awk -v row="calibrated-${name/ /-}" '{ print $1, row, $2 }'
  done
done >"$out/figures.txt"

# Rows of figures.txt, one per fold each: "joint paper A", "joint paper-volume V",
# "joint curve USED a1 v1 … a8 v8", "joint calibrated-{map,net}-{accept,volume} X" (the
# calibrated set with its discriminators). Every joint must have every row in every fold.
awk -v folds=${#subjects[@]} -v coverage=0.99 '
  { if (NF < 3) { print "no figure: " $0 > "/dev/stderr"; bad = 1; exit 1 }
    for (i = 3; i <= NF; i++) if ($i !~ /^[0-9.]+$/) { print "not a number: " $0 > "/dev/stderr"; bad = 1; exit 1 } }
  $2 == "paper" { if (!($1 in seen)) { order[++n] = $1; seen[$1] = 1 }
    pa[$1] += $3; pn[$1]++; if (!($1 in plow) || $3 < plow[$1]) plow[$1] = $3 }
  $2 == "paper-volume" { pv[$1] += $3; pvn[$1]++ }
  $2 == "curve" { cn[$1]++; used[$1] = $3; levels = (NF - 3) / 2
    for (k = 1; k <= levels; k++) { ca[$1, k] += $(2 + 2 * k); cv[$1, k] += $(3 + 2 * k) }
    u = $(2 + 2 * $3); if (!($1 in clow) || u < clow[$1]) clow[$1] = u }
  $2 ~ /^calibrated-/ { f = ++rows[$1, $2]; fig[$1, $2, f] = $3 }
  END {
    if (bad) exit 1
    print "| joint | paper discriminator: mean held-out accept % (lowest) | its mean volume % | calibrated map at that mean acceptance: volume % | calibrated map at coverage " coverage ": mean held-out accept % (lowest) | its mean volume % | its discriminator: mean held-out accept % (lowest) | its mean volume % | discriminator − map, accept points per fold |"
    print "|---|---:|---:|---:|---:|---:|---:|---:|---|"
    for (r = 1; r <= n; r++) {
      j = order[r]
      if (pn[j] != folds || pvn[j] != folds || cn[j] != folds) { print j ": not in every fold" > "/dev/stderr"; exit 1 }
      if (rows[j, "calibrated-map-accept"] != folds || rows[j, "calibrated-net-accept"] != folds \
        || rows[j, "calibrated-map-volume"] != folds || rows[j, "calibrated-net-volume"] != folds) {
        print j ": calibrated figures not in every fold" > "/dev/stderr"; exit 1 }
      na = 0; nv = 0; nlow = ""; gaps = ""
      for (f = 1; f <= folds; f++) {
        if (fig[j, "calibrated-map-volume", f] <= 0) { print j ": a map of no volume" > "/dev/stderr"; exit 1 }
        x = fig[j, "calibrated-net-accept", f] + 0; na += x; if (nlow == "" || x < nlow) nlow = x
        nv += fig[j, "calibrated-net-volume", f]
        g = x - fig[j, "calibrated-map-accept", f]; gaps = gaps (f > 1 ? ", " : "") sprintf("%+.2f", g)
        if (g >= -0.2 - 1e-9 && g <= 0.2 + 1e-9) near++
        ratio = fig[j, "calibrated-net-volume", f] / fig[j, "calibrated-map-volume", f]
        if (ratio >= 0.85 && ratio <= 1.15) tight++
        if (pairs == 0 || ratio < rlow) rlow = ratio
        if (pairs == 0 || ratio > rhigh) rhigh = ratio
        pairs++
      }
      a = pa[j] / folds
      # The mean curve; its acceptance rises with the coverage (the regions are nested).
      for (k = 1; k <= levels; k++) { ma[k] = ca[j, k] / folds; mv[k] = cv[j, k] / folds }
      if (a <= ma[1]) eq = sprintf("≤ %.2f", mv[1])
      else if (a > ma[levels]) eq = sprintf("> %.2f (reaches %.2f)", mv[levels], ma[levels])
      else for (k = 1; k < levels; k++) if (a <= ma[k + 1]) {
        eq = sprintf("%.2f", mv[k] + (mv[k + 1] - mv[k]) * (a - ma[k]) / (ma[k + 1] - ma[k])); break }
      k = used[j]
      printf "| %s | %.2f (%.2f) | %.2f | %s | %.2f (%.2f) | %.2f | %.2f (%.2f) | %.2f | %s |\n", j, a, plow[j], pv[j] / folds, eq, ma[k], clow[j], mv[k], na / folds, nlow, nv / folds, gaps
    }
    printf "\nThe calibrated discriminators accept within 0.2 points of their map on %d of %d (fold, joint) pairs, at a volume within 15 %% of their map'"'"'s on %d (%+.1f to %+.1f %%).\n", near, pairs, tight, 100 * (rlow - 1), 100 * (rhigh - 1)
  }' "$out/figures.txt"
