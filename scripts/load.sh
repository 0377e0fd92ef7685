#!/usr/bin/env bash
# load.sh — a bounded wrk run on loopback against a daemon of its own:
#   cached renders (one URL, served from the PNG cache), uncached renders
#   (camera.fov changes every request), and POST /v1/trace; then the uncached
#   and trace runs once more, to see whether memory keeps growing; last, an
#   overload run (4x the connections: past --renders-per-client and the queue),
#   where 429 and 503 + Retry-After are the intended answers. Last, the
#   slowloris run (tests/load/slowloris.mjs, its own daemon with default
#   flags): one IP holds trickling connections while another is served; and
#   the attack run (tests/load/attack.mjs: slow connections, the largest
#   jobs and a trace flood from one IP; a second IP's render and /healthz
#   timed, the peak RSS against the daemon's memory bound).
# Counts every status; fails (exit 1) on a 5xx other than the intended 503
# (busy, with Retry-After), a 429 or 503 outside the overload run, another 4xx, any socket error (connect,
# read, write, timeout), RSS growth past the bounds, or a peak RSS (VmHWM) not under the memory bound
# the daemon prints at start. Prints a markdown table.
#
# usage: scripts/load.sh [SERVE_COMMAND...]      (default: build/symray serve)
# env:   DURATION (per run, default 15s), CONNS (default 16 cached, 8 others),
#        SERVE_ARGS (extra daemon flags), RSS_BOUND_MB (default 96: start -> end,
#        with an 8 MB PNG cache), RSS_REPEAT_MB (default 16: growth over the repeated runs,
#        the second round against the first; the overload run's 4x connections, each a thread
#        with its own malloc arena, count only against RSS_BOUND_MB: the same workload twice
#        is what shows a leak, and the overload added 6-10 MB of arenas to the old measure, which
#        the old daemon failed on this machine too, +19.6 MB, on 2026-12-25)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v wrk >/dev/null || { echo "load: wrk is missing (apt-get install -y wrk)" >&2; exit 1; }
SERVE=("$@")
[ ${#SERVE[@]} -gt 0 ] || SERVE=(build/symray serve)
DURATION=${DURATION:-15s}
CONNS=${CONNS:-16}
CONNS_RENDER=${CONNS_RENDER:-8}
RSS_BOUND_MB=${RSS_BOUND_MB:-96}
RSS_REPEAT_MB=${RSS_REPEAT_MB:-16}

work=$(mktemp -d)
lua="$work/load.lua"
cat >"$lua" <<'LUA'
-- args: PATH [vary|trace]. Counts statuses per thread; done() prints one RESULT line.
local threads = {}
function setup(thread) thread:set("tid", #threads); table.insert(threads, thread) end
function init(args)
  path, kind = args[1], args[2]
  counter = 0
  n2xx, n304, n429, n503, n4xx, n5xx = 0, 0, 0, 0, 0, 0
end
function request()
  if kind == "vary" then
    counter = counter + 1
    return wrk.format("GET", string.format("%s&camera.fov=%.7f", path, 40 + tid + counter * 1e-6))
  elseif kind == "trace" then
    counter = counter + 1
    return wrk.format("POST", path, { ["Content-Type"] = "application/json" },
      string.format('{"camera":{"width":64,"height":36},"pixel":[%d,%d]}', counter % 64, (tid * 7 + counter) % 36))
  end
  return wrk.format("GET", path)
end
function response(status)
  if status == 304 then n304 = n304 + 1
  elseif status < 300 then n2xx = n2xx + 1
  elseif status == 429 then n429 = n429 + 1
  elseif status == 503 then n503 = n503 + 1
  elseif status < 500 then n4xx = n4xx + 1
  else n5xx = n5xx + 1 end
end
function done(summary, latency, requests)
  local t = { 0, 0, 0, 0, 0, 0 }
  for _, th in ipairs(threads) do
    for i, k in ipairs({ "n2xx", "n304", "n429", "n503", "n4xx", "n5xx" }) do t[i] = t[i] + th:get(k) end
  end
  local e = summary.errors
  io.write(string.format("RESULT %d %.1f %.2f %.2f %.2f %d %d %d %d %d %d %d %d %d %d\n", summary.requests,
    summary.requests / (summary.duration / 1e6), latency:percentile(50) / 1000, latency:percentile(99) / 1000,
    latency.max / 1000, t[1], t[2], t[3], t[4], t[5], t[6], e.connect, e.read, e.write, e.timeout))
end
LUA

# shellcheck source=scripts/daemon.sh
. scripts/daemon.sh
# wrk is one IP standing in for many clients: lift the per-IP connection cap
start_daemon "$work" --cache-bytes 8388608 --renders-per-client 16 --connections-per-ip 0

rss() { awk '/^VmRSS:/ {printf "%.1f", $2 / 1024}' "/proc/$pid/status"; }
render="/v1/render.png?camera.width=128&camera.height=72"
curl -sf -o /dev/null "$url$render" # builds the observer's deflection table, fills the cache entry
curl -sf -o /dev/null -H 'Content-Type: application/json' -d '{"camera":{"width":64,"height":36},"pixel":[1,1]}' "$url/v1/trace"
rss_start=$(rss)

fail=0
rows=()
run() { # label conns path [vary|trace] [overload]
  local label=$1 conns=$2 p=$3 kind=${4:-} overload=${5:-}
  local out
  out=$(wrk -t2 -c"$conns" -d"$DURATION" --timeout 10s --latency -s "$lua" "$url" -- "$p" $kind | grep '^RESULT') ||
    { echo "load: wrk failed for $label" >&2; fail=1; return; }
  read -r _ n rps p50 p99 max n2xx n304 n429 n503 n4xx n5xx ec er ew et <<<"$out"
  local errs=$((ec + er + ew + et)) r
  r=$(rss)
  rows+=("| $label | $conns | $n | $rps | $p50 | $p99 | $max | $n2xx | $n503 | $n429 | $((n4xx)) | $n5xx | $ec/$er/$ew/$et | $r |")
  if [ -z "$overload" ] && [ $((n429 + n503)) -ne 0 ]; then
    echo "load: $label: $n429 x 429 and $n503 x 503 within the limits" >&2
    fail=1
  fi
  if [ "$n5xx" -ne 0 ] || [ "$n4xx" -ne 0 ] || [ "$errs" -ne 0 ] || [ "$n2xx" -eq 0 ]; then
    echo "load: $label: $n5xx unexpected 5xx, $n4xx unexpected 4xx, $errs socket errors, $n2xx 2xx" >&2
    fail=1
  fi
}

run "cached render (one URL)" "$CONNS" "$render"
run "uncached render (fov varies)" "$CONNS_RENDER" "$render" vary
run "POST /v1/trace" "$CONNS_RENDER" /v1/trace trace
rss_round1=$(rss)
run "uncached render, again" "$CONNS_RENDER" "$render" vary
run "POST /v1/trace, again" "$CONNS_RENDER" /v1/trace trace
rss_round2=$(rss)
run "overload: uncached, 4x the connections" $((CONNS_RENDER * 4)) "$render" vary overload
rss_end=$(rss)
health_ms=$(curl -sf -o /dev/null -w '%{time_total}' "$url/healthz" | awk '{printf "%.1f", $1 * 1000}')

echo "daemon: $(grep -o '[0-9]* render slots.*' "$daemon_log" | head -1); --cache-bytes 8388608 --renders-per-client 16 --connections-per-ip 0 ${SERVE_ARGS:-}"
echo "host: $(nproc) CPUs, $(uname -sr); wrk $(wrk -v 2>&1 | head -1 | awk '{print $2}'); $DURATION per run, -t2, --timeout 10s"
echo
echo "| run | conns | requests | req/s | p50 ms | p99 ms | max ms | 2xx | 503 | 429 | other 4xx | 5xx (not 503) | socket errors c/r/w/t | RSS after, MB |"
echo "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |"
printf '%s\n' "${rows[@]}"
echo
grow=$(awk -v a="$rss_start" -v b="$rss_end" 'BEGIN {printf "%.1f", b - a}')
repeat=$(awk -v a="$rss_round1" -v b="$rss_round2" 'BEGIN {printf "%.1f", b - a}')
echo "RSS: $rss_start MB after warm-up, $rss_round1 MB after the first round, $rss_round2 MB after the" \
  "second, $rss_end MB at the end (+$grow MB in all, bound $RSS_BOUND_MB; +$repeat MB over the repeated runs," \
  "bound $RSS_REPEAT_MB); /healthz after: $health_ms ms"
awk -v g="$grow" -v b="$RSS_BOUND_MB" 'BEGIN {exit !(g < b)}' || { echo "load: RSS grew $grow MB (bound $RSS_BOUND_MB)" >&2; fail=1; }
awk -v g="$repeat" -v b="$RSS_REPEAT_MB" 'BEGIN {exit !(g < b)}' || { echo "load: RSS grew $repeat MB over the repeated runs (bound $RSS_REPEAT_MB)" >&2; fail=1; }
# the peak against the bound the daemon prints (src/server/memory.c: its settings' sum)
hwm=$(awk '/^VmHWM:/ {printf "%.1f", $2 / 1024}' "/proc/$pid/status")
bound=$(sed -n 's/.*memory bound \([0-9]*\) MiB.*/\1/p' "$daemon_log" | head -n 1)
echo "peak RSS (VmHWM) $hwm MiB; the daemon's memory bound ${bound:-?} MiB"
awk -v h="$hwm" -v b="${bound:-0}" 'BEGIN {exit !(h < b)}' || { echo "load: peak RSS $hwm MiB is not under the bound ${bound:-?} MiB" >&2; fail=1; }
kill -TERM $pid
wait $pid || { echo "load: the daemon exited $? on SIGTERM" >&2; fail=1; }
if command -v node >/dev/null; then
  echo
  SYMRAY_SERVE_CMD="${SERVE[*]}" node tests/load/slowloris.mjs || fail=1
  echo
  SYMRAY_SERVE_CMD="${SERVE[*]}" node tests/load/attack.mjs || fail=1
else
  echo "load: node is missing: the slowloris run is skipped" >&2
fi
trap 'rm -rf "$work"' EXIT
[ "$fail" -eq 0 ] && echo "load: pass" || echo "load: FAIL"
exit "$fail"
