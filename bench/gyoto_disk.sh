#!/usr/bin/env bash
# gyoto_disk.sh — the thin disk against the peer GYOTO 1.4.4 (Debian
# gyoto-bin) on the same camera: masks, g and the bolometric intensity
# per pixel, and the cost per pixel (docs/disk-gyoto.md). Not a test.
#
# The camera: a static eye at observer.r = R rg (GYOTO: 2R M; rg = 2M), theta
# = THETA deg, phi = 0, a pinhole (GYOTO: AngleKind Rectilinear) of
# horizontal field FOV deg, W x H pixels. GYOTO's screen is square: it is
# W x W with only the middle H rows computed (--jmin/--jmax), which are
# symray's H rows (its pixel centres at the same tan-plane points). The disk:
# Page-Thorne from 3 to 15 rg (6 to 30 M), opaque, Schwarzschild (KerrBL spin 0).
# GYOTO integrates with runge_kutta_fehlberg78 at AbsTol = RelTol = TOL, and
# again at TIGHT to show which differences are its own. Its RMax is 32 M, just
# past the rim: a photon flying out beyond RMax is done (without it GYOTO
# follows every escaping photon back to MinimumTime with steps of at most
# 1 M, about 20 times the cost; its own examples warn to set RMax).
#
# Installs what it runs if missing (gyoto-bin, numpy and PIL for
# /usr/bin/python3: Debian packages), builds disk_maps, runs everything into
# OUT (default build/gyoto-disk), writes the PNGs into docs/ (PNG_DIR) and
# prints the report (markdown) on stdout.
#
# Run: bench/gyoto_disk.sh            (about two minutes of CPU)
# Env: BUILD, OUT, PNG_DIR, W, H, R, THETA, FOV, TOL, TIGHT, REPEAT;
#      TIMING=0: the comparison alone (GYOTO at TOL and TIGHT, symray's maps),
#      no costs and no GYOTO variants, e.g. for a larger image:
#      TIMING=0 W=480 H=270 PNG_DIR=/tmp bench/gyoto_disk.sh
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
OUT=${OUT:-$BUILD/gyoto-disk}
PNG_DIR=${PNG_DIR:-$ROOT/docs}
W=${W:-160} H=${H:-90} R=${R:-30} THETA=${THETA:-80} FOV=${FOV:-60}
TOL=${TOL:-1e-6} TIGHT=${TIGHT:-1e-10} REPEAT=${REPEAT:-5} TIMING=${TIMING:-1}
PY=/usr/bin/python3
if (( (W - H) % 2 != 0 || H > W )); then
    echo "gyoto_disk.sh: H <= W and W - H even (GYOTO's rows are the middle H of a W x W screen)" >&2
    exit 2
fi

if ! command -v gyoto > /dev/null || ! "$PY" -c 'import numpy, PIL' 2> /dev/null; then
    echo "gyoto_disk.sh: installing gyoto-bin python3-numpy python3-pil" >&2
    apt-get update -qq > /dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        gyoto-bin python3-numpy python3-pil > /dev/null
fi
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$BUILD" --target disk_maps -j2 > /dev/null
mkdir -p "$OUT" "$PNG_DIR"

# GYOTO's scene at tolerance $1 into $OUT/gyoto-$1$3.xml; $2: what follows
# OuterRadius in the Astrobj (RMax, and for the variants whatever they change)
scenery() {
    "$PY" "$ROOT/bench/gyoto_disk.py" scenery "$1" "$OUT/gyoto-$1${3:-}.xml" "$R" "$THETA" "$FOV" "$W" "$2"
}

JMIN=$(( (W - H) / 2 + 1 )) JMAX=$(( (W + H) / 2 ))
gyoto_run() { # scene (tolerance and variant) threads fits [extra gyoto options] -> "cpu wall"
    local scene=$1 threads=$2 fits=$3
    shift 3
    "$PY" "$ROOT/bench/gyoto_disk.py" run gyoto -q -T"$threads" "$@" "$OUT/gyoto-$scene.xml" "!$fits"
}

RMAX="<RMax>$(( 15 * 2 + 2 )).</RMax>" # M, just past the rim
scenery "$TOL" "$RMAX"
scenery "$TIGHT" "$RMAX"
# the variants: GYOTO's defaults (no RMax), and RMax with larger steps allowed inside it
scenery "$TOL" "" -no-rmax
scenery "$TOL" "$RMAX<DeltaMaxInsideRMax>1000.</DeltaMaxInsideRMax>" -big-steps
echo "gyoto_disk.sh: GYOTO at $TOL and $TIGHT (2 threads), ${W}x${H}" >&2
LOAD_BEFORE=$(cut -d' ' -f1-3 /proc/loadavg)
# with the hit's coordinates stored (where GYOTO puts each crossing)
read -r G2_CPU G2_WALL < <(gyoto_run "$TOL" 2 "$OUT/gyoto-$TOL.fits" --jmin=$JMIN --jmax=$JMAX --impact-coords)
read -r GT_CPU GT_WALL < <(gyoto_run "$TIGHT" 2 "$OUT/gyoto-$TIGHT.fits" --jmin=$JMIN --jmax=$JMAX --impact-coords)
if [ "$TIMING" = 1 ]; then
    echo "gyoto_disk.sh: GYOTO at $TOL on 1 thread, one pixel, two variants" >&2
    read -r G1_CPU G1_WALL < <(gyoto_run "$TOL" 1 "$OUT/gyoto-$TOL-T1.fits" --jmin=$JMIN --jmax=$JMAX)
    # GYOTO's fixed cost: one pixel of the same scene
    C=$(( (W + 1) / 2 ))
    read -r G0_CPU G0_WALL < <(gyoto_run "$TOL" 1 "$OUT/gyoto-one.fits" --imin=$C --imax=$C --jmin=$C --jmax=$C)
    read -r GN_CPU GN_WALL < <(gyoto_run "$TOL-no-rmax" 1 "$OUT/gyoto-$TOL-no-rmax.fits" --jmin=$JMIN --jmax=$JMAX)
    read -r GB_CPU GB_WALL < <(gyoto_run "$TOL-big-steps" 1 "$OUT/gyoto-$TOL-big-steps.fits" --jmin=$JMIN --jmax=$JMAX)
