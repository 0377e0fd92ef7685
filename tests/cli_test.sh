#!/bin/sh
# cli_test.sh — the symray command line end to end: exit codes, error naming,
# the integrator list, PNG output, trace JSON, and scenes on stdin.
# Usage: cli_test.sh PATH/TO/symray   (run by ctest; needs python3 and od)
set -u

symray=${1:?usage: cli_test.sh PATH/TO/symray}
work=$(mktemp -d "${TMPDIR:-/tmp}/symray-cli-test.XXXXXX") || exit 1
trap 'rm -rf "$work"' EXIT INT TERM
failures=0

pass() { printf 'ok   %s\n' "$1"; }
fail() { printf 'FAIL %s\n' "$1"; failures=$((failures + 1)); }

# expect_exit NAME CODE COMMAND...: runs COMMAND, keeps stdout/stderr in $work.
expect_exit() {
    name=$1 want=$2
    shift 2
    "$@" >"$work/out" 2>"$work/err"
    got=$?
    if [ "$got" -eq "$want" ]; then
        return 0
    fi
    printf '%s: exit code %s, want %s; stderr:\n' "$name" "$got" "$want"
    sed 's/^/    /' "$work/err"
    return 1
}

is_png() { [ "$(od -An -tx1 -N8 "$1" 2>/dev/null | tr -d ' \n')" = "89504e470d0a1a0a" ]; }

# trace JSON on stdout: one object with a string "status"
is_trace_json() {
    python3 -c 'import json, sys
o = json.load(sys.stdin)
assert isinstance(o, dict) and isinstance(o["status"], str), o' <"$1"
}

# --- bad scenes and bad usage: exit 2, the field named on stderr ----------
if expect_exit bad_fov 2 "$symray" render -o "$work/bad.png" --set camera.fov=500 &&
    grep -q 'camera\.fov' "$work/err" && [ ! -e "$work/bad.png" ]; then
    pass "a bad scene field exits 2 and names the field"
else
    fail "a bad scene field exits 2 and names the field"
fi

if expect_exit bad_method 2 "$symray" trace --pixel 0,0 --method no-such-method &&
    grep -q 'integrator\.method' "$work/err"; then
    pass "an alias is checked as the scene field it sets"
else
    fail "an alias is checked as the scene field it sets"
fi

if expect_exit bad_pixel 2 "$symray" trace --width 32 --height 18 --pixel 32,0 && grep -q 'pixel' "$work/err"; then
    pass "a pixel outside the image exits 2 naming pixel"
else
    fail "a pixel outside the image exits 2 naming pixel"
fi

if expect_exit bad_option 2 "$symray" render --no-such-option -o "$work/x.png" &&
    expect_exit bad_command 2 "$symray" no-such-command &&
    expect_exit no_output 2 "$symray" render --width 32 --height 18 &&
    expect_exit bench_unknown 2 "$symray" bench no-such-report &&
    expect_exit bench_all_option 2 "$symray" bench all --out /tmp && grep -q -- 'does not take --out' "$work/err" &&
    expect_exit output_kind 2 "$symray" render --output x.png && grep -q '^symray: output must be one of' "$work/err" &&
    expect_exit no_out 2 "$symray" render --width 8 --height 8 && grep -q '^symray: -o: ' "$work/err"; then
    pass "bad usage exits 2"
else
    fail "bad usage exits 2"
fi

