#!/usr/bin/env bash
# Outer leave-one-activity-out cross-validation of CMU limits on the exp-map *training* takes
# only (the test takes stay unseen). For each of the seven training activities A: limits from
# the other six activities' takes (`train maps OPTIONS --subjects <the other six>`; a calibrated
# set chooses its blur and level by its own cross-validation among those six), then `train eval`
# on A's takes. Prints per joint the share of all held-out frames accepted (pooled over the
# seven activities, as the test takes are pooled), the lowest activity's share, and the largest
# volume: for calibrated limits at every coverage kept ([chosen]), for paper maps the map.
#
#   docs/cmu/outer-cv.sh OUT_DIR [train maps options...]
#   e.g. docs/cmu/outer-cv.sh /tmp/outer --limits calibrated --folds subjects
#
# Needs jq and a release `train` (cargo build --release -p train; or TRAIN=path), and the data
# under JOINT_LIMITS_DATA (default ../shared/data), as the tests do.
set -euo pipefail
out=$1
shift
root=$(cd "$(dirname "$0")/../.." && pwd)
train="${TRAIN:-$root/target/release/train}"
data="${JOINT_LIMITS_DATA:-$root/../shared/data}/cmu/expmap/train"
activities=$(cd "$data" && ls -d */ | tr -d / | sort)
mkdir -p "$out"
for a in $activities; do
  others=$(echo "$activities" | grep -vx "$a" | paste -sd,)
  "$train" maps --data "$data" --subjects "$others" "$@" --out "$out/$a" >/dev/null 2>"$out/$a.maps.log"
  "$train" eval --data "$data/$a" --limits "$out/$a" --samples 50000 --json 2>/dev/null >"$out/$a.json"
done
jq -rs '
  def r: . * 100 | round / 100;
  def figures: {pooled: ((map(.inside) | add) / (map(.frames) | add) * 100), lowest: (map(.accept) | min * 100),
                volume: (map(.volume) | max * 100)};
  [.[] | .evaluations[0].joints[]] | group_by(.joint) | .[] |
  if (.[0].curve | length) == 0 then
    "\(.[0].joint): map \(map({inside: (.map_accept * .frames), frames, accept: .map_accept, volume: .map_volume}) | figures | "\(.pooled | r) (lowest \(.lowest | r)) / \(.volume | r)")"
  else
    "\(.[0].joint): " + ([.[] | . as $j | .curve | to_entries[] | {key, coverage: .value.coverage, chosen: .value.chosen,
      inside: (.value.accept * $j.frames), frames: $j.frames, accept: .value.accept, volume: .value.volume}]
      | group_by(.key) | map((.[0] | if .chosen then "[\(.coverage)]" else "\(.coverage)" end) + " " + (figures | "\(.pooled | r) (lowest \(.lowest | r)) / \(.volume | r)"))
      | join("; "))
  end
' "$out"/*.json
