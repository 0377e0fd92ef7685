#!/usr/bin/env bash
# nginx_test.sh SYMRAY — deploy/nginx.conf with Debian's nginx in front of two
# `symray serve --trusted-proxy 127.0.0.1/32` replicas on loopback: renders
# the four tiles (crop) of one image through nginx (200, PNG, the tile's
# size), sees the repeats served from nginx's cache (X-Cache-Status: HIT, and
# no replica rendered them), sees both replicas used (least_conn), sees that
# one client cannot starve another through nginx (127.0.0.2 trickling heads
# and flooding renders: its heads closed at client_header_timeout however
# they trickle, its excess requests 429; 127.0.0.1 served meanwhile; the
# replicas name each client from X-Forwarded-For), and a tile still
# rendered after one replica is killed (proxy_next_upstream). Runs as any user: a temporary nginx
# prefix and a config generated from the template (ports and every path
# substituted; none left under /var or /run). Stitching tiles into the whole
# image is checked byte for byte by tests/unit/test_crop.c.
# Installs nginx with apt-get if missing; if it cannot, prints SKIP (ctest:
# skipped) and exits 0.
set -euo pipefail
SYMRAY=${1:?usage: nginx_test.sh /path/to/symray}
HERE=$(cd "$(dirname "$0")" && pwd)
TEMPLATE="$HERE/../../deploy/nginx.conf"

