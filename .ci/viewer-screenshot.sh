#!/usr/bin/env bash
# Runs the release viewer in a virtual X display (Xvfb, software OpenGL), with LeftArm set past
# its limit, and checks what a person would see:
#   1. the window appears and its screenshot is not blank (many distinct colours);
#   2. the invalid joint is painted red (pixels of the viewer's exact invalid colour);
#   3. a mouse drag on the figure (xdotool) orbits the view (the next screenshot differs);
#   4. the viewer is still running afterwards;
# then measures start-up and frame times with `viewer --measure`.
#
# Installs nothing. Needs: xvfb, libgl1-mesa-dri, imagemagick, xdotool.
# Usage: .ci/viewer-screenshot.sh [OUT_DIR] [VIEWER ARGS...]
#   OUT_DIR defaults to target/viewer-screenshot; VIEWER ARGS (e.g. --limits DIR) go to every
#   viewer run. Exits non-zero on any failed check.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=$root/target/release/viewer
# The viewer's colour of an invalid joint (viewer::judge::INVALID).
red="rgb(230,40,40)"

inner() {
    local out=$1
    shift
    local pose=(--select LeftArm --pose LeftArm=0,-120,0)
    local t0
    t0=$(date +%s%N)
    "$bin" "${pose[@]}" "$@" 2>"$out/viewer.log" &
    local pid=$!
    local wid
    if ! wid=$(timeout 30 xdotool search --sync --onlyvisible --name "joint-limits viewer" | head -n1) || [ -z "$wid" ]; then
        echo "viewer-screenshot: FAIL: no viewer window within 30 s" >&2
        cat "$out/viewer.log" >&2
        kill "$pid" 2>/dev/null || true
        return 1
    fi
    echo "viewer-screenshot: window mapped $((($(date +%s%N) - t0) / 1000000)) ms after launch"
    sleep 2
    import -window root "$out/screenshot.png"

    local colours reds
    colours=$(convert "$out/screenshot.png" -format %k info:)
    reds=$(convert "$out/screenshot.png" -alpha off -fill black +opaque "$red" -fill white -opaque "$red" \
        -format "%[fx:round(mean*w*h)]" info:)
    echo "viewer-screenshot: $colours distinct colours, $reds pixels of the invalid colour"
    local failed=0
    if [ "$colours" -lt 64 ]; then
        echo "viewer-screenshot: FAIL: the screenshot is blank or nearly ($colours colours)" >&2
        failed=1
    fi
    if [ "$reds" -lt 50 ]; then
        echo "viewer-screenshot: FAIL: no red joint for LeftArm=0,-120,0 ($reds red pixels); are the limits loaded?" >&2
        failed=1
    fi

    # Orbit: drag across the middle of the figure (between the 250-point joint panel and the
    # 236-point joint-space panel).
    eval "$(xdotool getwindowgeometry --shell "$wid")"
    local cx=$((X + 250 + (WIDTH - 250 - 236) / 2)) cy=$((Y + HEIGHT / 2 - 60))
    xdotool mousemove "$cx" "$cy" mousedown 1
    for step in $(seq 1 20); do
        xdotool mousemove "$((cx + 10 * step))" "$cy"
        sleep 0.02
    done
    xdotool mouseup 1
    sleep 1
    import -window root "$out/screenshot-orbited.png"
    local moved
    moved=$(compare -metric AE "$out/screenshot.png" "$out/screenshot-orbited.png" null: 2>&1 || true)
    echo "viewer-screenshot: $moved pixels changed by the orbit drag"
    # compare prints large counts in scientific notation: compare as numbers with awk.
    if ! awk -v m="${moved%% *}" 'BEGIN { exit !(m + 0 > 500) }'; then
        echo "viewer-screenshot: FAIL: dragging the figure did not orbit the view" >&2
        failed=1
    fi
    if ! kill -0 "$pid" 2>/dev/null; then
        echo "viewer-screenshot: FAIL: the viewer exited" >&2
        cat "$out/viewer.log" >&2
        return 1
    fi
    kill "$pid"
    wait "$pid" 2>/dev/null || true

    "$bin" "${pose[@]}" --measure 5 "$@" 2>"$out/measure.txt"
    grep "measure" "$out/measure.txt"
    return "$failed"
}

if [ "${1:-}" = "--inner" ]; then
    shift
    inner "$@"
    exit
fi

out=${1:-$root/target/viewer-screenshot}
shift || true
mkdir -p "$out"
out=$(cd "$out" && pwd)
cargo build --release -p viewer --manifest-path "$root/Cargo.toml"
xvfb-run -a -s "-screen 0 1280x800x24" bash "${BASH_SOURCE[0]}" --inner "$out" "$@"
echo "viewer-screenshot: OK: $out/screenshot.png"
