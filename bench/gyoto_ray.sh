#!/usr/bin/env bash
# gyoto_ray.sh — symray's default ray against the peer GYOTO 1.4.4 (Debian
# gyoto-bin, python3-gyoto) on one camera: the cost per ray on one thread and
# the sky error of each, both measured against symray's closed form (`exact`),
# to answer "is symray's default ray >= 10x faster than GYOTO at equal
# accuracy?" (issue 16). Not a test.
#
# The camera: rg = 1 (GYOTO: M = 0.5, lengths in M), a static eye at
# observer.r = R rg (GYOTO: 2R M), theta 90 deg, phi 0, a pinhole looking at
# the hole (GYOTO: AngleKind Rectilinear) of horizontal field FOV deg, N x N
# pixels (GYOTO's screen is square; its pixel (x + 1, N - y) is symray's (x, y),
# the same tangent-plane point), one ray through each pixel's centre; the sky
# sphere at SKY rg (GYOTO: RMax = 2 SKY M).
#
# symray: `ray_maps maps` writes exact's sky point of every pixel (the
# reference), `ray_maps time` traces every pixel with a method in direct mode
# on one thread (its defaults first, then each of METHODS) and gives its CPU
# per ray (median of REPEAT passes) and its sky error against exact.
# GYOTO: runge_kutta_fehlberg78 with AbsTol = RelTol = TOL for each of TOLS;
# bench/gyoto_ray.py integrates each pixel's photon with GYOTO's Python API
# (Photon::hit from Screen::getRayCoord) until it passes RMax, carries it back
# to r = 2 SKY M along the exact orbit (its header says how and why that adds
# no error), and times Photon::hit alone on one thread (median of REPEAT
# passes). With CLI=1 the gyoto command itself renders the same scenery on one
# thread (-T1), minus its one-pixel fixed cost, as a check on that figure.
#
# Installs what it runs if missing (gyoto-bin, python3-gyoto, numpy for
# /usr/bin/python3: Debian packages), builds ray_maps, runs everything into
# OUT (default build/gyoto-ray) and prints the report (markdown) on stdout.
#
# Run: bench/gyoto_ray.sh            (about five minutes of CPU, one core at a time)
# Env: BUILD, OUT, N, R, FOV, SKY, TOLS, METHODS, REPEAT, CLI (1: the gyoto
#      command's check too, 0: not); STRIDE: both codes trace every
#      STRIDE-th pixel each way, the same pixels (1: all; the report says
#      so), e.g. for a larger N.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
OUT=${OUT:-$BUILD/gyoto-ray}
N=${N:-128} R=${R:-20} FOV=${FOV:-30} SKY=${SKY:-1000}
TOLS=${TOLS:-1e-6 1e-8 1e-10 1e-11 1e-12 1e-13 1e-14 1e-15}
METHODS=${METHODS:-yoshida6-grouped exact}
REPEAT=${REPEAT:-3} CLI=${CLI:-1} STRIDE=${STRIDE:-1}
PY=/usr/bin/python3

if ! command -v gyoto > /dev/null || ! "$PY" -c 'import numpy, gyoto.core' 2> /dev/null; then
    echo "gyoto_ray.sh: installing gyoto-bin python3-gyoto python3-numpy python3-pil" >&2
    apt-get update -qq > /dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        gyoto-bin python3-gyoto python3-numpy python3-pil > /dev/null
fi
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$BUILD" --target ray_maps -j2 > /dev/null
mkdir -p "$OUT"
rm -f "$OUT/symray.txt" "$OUT/gyoto.txt" "$OUT/cli.txt"

SCENE=(observer.r="$R" observer.theta=90 observer.phi=0 camera.fov="$FOV" camera.width="$N" camera.height="$N"
       sky.radius="$SKY")
