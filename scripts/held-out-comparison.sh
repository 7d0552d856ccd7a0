#!/usr/bin/env bash
# The paper's discriminators and the calibrated limits at equal held-out coverage, on the
# training subjects only (S8 is never read).
#
# 1. Leave one of S1, S5, S6, S7 out: build the paper's maps and discriminators from the other
#    three and judge them on the one left out (`train maps`, `train table`, `train eval`).
# 2. Per joint, the discriminators' mean held-out acceptance over the four folds becomes the
#    coverage of a calibrated build over the same four subjects, whose own leave-one-out
#    figures (`CV accept`, `CV vol %`) are read from `train maps --limits calibrated`.
# Both volumes are then means over the same four folds, each from three subjects.
#
# Usage: scripts/held-out-comparison.sh [H36M_DIR] [OUT_DIR]
# (defaults: $JOINT_LIMITS_DATA/h36m or ../shared/data/h36m; target/held-out). About 10 minutes
# on 2 cores; prints a markdown table.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${1:-${JOINT_LIMITS_DATA:-../shared/data}/h36m}
out=${2:-target/held-out}
subjects=(S1 S5 S6 S7)
cargo build --release -q -p train
train=target/release/train

# The value of column `name` (a header cell) of each joint row of a markdown table: "joint value".
column() {
  awk -F'|' -v name="$1" '
    NR == 1 { next }
    /^\| joint/ { for (i = 2; i < NF; i++) { h = $i; gsub(/^ +| +$/, "", h); if (h == name) c = i }; next }
    /^\|---/ { next }
    /^\| / && c { j = $2; v = $c; gsub(/ /, "", j); gsub(/ /, "", v); print j, v }'
}

for held in "${subjects[@]}"; do
  rest=$(printf '%s\n' "${subjects[@]}" | grep -vx "$held" | paste -sd,)
  fold="$out/$held"
  mkdir -p "$fold"
  echo "fold $held: paper maps and discriminators from $rest" >&2
  "$train" maps --data "$data" --subjects "$rest" --out "$fold/paper" >/dev/null 2>&1
  "$train" table --maps "$fold/paper" --out "$fold/paper" >/dev/null 2>&1
  "$train" eval --data "$data/$held" --limits "$fold/paper" --samples 1000000 >"$fold/eval.md" 2>/dev/null
  column "net accept" <"$fold/eval.md" >"$fold/accept.txt"
  column "net volume" <"$fold/eval.md" >"$fold/volume.txt"
done

# Per joint: mean and lowest held-out acceptance, mean volume (percent).
cat "$out"/S*/accept.txt | awk '{ s[$1] += $2; n[$1]++; if (!($1 in m) || $2 < m[$1]) m[$1] = $2 }
  END { for (j in s) printf "%s %.4f %.2f\n", j, s[j] / n[j], m[j] }' >"$out/paper-accept.txt"
cat "$out"/S*/volume.txt | awk '{ s[$1] += $2; n[$1]++ } END { for (j in s) printf "%s %.2f\n", j, s[j] / n[j] }' >"$out/paper-volume.txt"

echo "| joint | paper discriminator: mean held-out accept % (lowest) | its mean volume % | calibrated at that coverage: CV accept % (lowest) | its CV volume % |"
echo "|---|---:|---:|---:|---:|"
# Joints in the order the evaluations list them.
while read -r joint _; do
  read -r _ accept lowest < <(grep "^$joint " "$out/paper-accept.txt")
  read -r _ volume < <(grep "^$joint " "$out/paper-volume.txt")
  coverage=$(awk -v a="$accept" 'BEGIN { printf "%.4f", a / 100 }')
  echo "joint $joint: calibrated limits at coverage $coverage" >&2
  row=$("$train" maps --data "$data" --subjects "$(IFS=,; echo "${subjects[*]}")" --limits calibrated \
    --coverage "$coverage" --out "$out/calibrated-$joint" 2>&1 >/dev/null | awk -v j="$joint" '$1 == j { print $5, $6, $7 }')
  read -r cv_accept cv_min cv_volume <<<"$row"
  printf '| %s | %.2f (%.2f) | %.2f | %s (%s) | %s |\n' "$joint" "$accept" "$lowest" "$volume" \
    "${cv_accept%\%}" "${cv_min%\%}" "$cv_volume"
done <"$out/${subjects[0]}/accept.txt"