find_nginx() { command -v nginx 2>/dev/null || { [ -x /usr/sbin/nginx ] && echo /usr/sbin/nginx; } || true; }
NGINX=$(find_nginx)
if [ -z "$NGINX" ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo -n"
  { $SUDO apt-get install -y -qq --no-install-recommends nginx >/dev/null 2>&1 ||
    { $SUDO apt-get update -qq >/dev/null 2>&1 &&
      DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends nginx >/dev/null 2>&1; }; } || true
  NGINX=$(find_nginx)
fi
if [ -z "$NGINX" ]; then
  echo "SKIP: nginx is not installed and apt-get could not install it (scripts/test-deps.sh installs it)"
  exit 0
fi
command -v curl >/dev/null || { echo "SKIP: curl not found"; exit 0; }

TMP=$(mktemp -d "${TMPDIR:-/tmp}/symray-nginx-XXXXXX")
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null || true; done
  rm -rf "$TMP"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; for f in "$TMP"/*.err "$TMP"/log/error.log; do [ -f "$f" ] && { echo "--- $f" >&2; tail -20 "$f" >&2; }; done; exit 1; }

# A replica on a free port (--port 0); its port comes from its listening line.
start_replica() { # name
  mkdir -p "$TMP/$1"
  "$SYMRAY" serve --bind 127.0.0.1 --port 0 --data-dir "$TMP/$1" --web-dir "" --trusted-proxy 127.0.0.1/32 --metrics-public 1 \
    >"$TMP/$1.out" 2>"$TMP/$1.err" &
  PIDS+=($!)
  eval "PID_$1=$!"
}
replica_port() { # name
  local port
  for _ in $(seq 100); do
    port=$(sed -n 's|^symray: listening on http://127\.0\.0\.1:\([0-9]*\)/$|\1|p' "$TMP/$1.err")
    [ -n "$port" ] && { echo "$port"; return 0; }
    sleep 0.1
  done
  return 1
}
start_replica r1
start_replica r2
P1=$(replica_port r1) || fail "replica 1 did not start"
P2=$(replica_port r2) || fail "replica 2 did not start"

port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
LISTEN=""
for _ in $(seq 50); do
  p=$((20000 + RANDOM % 30000))
  port_free "$p" && { LISTEN=$p; break; }
done
[ -n "$LISTEN" ] || fail "no free port for nginx"

mkdir -p "$TMP/log" "$TMP/lib" "$TMP/cache"
sed -e "s|127\.0\.0\.1:8081|127.0.0.1:$P1|" -e "s|127\.0\.0\.1:8082|127.0.0.1:$P2|" \
    -e "s|listen 8080;|listen 127.0.0.1:$LISTEN;|" \
    -e "s|/run/nginx\.pid|$TMP/nginx.pid|" -e "s|/var/log/nginx|$TMP/log|g" \
    -e "s|/var/lib/nginx|$TMP/lib|g" -e "s|/var/cache/nginx/symray|$TMP/cache|" \
    -e "s|^worker_processes auto;|worker_processes 1;|" \
    -e "s|client_header_timeout 10s;|client_header_timeout 2s;|" \
    "$TEMPLATE" >"$TMP/nginx.conf"
# as root, nginx's workers would run as nobody, who cannot enter the 0700 temp dir
[ "$(id -u)" -ne 0 ] || sed -i '1i user root;' "$TMP/nginx.conf"
grep -q "127.0.0.1:$P1" "$TMP/nginx.conf" && grep -q "127.0.0.1:$P2" "$TMP/nginx.conf" &&
  grep -q "listen 127.0.0.1:$LISTEN;" "$TMP/nginx.conf" || fail "the template's ports were not substituted"
# every path the config names is under the temporary prefix
if grep -v '^[[:space:]]*#' "$TMP/nginx.conf" | grep -E '(^|[[:space:]])/(var|run|etc|usr)/' >&2; then
  fail "the generated config still names a root path"
fi
"$NGINX" -t -p "$TMP/" -c "$TMP/nginx.conf" -e "$TMP/log/startup.log" >"$TMP/nginx-t.err" 2>&1 ||
  { cat "$TMP/nginx-t.err" >&2; fail "nginx -t rejected the generated config"; }
"$NGINX" -p "$TMP/" -c "$TMP/nginx.conf" -e "$TMP/log/startup.log" -g "daemon off;" >"$TMP/nginx.out" 2>"$TMP/nginx.err" &
PIDS+=($!)
BASE="http://127.0.0.1:$LISTEN"
for _ in $(seq 100); do curl -s -o /dev/null "$BASE/healthz" && break; sleep 0.1; done
curl -sf -o /dev/null "$BASE/healthz" || fail "nginx does not answer /healthz"

# PNG width and height from the IHDR chunk (bytes 16..23, big-endian).
png_size() { od -An -tu1 -j16 -N8 "$1" | awk '{printf "%dx%d\n", $1*16777216+$2*65536+$3*256+$4, $5*16777216+$6*65536+$7*256+$8}'; }
png_magic() { [ "$(od -An -tx1 -N8 "$1" | tr -d ' \n')" = "89504e470d0a1a0a" ]; }

W=128 H=96 TW=64 TH=48
IMAGE="camera.width=$W&camera.height=$H&integrator.method=exact&sky.kind=grid"
fetch_tile() { # tx ty out -> prints status and X-Cache-Status
  local q="$IMAGE&crop.height=$TH&crop.width=$TW&crop.x=$(($1 * TW))&crop.y=$(($2 * TH))"
  curl -s -o "$3" -D "$3.headers" -w '%{http_code}' "$BASE/v1/render.png?$q"
  printf ' %s\n' "$(tr -d '\r' <"$3.headers" | sed -n 's/^[Xx]-[Cc]ache-[Ss]tatus: //p')"
}
for pass in 1 2; do
  for ty in 0 1; do
    for tx in 0 1; do
      out="$TMP/tile-$tx-$ty-$pass.png"
      read -r code cache < <(fetch_tile "$tx" "$ty" "$out")
      [ "$code" = 200 ] || fail "tile $tx,$ty pass $pass: HTTP $code: $(head -c 300 "$out")"
      grep -qi '^content-type: image/png' "$out.headers" || fail "tile $tx,$ty: not image/png"
      png_magic "$out" || fail "tile $tx,$ty: not a PNG"
      [ "$(png_size "$out")" = "${TW}x${TH}" ] || fail "tile $tx,$ty is $(png_size "$out"), want ${TW}x${TH}"
      if [ "$pass" = 1 ]; then
        [ "$cache" = MISS ] || fail "tile $tx,$ty first request: X-Cache-Status '$cache', want MISS"
      else
        [ "$cache" = HIT ] || fail "tile $tx,$ty repeat: X-Cache-Status '$cache', want HIT"
        cmp -s "$out" "$TMP/tile-$tx-$ty-1.png" || fail "tile $tx,$ty: the cached bytes differ"
      fi
    done
  done
done
cmp -s "$TMP/tile-0-0-1.png" "$TMP/tile-1-0-1.png" && fail "two different tiles gave the same bytes"

# Four renders in all (the repeats never reached a replica), on both replicas.
misses() { curl -sf "http://127.0.0.1:$1/metrics" | awk '$1 == "symray_cache_misses_total" {print $2}'; }
M1=$(misses "$P1") M2=$(misses "$P2")
[ -n "$M1" ] && [ -n "$M2" ] || fail "no symray_cache_misses_total from the replicas"
[ $((M1 + M2)) -eq 4 ] || fail "the replicas rendered $M1 + $M2 tiles, want 4 (repeats from nginx's cache)"
[ "$M1" -ge 1 ] && [ "$M2" -ge 1 ] || fail "least_conn used one replica only ($M1, $M2)"

# One client cannot starve another: 127.0.0.2 holds 40 connections trickling
# a header line every 0.7 s (the test's client_header_timeout is 2 s) and
# sends 80 uncached renders at once; 127.0.0.1 asks /healthz and a render
# meanwhile. (nginx's header timer is not restarted by each byte: the
# trickling heads are closed at about 2 s.)
command -v python3 >/dev/null || fail "python3 is needed for the starvation check"
STARVE=$(python3 - "$LISTEN" <<'PY'
import socket, sys, threading, time, urllib.request
port = int(sys.argv[1])
def conn(src):
    s = socket.socket(); s.bind((src, 0)); s.connect(("127.0.0.1", port)); return s
# the trickling heads
held, closed_at, t0 = [], {}, time.time()
for _ in range(40):
    s = conn("127.0.0.2"); s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n"); s.settimeout(0.05); held.append(s)
def trickle():
    while len(closed_at) < len(held) and time.time() - t0 < 8:
        for i, s in enumerate(held):
            if i in closed_at: continue
            try:
                if s.recv(4096) == b"": closed_at[i] = time.time() - t0; continue
            except socket.timeout: pass
            except OSError: closed_at[i] = time.time() - t0; continue
            try: s.sendall(b"X-a: b\r\n")
            except OSError: closed_at[i] = time.time() - t0
        time.sleep(0.7)
tr = threading.Thread(target=trickle); tr.start()
# the flood of uncached renders from the same client
flood = {}
def render(k):
    s = conn("127.0.0.2")
    s.sendall(b"GET /v1/render.png?camera.width=32&camera.height=18&integrator.method=exact&camera.fov=%d HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n" % (20 + k))
    s.settimeout(20); data = b""
    try:
        while (d := s.recv(65536)): data += d
    except OSError: pass
    code = data[9:12].decode() or "none"; flood[code] = flood.get(code, 0) + 1
threads = [threading.Thread(target=render, args=(k,)) for k in range(80)]
for t in threads: t.start()
# the other client, meanwhile
probe, worst = {}, 0.0
for k in range(6):
    for path in ("/healthz", "/v1/render.png?camera.width=32&camera.height=18&integrator.method=exact&camera.fov=%d" % (120 + k)):
        t = time.time()
        try: code = str(urllib.request.urlopen("http://127.0.0.1:%d%s" % (port, path), timeout=10).status)
        except urllib.error.HTTPError as e: code = str(e.code)
        except Exception: code = "none"
        worst = max(worst, time.time() - t); probe[code] = probe.get(code, 0) + 1
    time.sleep(0.3)
for t in threads: t.join()
tr.join()
times = sorted(closed_at.values())
print("probe=%s worst=%.3f flood=%s closed=%d first=%.1f last=%.1f" % (
    ",".join("%s:%d" % kv for kv in sorted(probe.items())), worst,
    ",".join("%s:%d" % kv for kv in sorted(flood.items())), len(times), times[0] if times else -1, times[-1] if times else -1))
PY
) || fail "the starvation check did not run"
echo "starvation: $STARVE"
case "$STARVE" in *"probe=200:12 "*) ;; *) fail "127.0.0.1 was not served while 127.0.0.2 pushed: $STARVE" ;; esac
worst=$(sed -n 's/.* worst=\([0-9.]*\) .*/\1/p' <<<"$STARVE")
awk -v w="$worst" 'BEGIN {exit !(w < 2.0)}' || fail "a probe from 127.0.0.1 took $worst s"
case "$STARVE" in *"flood="*"429:"*) ;; *) fail "nothing of 127.0.0.2's flood was refused (limit_req, limit_conn): $STARVE" ;; esac
closed=$(sed -n 's/.* closed=\([0-9]*\) .*/\1/p' <<<"$STARVE")
last=$(sed -n 's/.* last=\([0-9.-]*\)$/\1/p' <<<"$STARVE")
[ "$closed" = 40 ] && awk -v l="$last" 'BEGIN {exit !(l > 1.5 && l < 4.5)}' ||
  fail "the trickling heads were not all closed near client_header_timeout (2 s): $STARVE"
grep -qE '^symray: 127\.0\.0\.2 GET /v1/render\.png' "$TMP/r1.err" "$TMP/r2.err" ||
  fail "no replica logged 127.0.0.2 (from X-Forwarded-For) as the client"

# One replica gone: a new tile (a cache miss) is rendered by the other.
kill "$PID_r1"; wait "$PID_r1" 2>/dev/null || true
for k in 1 2 3; do
  out="$TMP/after-kill-$k.png"
  code=$(curl -s -o "$out" -w '%{http_code}' "$BASE/v1/render.png?$IMAGE&crop.width=16&crop.height=16&crop.x=$k")
  [ "$code" = 200 ] && [ "$(png_size "$out")" = 16x16 ] || fail "with replica 1 down: HTTP $code"
done

echo "nginx: 4 tiles of ${W}x${H} through $("$NGINX" -v 2>&1 | sed 's/^nginx version: //'): 200 PNG ${TW}x${TH}," \
     "repeats HIT, replicas rendered $M1 + $M2, one client did not starve another, failover ok"