LOAD_BEFORE=$(cut -d' ' -f1-3 /proc/loadavg)
"$BUILD/ray_maps" maps "$OUT/exact-maps.f64" "${SCENE[@]}" 2> "$OUT/ray_maps.log"

# One job at a time: every figure is one thread's CPU time, and the machine may be shared.
echo "gyoto_ray.sh: symray, its default and $METHODS ($REPEAT passes each)" >&2
"$BUILD/ray_maps" time "$REPEAT" --stride "$STRIDE" "${SCENE[@]}" >> "$OUT/symray.txt"
for M in $METHODS; do
    "$BUILD/ray_maps" time "$REPEAT" --stride "$STRIDE" "${SCENE[@]}" integrator.method="$M" >> "$OUT/symray.txt"
done

SEL=(--imin=1:"$N":"$STRIDE" --jmin=1:"$N":"$STRIDE")
CLI_RAYS=$(( ((N + STRIDE - 1) / STRIDE) ** 2 ))
for TOL in $TOLS; do
    echo "gyoto_ray.sh: GYOTO at TOL $TOL ($REPEAT passes)" >&2
    XML=$OUT/gyoto-$TOL.xml
    "$PY" "$ROOT/bench/gyoto_ray.py" scenery "$TOL" "$XML" "$R" "$FOV" "$N" "$SKY"
    "$PY" "$ROOT/bench/gyoto_ray.py" trace "$OUT/exact-maps.f64" "$N" "$XML" "$STRIDE" "$REPEAT" \
        "$OUT/gyoto-errors-$TOL.npy" >> "$OUT/gyoto.txt"
    if [ "$CLI" = 1 ]; then
        C=$(( (N + 1) / 2 ))
        read -r CPU _ < <("$PY" "$ROOT/bench/gyoto_ray.py" run gyoto -q -T1 "${SEL[@]}" "$XML" "!$OUT/cli-$TOL.fits")
        read -r ONE _ < <("$PY" "$ROOT/bench/gyoto_ray.py" run gyoto -q -T1 --imin="$C" --imax="$C" \
            --jmin="$C" --jmax="$C" "$XML" "!$OUT/cli-one.fits")
        awk -v t="$TOL" -v c="$CPU" -v o="$ONE" -v n="$CLI_RAYS" \
            'BEGIN { printf "tol=%g us_per_ray=%.3f\n", t, 1e6 * (c - o) / n }' >> "$OUT/cli.txt"
    fi
done
LOAD_AFTER=$(cut -d' ' -f1-3 /proc/loadavg)

echo "# symray's default ray against GYOTO $(gyoto --version 2>&1 | head -1 | awk '{print $2}'): ${N}x${N}, r = $R rg, theta = 90 deg, fov $FOV deg, sky sphere at $SKY rg"
echo
echo "$(date -u '+%Y-%m-%d %H:%M UTC'); $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; load average $LOAD_BEFORE before, $LOAD_AFTER after (1-minute, 5, 15)."
echo
echo "Every figure is one thread's CPU time per ray (one job at a time; the machine is shared, hence the load average), the median of $REPEAT passes over the same rays; every error is the angle (rad) between a code's sky point and symray's closed form (\`exact\`: $(sed 's/.*(exact: \(.*\))$/\1/' "$OUT/ray_maps.log")), over the pixels both call escaped. GYOTO: runge_kutta_fehlberg78, AbsTol = RelTol = TOL, Photon::hit timed alone (bench/gyoto_ray.py's header); GYOTO CLI: the gyoto command on the same scenery with -T1, minus its one-pixel run. symray: \`ray_maps time\`, sr_trace_ray per pixel as mode direct traces it, \`--set ${SCENE[*]}\`."
echo
CLI_LINES=()
[ "$CLI" = 1 ] && CLI_LINES=("$OUT/cli.txt")
"$PY" "$ROOT/bench/gyoto_ray.py" report "$OUT/gyoto.txt" "$OUT/symray.txt" "${CLI_LINES[@]}"