fi

echo "gyoto_disk.sh: symray's maps and frames" >&2
SCENE=(disk.kind=thin observer.r="$R" observer.theta="$THETA" camera.fov="$FOV")
"$BUILD/disk_maps" maps "$OUT/symray-maps.f64" "${SCENE[@]}" camera.width="$W" camera.height="$H" 2> "$OUT/disk_maps.log"
for T in 1 2; do
    [ "$TIMING" = 1 ] || break
    "$BUILD/disk_maps" time $T "$REPEAT" all "${SCENE[@]}" camera.width="$W" camera.height="$H" > "$OUT/time-T$T.txt"
    # the same camera at 1920x1080 (same fov), table mode: the build spread over more pixels
    "$BUILD/disk_maps" time $T 3 table "${SCENE[@]}" camera.width=1920 camera.height=1080 > "$OUT/time-1080-T$T.txt"
done
LOAD_AFTER=$(cut -d' ' -f1-3 /proc/loadavg)

echo "# symray against GYOTO $(gyoto --version 2>&1 | head -1 | awk '{print $2}'): ${W}x${H}, r = $R rg, theta = $THETA deg, fov $FOV deg"
echo
echo "GYOTO: runge_kutta_fehlberg78, AbsTol = RelTol = $TOL (and $TIGHT); symray: its defaults, \`--set ${SCENE[*]} camera.width=$W camera.height=$H\`; $(sed 's/^disk_maps: //' "$OUT/disk_maps.log")."
echo
"$PY" "$ROOT/bench/gyoto_disk.py" compare "$W" "$H" "$OUT/symray-maps.f64" "$OUT/gyoto-$TOL.fits" \
    "$OUT/gyoto-$TIGHT.fits" "$PNG_DIR"
[ "$TIMING" = 1 ] || exit 0

PIXELS=$(( W * H ))
echo "## Cost per pixel (CPU seconds of the whole process, all threads; load average $LOAD_BEFORE before, $LOAD_AFTER after)"
echo
echo "| frame | threads | GYOTO image ($TOL, ${W}x${H}) | symray table, cold | symray table, cached | symray direct | GYOTO / table cold | GYOTO / table cached | GYOTO / direct |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
row() { # label threads gyoto-cpu gyoto-pixels symray-times symray-pixels
    "$PY" - "$@" << 'EOF'
import sys
label, t, gcpu, gpix, path, spix = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4]), sys.argv[5], int(sys.argv[6])
s = {l.split()[0]: float(l.split()[1]) / spix for l in open(path)}
g = gcpu / gpix
modes = ("table-cold", "table-cached", "direct")
us = lambda m: "%.3g us" % (1e6 * s[m]) if m in s else "-"
ratio = lambda m: "%.3g" % (g / s[m]) if m in s else "-"
print("| %s | %s | %.3g us | %s | %s |" % (label, t, 1e6 * g, " | ".join(us(m) for m in modes), " | ".join(ratio(m) for m in modes)))
EOF
}
for T in 1 2; do
    if [ "$T" = 1 ]; then GCPU=$G1_CPU; else GCPU=$G2_CPU; fi
    row "${W}x${H}" "$T" "$GCPU" "$PIXELS" "$OUT/time-T$T.txt" "$PIXELS"
done
for T in 1 2; do
    if [ "$T" = 1 ]; then GCPU=$G1_CPU; else GCPU=$G2_CPU; fi
    row "symray at 1920x1080" "$T" "$GCPU" "$PIXELS" "$OUT/time-1080-T$T.txt" $((1920 * 1080))
done
echo
echo "GYOTO wall: ${G1_WALL} s (1 thread), ${G2_WALL} s (2 threads); at $TIGHT: ${GT_CPU} s CPU, ${GT_WALL} s wall (2 threads). GYOTO's fixed cost (one pixel of the same scene): ${G0_CPU} s CPU."
echo
echo "## GYOTO's settings (1 thread, rkf78 at $TOL)"
echo
echo "| GYOTO | disk pixels (GYOTO of exact's) | mask disagreements | max abs dg (interior) | median | CPU per pixel |"
echo "|---|---:|---:|---:|---:|---:|"
V="$PY $ROOT/bench/gyoto_disk.py variant $W $H $OUT/symray-maps.f64"
$V "$OUT/gyoto-$TOL-T1.fits" "$G1_CPU" "RMax 32 M (the comparison above)"
$V "$OUT/gyoto-$TOL-no-rmax.fits" "$GN_CPU" "no RMax (GYOTO's default)"
$V "$OUT/gyoto-$TOL-big-steps.fits" "$GB_CPU" "RMax 32 M, DeltaMaxInsideRMax 1000 M"
