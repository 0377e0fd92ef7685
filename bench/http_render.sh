#!/usr/bin/env bash
# http_render.sh — one 1920x1080 GET /v1/render.png end to end over loopback
# (issue 16's targets: uncached with the table cached <= 80 ms median, cold
# <= 120 ms, on 2 cores), timed by curl from request to the last byte:
#   1. uncached, table cached: the default scene with camera.fov changed by
#      1e-6 deg each request (a new PNG every time, the same observer's table),
#   2. cold: observer.r changed by 1e-3 rg each request (a new table every
#      time, built in the request),
# each the median (and min, max) of N requests, one at a time, with the
# daemon's Server-Timing of one more and the daemon's CPU time per request
# (from /proc: on a machine shared with other work, wall time counts their
# work too; CPU / 2 is what 2 idle cores would take if the threads scale). Starts its own daemon on
# 127.0.0.1 port 0 and stops it at the end.
#
# usage: bench/http_render.sh [SERVE_COMMAND...]   (default: build/symray serve)
# env:   N (requests per measurement, default 15), SERVE_ARGS (extra daemon flags)
set -euo pipefail
cd "$(dirname "$0")/.."
SERVE=("$@")
[ ${#SERVE[@]} -gt 0 ] || SERVE=(build/symray serve)
N=${N:-15}
base="/v1/render.png?camera.width=1920&camera.height=1080"

# shellcheck source=scripts/daemon.sh
. scripts/daemon.sh
start_daemon "$(mktemp -d)"
grep "render slots" "$daemon_log" | sed 's/^symray: /daemon: /' || true

# prints "median min max" in ms of curl's total time for each path on stdin
measure() {
  local times=() path
  while read -r path; do
    times+=("$(curl -sf -o /dev/null -w '%{time_total}' "$url$path")")
  done
  printf '%s\n' "${times[@]}" | sort -g | awk '{t[NR] = $1 * 1e3} END {
    m = NR % 2 ? t[(NR + 1) / 2] : (t[NR / 2] + t[NR / 2 + 1]) / 2
    printf "%.1f %.1f %.1f\n", m, t[1], t[NR]}'
}
timing() { curl -sfI "$url$1" | tr -d '\r' | awk -F': ' 'tolower($1)=="server-timing"{print $2}'; }
# the daemon's user + system CPU time so far, in ms
cpu_ms() { awk -v hz="$(getconf CLK_TCK)" '{print ($14 + $15) * 1000 / hz}' "/proc/$pid/stat"; }

curl -sf -o /dev/null "$url$base" # builds and caches the default observer's table
bytes=$(curl -sf "$url$base" | wc -c)
echo "scene: GET $base ($bytes bytes)"
echo "host:  $(nproc) CPUs, $(uname -sr), $(cut -d' ' -f1-3 /proc/loadavg | sed 's/^/load average /')"
echo

c0=$(cpu_ms)
read -r med lo hi < <(for k in $(seq "$N"); do printf '%s&camera.fov=%.7f\n' "$base" "$(awk -v k="$k" 'BEGIN{printf "%.7f", 60 + k * 1e-6}')"; done | measure)
cpu=$(awk -v a="$c0" -v b="$(cpu_ms)" -v n="$N" 'BEGIN{printf "%.0f", (b - a) / n}')
printf '| uncached, table cached | %s ms | %s - %s ms | daemon CPU %s ms a request | target <= 80 ms: %s |\n' "$med" "$lo" "$hi" \
  "$cpu" "$(awk -v m="$med" 'BEGIN{print m <= 80 ? "met" : "missed"}')"
echo "  Server-Timing: $(timing "$base&camera.fov=59.5")"
c0=$(cpu_ms)
read -r med lo hi < <(for k in $(seq "$N"); do printf '%s&observer.r=%.4f\n' "$base" "$(awk -v k="$k" 'BEGIN{printf "%.4f", 20 + k * 1e-3}')"; done | measure)
cpu=$(awk -v a="$c0" -v b="$(cpu_ms)" -v n="$N" 'BEGIN{printf "%.0f", (b - a) / n}')
printf '| cold (new observer)    | %s ms | %s - %s ms | daemon CPU %s ms a request | target <= 120 ms: %s |\n' "$med" "$lo" "$hi" \
  "$cpu" "$(awk -v m="$med" 'BEGIN{print m <= 120 ? "met" : "missed"}')"
echo "  Server-Timing: $(timing "$base&observer.r=21.5")"
