#!/usr/bin/env bash
# wrk_render.sh — bounded loopback load on the render service with Debian's
# wrk: a 512x512 render of the default scene (mode table where the engine has
# it, with the observer's deflection table cached), measured as
#   1. uncached (a new scene every request) at concurrency 1 and 4: median, p99
#   2. cached 200s (the same URL, from the PNG cache): requests/s
#   3. 304s (If-None-Match with its ETag): requests/s
# Starts its own daemon on 127.0.0.1 port 0 and stops it (SIGTERM) at the end.
#
# usage: bench/wrk_render.sh [SERVE_COMMAND...]   (default: build/symray serve)
# env:   DURATION (per run, default 10s), SIZE (default 512), CONNS (cached and
#        304 runs, default 16), SERVE_ARGS (extra daemon flags, e.g. "--slots 2")
set -euo pipefail
cd "$(dirname "$0")/.."
command -v wrk >/dev/null || { echo "wrk_render: wrk is missing (apt-get install wrk)" >&2; exit 1; }
SERVE=("$@")
[ ${#SERVE[@]} -gt 0 ] || SERVE=(build/symray serve)
DURATION=${DURATION:-10s}
SIZE=${SIZE:-512}
CONNS=${CONNS:-16}
LUA=bench/wrk_render.lua

# shellcheck source=scripts/daemon.sh
. scripts/daemon.sh
start_daemon "$(mktemp -d)" --connections-per-ip 0 # wrk is one IP standing in for many clients
grep "render slots" "$daemon_log" | sed 's/^symray: /daemon: /'

path="/v1/render.png?camera.width=$SIZE&camera.height=$SIZE"
curl -sf -o /dev/null "$url$path"  # builds and caches the observer's table
etag=$(curl -sfI "$url$path" | tr -d '\r' | awk -F': ' 'tolower($1)=="etag"{print $2}')
mode=$(curl -sfI "$url$path" | tr -d '\r' | awk -F': ' 'tolower($1)=="x-symray-mode"{print $2}')
echo "scene: GET $path (mode ${mode:-direct}; ETag $etag)"
echo "host:  $(nproc) CPUs, $(uname -sr); wrk $(wrk -v 2>&1 | head -1 | awk '{print $2}')"
echo

run() { # label, wrk args... ; prints the RESULT line as a table row
  local label=$1; shift
  echo "\$ wrk $*" | sed "s|$url||g"
  local out
  out=$(wrk "$@" | grep '^RESULT')
  read -r _ p50 p99 n rps n200 n304 nother nerr <<<"$out"
  printf '  %-22s median %8s ms   p99 %8s ms   %8s req/s   (%s requests: %s x 200, %s x 304, %s other, %s socket errors)\n' \
    "$label" "$p50" "$p99" "$rps" "$n" "$n200" "$n304" "$nother" "$nerr"
}

run "uncached, c=1" -t1 -c1 -d"$DURATION" --latency -s "$LUA" "$url" -- "$path" vary
run "uncached, c=4" -t2 -c4 -d"$DURATION" --latency -s "$LUA" "$url" -- "$path" vary
run "cached 200, c=$CONNS" -t2 -c"$CONNS" -d"$DURATION" --latency -s "$LUA" "$url" -- "$path"
run "304, c=$CONNS" -t2 -c"$CONNS" -d"$DURATION" --latency -s "$LUA" -H "If-None-Match: $etag" "$url" -- "$path"
echo
curl -sf "$url/metrics" | grep -E '^symray_(render_duration_seconds_(sum|count)|cache_(hits|misses)_total|not_modified_total|table_cache_(hits|builds)_total|rejections_total\{reason="(busy|client_limit)"\})' | sed 's/^/  /'
