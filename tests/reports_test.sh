#!/bin/sh
# reports_test.sh — the reports (issue 5) run end to end in their quick form:
# `symray bench precision --quick` and `symray bench paper --quick` into a
# scratch directory, with the files they promise and no NaN in their tables.
# The committed docs/precision and docs/paper come from the full runs.
# Usage: reports_test.sh PATH/TO/symray   (run by ctest; needs gnuplot)
set -u

symray=${1:?usage: reports_test.sh PATH/TO/symray}
work=$(mktemp -d "${TMPDIR:-/tmp}/symray-reports-test.XXXXXX") || exit 1
trap 'rm -rf "$work"' EXIT INT TERM
failures=0

pass() { printf 'ok   %s\n' "$1"; }
fail() { printf 'FAIL %s\n' "$1"; failures=$((failures + 1)); }

# has_all DIR FILE...: every FILE exists in DIR and is not empty
has_all() {
    dir=$1
    shift
    for f in "$@"; do
        if [ ! -s "$dir/$f" ]; then
            printf '  missing or empty: %s/%s\n' "$dir" "$f"
            return 1
        fi
    done
}

if "$symray" bench precision --quick --out "$work/precision" >"$work/p.out" 2>"$work/p.err" &&
    has_all "$work/precision" README.md precision.csv precision_all.png precision_ordinary.png &&
    grep -q '^## The goals' "$work/precision/README.md" &&
    grep -q '^| 1e-08 |' "$work/precision/README.md" &&
    ! grep -qiw 'nan' "$work/precision/README.md"; then
    pass "bench precision --quick writes the report, the CSV and both plots"
else
    sed 's/^/    /' "$work/p.err" | tail -5
    fail "bench precision --quick writes the report, the CSV and both plots"
fi

if "$symray" bench paper --quick --out "$work/paper" >"$work/q.out" 2>"$work/q.err" &&
    has_all "$work/paper" README.md fig2.png fig3.png fig5.png fig6.png fig8.png fig9.png fig10_rung0.png \
        fig10_rung5.png &&
    [ "$(grep -c 'Does each claim hold here' "$work/paper/README.md")" -ge 2 ] &&
    grep -q '55×' "$work/paper/README.md" &&
    ! grep -qiw 'nan' "$work/paper/README.md"; then
    pass "bench paper --quick writes Fig. 2/3, 5/6, 8/9, 10 and checks each claim"
else
    sed 's/^/    /' "$work/q.err" | tail -5
    fail "bench paper --quick writes Fig. 2/3, 5/6, 8/9, 10 and checks each claim"
fi

[ "$failures" -eq 0 ]