# the reports read their options through the CLI's option table: the same
# errors (exit 2, the option and its rule named) and a --help listing the rows
many_only=$(i=0; while [ $i -lt 100 ]; do printf ' --only x'; i=$((i + 1)); done)
# shellcheck disable=SC2086 # many_only is 100 words on purpose
if expect_exit bench_only_cap 2 "$symray" bench precision $many_only &&
    grep -q -- '^symray: --only: may be given at most [0-9]* times' "$work/err" &&
    expect_exit bench_unknown_option 2 "$symray" bench precision --out "$work/never" --no-such &&
    grep -q -- 'bench precision does not take --no-such' "$work/err" && [ ! -e "$work/never" ] &&
    expect_exit bench_bad_number 2 "$symray" bench paper --delta abc &&
    grep -q -- '^symray: --delta: expected a number in (-1, 1) (got "abc")' "$work/err" &&
    expect_exit bench_out_of_range 2 "$symray" bench paper --inclination 85 &&
    grep -q -- '--inclination: expected a number in (-80, 80) degrees' "$work/err" &&
    expect_exit bench_missing_value 2 "$symray" bench precision --out &&
    grep -q -- '--out: needs a value (--out DIR)' "$work/err" &&
    expect_exit bench_switch_value 2 "$symray" bench all --quick=yes && grep -q -- '--quick: takes no value' "$work/err" &&
    expect_exit bench_operand 2 "$symray" bench paper extra && grep -q 'takes no argument' "$work/err"; then
    pass "a bad report option exits 2 and names the option and its rule"
else
    fail "a bad report option exits 2 and names the option and its rule"
fi

if expect_exit bench_precision_help 0 "$symray" bench precision --help && grep -q -- '--only NAME' "$work/out" &&
    expect_exit bench_paper_help 0 "$symray" bench paper -h && grep -q -- '--inclination DEG' "$work/out" &&
    grep -q -- '--no-figures' "$work/out" &&
    expect_exit bench_all_help 0 "$symray" bench all --help && grep -q -- '--quick' "$work/out"; then
    pass "each report's --help lists its options"
else
    fail "each report's --help lists its options"
fi

if expect_exit missing_file 1 "$symray" render "$work/no-such-scene.json" -o "$work/x.png"; then
    pass "an unreadable scene file exits 1"
else
    fail "an unreadable scene file exits 1"
fi

# --- help and version ------------------------------------------------------
if expect_exit help 0 "$symray" --help && grep -q render "$work/out" &&
    expect_exit render_help 0 "$symray" render --help && grep -q -- '--set' "$work/out" &&
    expect_exit version 0 "$symray" --version && grep -q '^symray [0-9]' "$work/out"; then
    pass "--help, COMMAND --help and --version"
else
    fail "--help, COMMAND --help and --version"
fi

# --- the integrator registry -------------------------------------------------
if expect_exit integrators_json 0 "$symray" integrators --json &&
    python3 -c 'import json, sys; print("\n".join(m["name"] for m in json.load(sys.stdin)["integrators"]))' \
        <"$work/out" >"$work/names" &&
    expect_exit integrators 0 "$symray" integrators; then
    missing=""
    # every registry row, and the methods the issue requires by name
    for name in $(cat "$work/names") s2 s4 rk4 gl4 dopri5 exact; do
        awk -v n="$name" '$1 == n { found = 1 } END { exit !found }' "$work/out" || missing="$missing $name"
    done
    if [ -z "$missing" ] && [ -s "$work/names" ]; then
        pass "integrators lists every method"
    else
        fail "integrators lists every method (missing:$missing)"
    fi
else
    fail "integrators lists every method"
fi

# --- render ------------------------------------------------------------------
if expect_exit render 0 "$symray" render --width 32 --height 18 --quiet --threads 1 -o "$work/tiny.png" && is_png "$work/tiny.png"; then
    pass "render writes a PNG"
else
    fail "render writes a PNG"
fi

if expect_exit render_summary 0 "$symray" render --width 32 --height 18 -o "$work/summary.png" &&
    grep -q '32x18' "$work/err" && grep -q 'escaped' "$work/err"; then
    pass "render prints a one-line summary"
else
    fail "render prints a one-line summary"
fi

