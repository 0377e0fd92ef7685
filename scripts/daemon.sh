# daemon.sh — sourced by the load scripts (scripts/load.sh, bench/wrk_render.sh):
# one way to run a daemon of their own on loopback.
#
# start_daemon DIR [FLAG...]: starts "${SERVE[@]}" on 127.0.0.1, a free port,
# --data-dir DIR, no access log, /metrics open (the scripts read it), then
# FLAGs and $SERVE_ARGS; its stderr goes
# to $daemon_log (DIR/daemon.log). Sets pid and url (no trailing slash), and
# stops it (SIGTERM) and removes DIR when the script exits. Exits 1, showing
# the daemon's log, if it does not say where it listens within 10 s.
start_daemon() {
    local dir=$1
    shift
    daemon_log="$dir/daemon.log"
    # shellcheck disable=SC2086
    "${SERVE[@]}" --bind 127.0.0.1 --port 0 --data-dir "$dir" --access-log 0 --metrics-public 1 "$@" ${SERVE_ARGS:-} 2>"$daemon_log" &
    pid=$!
    # shellcheck disable=SC2064 # expand pid and dir now
    trap "kill -TERM $pid 2>/dev/null || true; wait $pid 2>/dev/null || true; rm -rf '$dir'" EXIT
    for _ in $(seq 100); do grep -q "listening on" "$daemon_log" && break; sleep 0.1; done
    url=$(grep -o 'http://[^ ]*/' "$daemon_log" | head -1)
    url=${url%/}
    [ -n "$url" ] || { cat "$daemon_log" >&2; exit 1; }
}