printf '{"camera": {"width": 32, "height": 18}}\n' >"$work/scene.json"
if "$symray" render - -o "$work/stdin.png" --quiet <"$work/scene.json" 2>"$work/err" &&
    is_png "$work/stdin.png" && cmp -s "$work/stdin.png" "$work/tiny.png"; then
    pass "render reads the scene from stdin (-), same bytes as the flags"
else
    fail "render reads the scene from stdin (-), same bytes as the flags"
fi

if expect_exit render_file 0 "$symray" render "$work/scene.json" -o "$work/file.png" --quiet &&
    cmp -s "$work/file.png" "$work/tiny.png"; then
    pass "render reads a scene file"
else
    fail "render reads a scene file"
fi

if expect_exit render_threads 0 "$symray" render --width 32 --height 18 --quiet --threads 3 -o "$work/threads.png" &&
    cmp -s "$work/threads.png" "$work/tiny.png"; then
    pass "render gives the same bytes with any --threads"
else
    fail "render gives the same bytes with any --threads"
fi

# the same scene in units a million times larger: every length, and the
# default step (0.04 rg), scale with rg, so every pixel must come out the same
same_pixels() {
    python3 -c 'import struct, sys, zlib
def pixels(path):
    d, i, idat = open(path, "rb").read(), 8, b""
    while i < len(d):
        n, kind = struct.unpack(">I", d[i:i + 4])[0], d[i + 4:i + 8]
        if kind == b"IDAT":
            idat += d[i + 8:i + 8 + n]
        i += 12 + n
    return zlib.decompress(idat)
sys.exit(0 if pixels(sys.argv[1]) == pixels(sys.argv[2]) else 1)' "$1" "$2"
}
steps_of() { sed -n 's/.* rays, \([0-9]*\) steps;.*/\1/p' "$1"; }
if expect_exit render_rg1 0 "$symray" render --width 48 --height 27 -o "$work/rg1.png" &&
    steps1=$(steps_of "$work/err") &&
    expect_exit render_rg1e6 0 "$symray" render --width 48 --height 27 --set rg=1e6 --set observer.r=2e7 \
        -o "$work/rg1e6.png" &&
    steps6=$(steps_of "$work/err") &&
    same_pixels "$work/rg1.png" "$work/rg1e6.png" &&
    [ -n "$steps1" ] && [ $((steps6 * 100)) -le $((steps1 * 101)) ]; then
    pass "a scene scaled by rg renders the same pixels in the same steps (the default step follows rg)"
else
    fail "a scene scaled by rg renders the same pixels in the same steps (the default step follows rg)"
fi

# --- trace -------------------------------------------------------------------
if expect_exit trace 0 "$symray" trace --width 32 --height 18 --pixel 16,9 --states 4 && is_trace_json "$work/out" &&
    python3 -c 'import json, sys; assert len(json.load(sys.stdin)["states"]) == 4' <"$work/out"; then
    pass "trace prints JSON with status and the states asked for"
else
    fail "trace prints JSON with status and the states asked for"
fi

if "$symray" trace - --pixel 0,0 <"$work/scene.json" >"$work/out" 2>"$work/err" && is_trace_json "$work/out"; then
    pass "trace reads the scene from stdin (-)"
else
    fail "trace reads the scene from stdin (-)"
fi

# --- serve's flags, all in the README ------------------------------------------
readme="$(dirname "$0")/../README.md"
missing=$("$symray" serve --help 2>&1 | sed -n 's/^  \(--[a-z0-9-]*\).*/\1/p' |
    while read -r flag; do grep -qF -- "| \`$flag" "$readme" || printf '%s ' "$flag"; done)
if [ -z "$missing" ] && [ "$("$symray" serve --help 2>&1 | grep -c '^  --')" -gt 10 ]; then
    pass "the README's table lists every flag of symray serve --help"
else
    fail "the README's table lists every flag of symray serve --help (missing: $missing)"
fi

if [ "$failures" -ne 0 ]; then
    printf '%d CLI check(s) failed\n' "$failures"
    exit 1
fi
exit 0
