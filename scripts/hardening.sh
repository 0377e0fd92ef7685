#!/usr/bin/env bash
# hardening.sh — issue 7's input hardening, each part bounded in time:
#   1. an ASan + UBSan build of the whole project (build-asan/) running the
#      unit, fuzz-replay and (if registered) api tests;
#   2. valgrind memcheck of a tiny `symray render`, a `symray trace` and the
#      corpus replays, from a plain RelWithDebInfo build (build-valgrind/);
#   3. the libFuzzer targets (clang, build-fuzz/) for N seconds each on a copy
#      of tests/fuzz/corpus (the repository is never modified), then the
#      grown corpora replayed under valgrind;
#   4. the figures as a markdown block on stdout and, with --write-docs,
#      between the markers in docs/reliability.md.
# Exits non-zero if any check fails. About 8 minutes on 2 cores with the
# default 60 s per target. Logs: build-hardening/ (HARDENING_LOGS).
# FUZZ_SEED=N fixes libFuzzer's seed (CI does, so a run is reproducible).
# --fuzz-runs N runs each target for N executions instead of N seconds;
# --fuzz-keep DIR keeps each target's corpus in DIR/TARGET/corpus across
# runs (the seeds are added, nothing is removed: the corpus keeps growing)
# and adds a line per target to DIR/ledger.tsv (date, commit, target,
# executions, seconds, corpus size, crashes), whose totals the fuzz table
# shows; --fuzz-targets LIST picks targets. The fuzzers run under
# nice -n ${FUZZ_NICE:-10} so a long run does not starve the machine.
#
# Usage: scripts/hardening.sh [--fuzz-seconds N | --fuzz-runs N] [--fuzz-keep DIR] [--fuzz-targets LIST]
#                             [--write-docs] [--steps asan,valgrind,fuzz] [--no-deps]
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

FUZZ_SECONDS=60
FUZZ_RUNS=""  # executions per target instead of seconds
FUZZ_KEEP=""  # a corpus directory kept across runs, with its ledger
FUZZ_TARGETS="scene query png trace http" # tests/fuzz/fuzz_*.c
WRITE_DOCS=0
STEPS="asan,valgrind,fuzz"
DEPS=1
COMMAND="scripts/hardening.sh $*"
while [ $# -gt 0 ]; do
    case "$1" in
    --fuzz-seconds) FUZZ_SECONDS=${2:?--fuzz-seconds needs N}; shift 2 ;;
    --fuzz-seconds=*) FUZZ_SECONDS=${1#*=}; shift ;;
    --fuzz-runs) FUZZ_RUNS=${2:?--fuzz-runs needs N}; shift 2 ;;
    --fuzz-keep) FUZZ_KEEP=${2:?--fuzz-keep needs DIR}; shift 2 ;;
    --fuzz-targets) FUZZ_TARGETS=${2:?--fuzz-targets needs a list}; FUZZ_TARGETS=${FUZZ_TARGETS//,/ }; shift 2 ;;
    --write-docs) WRITE_DOCS=1; shift ;;
    --steps) STEPS=${2:?--steps needs a list}; shift 2 ;;
    --steps=*) STEPS=${1#*=}; shift ;;
    --no-deps) DEPS=0; shift ;;
    -h | --help) sed -n '2,/^set -e/{/^#/p}' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "hardening: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
case "$FUZZ_SECONDS" in '' | *[!0-9]*) echo "hardening: --fuzz-seconds wants a whole number" >&2; exit 2 ;; esac

ASAN_DIR=${ASAN_DIR:-build-asan}
VALGRIND_DIR=${VALGRIND_DIR:-build-valgrind}
FUZZ_DIR=${FUZZ_DIR:-build-fuzz}
LOGS=${HARDENING_LOGS:-build-hardening}
SANITIZE_CC=${SANITIZE_CC:-gcc}
JOBS=$(nproc)
mkdir -p "$LOGS"
LOGS=$(cd "$LOGS" && pwd)

# What CI's machine needs beyond deps.sh's list (installed only if missing).
HARDENING_PACKAGES="clang libclang-rt-14-dev libomp-dev valgrind llvm"
if [ "$DEPS" = 1 ]; then
    EXTRA_PACKAGES="$HARDENING_PACKAGES" scripts/deps.sh
fi

# Sanitizer behaviour for every sanitized process below (ctest passes the
# environment on, so the daemon under the api test gets it too).
export ASAN_OPTIONS="detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
if [ -x /usr/lib/llvm-14/bin/llvm-symbolizer ]; then
    export ASAN_SYMBOLIZER_PATH=/usr/lib/llvm-14/bin/llvm-symbolizer
fi

FAILED=0
ROWS=()      # markdown rows of the checks table
FUZZ_ROWS=() # markdown rows of the fuzz table
note() { printf '\n== hardening: %s\n' "$*" >&2; }
fail() {
    FAILED=1
    printf 'hardening: FAIL %s\n' "$*" >&2
}
row() { ROWS+=("| $1 | $2 | $3 |"); }
step_on() { case ",$STEPS," in *",$1,"*) return 0 ;; *) return 1 ;; esac; }
# show_log LOG: the end of a failing step's log, on stderr.
show_log() { echo "---- last lines of $1" >&2; tail -n 60 "$1" >&2 || true; echo "----" >&2; }

# run_ctest DIR LABEL NAME: ctest -L LABEL in DIR; one row.
run_ctest() {
    local dir=$1 label=$2 name=$3
    local log="$LOGS/ctest-$label.log" n
    n=$(ctest --test-dir "$dir" -N -L "^$label\$" 2>/dev/null | sed -n 's/^Total Tests: //p')
    if [ "${n:-0}" -eq 0 ]; then
        row "$name" "not registered" "no test has the label \`$label\`"
        return 0
    fi
    note "$name ($n tests)"
    local rc=0
    ctest --test-dir "$dir" -L "^$label\$" -j"$JOBS" --output-on-failure >"$log" 2>&1 || rc=$?
    local summary
    summary=$(grep -E 'tests passed, [0-9]+ tests failed out of' "$log" | tail -n 1 || true)
    if [ $rc -eq 0 ]; then
        row "$name" "pass" "${summary:-$n tests}"
    else
        row "$name" "**FAIL**" "${summary:-ctest exit $rc} (log: $log)"
        fail "$name"
        show_log "$log"
    fi
}

# run_valgrind NAME LOG CMD...: memcheck CMD; one row. 99 = memcheck errors.
VALGRIND=(valgrind --leak-check=full --errors-for-leak-kinds=definite,indirect --error-exitcode=99
    --suppressions="$ROOT/tests/valgrind.supp" --num-callers=30 --track-origins=yes)
run_valgrind() {
    local name=$1 log=$2
    shift 2
    note "valgrind: $name"
    local rc=0
    # RSS under valgrind is valgrind's own: the replay's RSS limit is for native runs
    OMP_NUM_THREADS=2 REPLAY_MAX_RSS_MB=0 "${VALGRIND[@]}" --log-file="$log" "$@" >"$log.out" 2>&1 || rc=$?
    local errors definite indirect
    errors=$(sed -n 's/.*ERROR SUMMARY: \([0-9,]*\) errors.*/\1/p' "$log" | tail -n 1)
    definite=$(sed -n 's/.*definitely lost: \([0-9,]*\) bytes.*/\1/p' "$log" | tail -n 1)
    indirect=$(sed -n 's/.*indirectly lost: \([0-9,]*\) bytes.*/\1/p' "$log" | tail -n 1)
    local figures="${errors:-?} errors, definitely lost ${definite:-0} B, indirectly lost ${indirect:-0} B"
    if [ $rc -eq 0 ]; then
        row "valgrind memcheck: $name" "pass" "$figures"
    else
        row "valgrind memcheck: $name" "**FAIL**" "$figures, exit $rc (log: $log)"
        fail "valgrind: $name"
        show_log "$log"
        show_log "$log.out"
    fi
}

START=$(date +%s)

# ------------------------------------------------------------ 1. ASan + UBSan
if step_on asan; then
    note "ASan + UBSan build ($SANITIZE_CC) in $ASAN_DIR"
    if CC=$SANITIZE_CC cmake -S . -B "$ASAN_DIR" -DCMAKE_BUILD_TYPE=Release -DSYMRAY_SANITIZE=ON \
        >"$LOGS/asan-configure.log" 2>&1 &&
        cmake --build "$ASAN_DIR" -j"$JOBS" >"$LOGS/asan-build.log" 2>&1; then
        row "ASan + UBSan build ($SANITIZE_CC, whole project)" "pass" \
            "\`-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer -fno-sanitize-recover=...\`"
        run_ctest "$ASAN_DIR" unit "ASan + UBSan: ctest -L unit"
        run_ctest "$ASAN_DIR" fuzz-replay "ASan + UBSan: ctest -L fuzz-replay (corpus + past crashes)"
        run_ctest "$ASAN_DIR" api "ASan + UBSan: ctest -L api (sanitized daemon)"
    else
        row "ASan + UBSan build ($SANITIZE_CC)" "**FAIL**" "see $LOGS/asan-build.log"
        fail "ASan build"
        show_log "$LOGS/asan-build.log"
    fi
fi

# ------------------------------------------------------------- 2. valgrind
VG_READY=0
build_valgrind() {
    [ "$VG_READY" = 1 ] && return 0
    note "plain build for valgrind in $VALGRIND_DIR"
    if cmake -S . -B "$VALGRIND_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo >"$LOGS/valgrind-configure.log" 2>&1 &&
        cmake --build "$VALGRIND_DIR" -j"$JOBS" --target symray $(printf "replay_%s " $FUZZ_TARGETS) \
            >"$LOGS/valgrind-build.log" 2>&1; then
        VG_READY=1
        return 0
    fi
    row "valgrind build (RelWithDebInfo)" "**FAIL**" "see $LOGS/valgrind-build.log"
    fail "valgrind build"
    show_log "$LOGS/valgrind-build.log"
    return 1
}
TMP=$(mktemp -d "${TMPDIR:-/tmp}/symray-hardening.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
if step_on valgrind && build_valgrind; then
    run_valgrind "\`symray render --width 32 --height 18 -o x.png\`" "$LOGS/valgrind-render.log" \
        "$VALGRIND_DIR/symray" render --width 32 --height 18 -q -o "$TMP/x.png"
    if [ ! -s "$TMP/x.png" ]; then
        row "valgrind: the render wrote its PNG" "**FAIL**" "no $TMP/x.png"
        fail "valgrind render wrote nothing"
    fi
    run_valgrind "\`symray trace --pixel 16,9 --width 32 --height 18 --states 8\`" "$LOGS/valgrind-trace.log" \
        "$VALGRIND_DIR/symray" trace --pixel 16,9 --width 32 --height 18 --states 8
    for t in $FUZZ_TARGETS; do
        run_valgrind "replay of corpus/$t ($(find tests/fuzz/corpus/$t -type f ! -name '.*' | wc -l) seeds)" \
            "$LOGS/valgrind-replay-$t.log" "$VALGRIND_DIR/tests/replay_$t" tests/fuzz/corpus/$t tests/fuzz/crashes/$t
    done
fi

# ------------------------------------------------------------ 3. libFuzzer
if step_on fuzz; then
    note "libFuzzer build (clang) in $FUZZ_DIR"
    if cmake -S . -B "$FUZZ_DIR" -DCMAKE_C_COMPILER=clang -DCMAKE_BUILD_TYPE=Release -DSYMRAY_FUZZ=ON \
        >"$LOGS/fuzz-configure.log" 2>&1 &&
        cmake --build "$FUZZ_DIR" -j"$JOBS" --target $(printf "fuzz_%s " $FUZZ_TARGETS) >"$LOGS/fuzz-build.log" 2>&1; then
        FUZZ_ABS=$(cd "$FUZZ_DIR" && pwd)
        for t in $FUZZ_TARGETS; do
            dict="$ROOT/tests/fuzz/json.dict" max_len=65536
            [ "$t" = png ] && dict="$ROOT/tests/fuzz/png.dict"
            [ "$t" = http ] && dict="$ROOT/tests/fuzz/http.dict" max_len=8192 # twice its head budget
            work="$FUZZ_ABS/run/$t"
            [ -n "$FUZZ_KEEP" ] && mkdir -p "$FUZZ_KEEP/$t" && work=$(cd "$FUZZ_KEEP/$t" && pwd)
            [ -n "$FUZZ_KEEP" ] || rm -rf "$work"
            rm -rf "$work/artifacts"
            mkdir -p "$work/corpus" "$work/artifacts"
            find "tests/fuzz/corpus/$t" "tests/fuzz/crashes/$t" -maxdepth 1 -type f ! -name '.*' \
                -exec cp {} "$work/corpus/" \; 2>/dev/null || true
            seeds=$(find "$work/corpus" -type f | wc -l)
            log="$LOGS/fuzz-$t.log"
            note "fuzz_$t for ${FUZZ_SECONDS} s ($seeds seeds)"
            rc=0
            t0=$(date +%s)
            budget=(-max_total_time="$FUZZ_SECONDS")
            [ -n "$FUZZ_RUNS" ] && budget=(-runs="$FUZZ_RUNS")
            (cd "$work" && nice -n "${FUZZ_NICE:-10}" "$FUZZ_ABS/tests/fuzz_$t" "${budget[@]}" -max_len="$max_len" \
                -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=64 -dict="$dict" -artifact_prefix="$work/artifacts/" \
                -print_final_stats=1 ${FUZZ_SEED:+-seed="$FUZZ_SEED"} "$work/corpus") >"$log" 2>&1 || rc=$?
            runs=$(sed -n 's/^Done \([0-9]*\) runs in \([0-9]*\) second.*/\1/p' "$log" | tail -n 1)
            secs=$(sed -n 's/^Done \([0-9]*\) runs in \([0-9]*\) second.*/\2/p' "$log" | tail -n 1)
            if [ -z "$runs" ]; then # stopped early (a crash): the last status line's count
                runs=$(grep -oE '^#[0-9]+' "$log" | tail -n 1 | tr -d '#')
                secs=$(($(date +%s) - t0))
            fi
            seed=$(sed -n 's/.*INFO: Seed: \([0-9]*\).*/\1/p' "$log" | head -n 1)
            after=$(find "$work/corpus" -type f | wc -l)
            crashes=$(find "$work/artifacts" -type f | wc -l)
            rate="-"
            [ -n "${secs:-}" ] && [ "${secs:-0}" -gt 0 ] && rate=$((${runs:-0} / secs))
            status=pass
            if [ $rc -ne 0 ] || [ "$crashes" -ne 0 ] || [ -z "${runs:-}" ]; then
                status="**FAIL**"
                fail "fuzz_$t (exit $rc, $crashes artifacts in $work/artifacts)"
                show_log "$log"
            fi
            total=""
            if [ -n "$FUZZ_KEEP" ]; then
                printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -u +%FT%TZ)" "$(git rev-parse --short HEAD 2>/dev/null || echo -)" \
                    "$t" "${runs:-0}" "${secs:-0}" "$after" "$crashes" >>"$FUZZ_KEEP/ledger.tsv"
                total=" (in all: $(awk -F'\t' -v t="$t" '$3 == t {n += $4} END {print n + 0}' "$FUZZ_KEEP/ledger.tsv"))"
            fi
            FUZZ_ROWS+=("| fuzz_$t | ${secs:-?} | ${runs:-?}$total | $rate | $seeds → $after | $crashes | ${seed:-?} | $status |")
        done
        # What the fuzzers found, under valgrind: uninitialised reads that ASan cannot see.
        if step_on valgrind && build_valgrind; then
            for t in $FUZZ_TARGETS; do
                grown="$FUZZ_ABS/run/$t/corpus"
                [ -n "$FUZZ_KEEP" ] && grown="$FUZZ_KEEP/$t/corpus"
                n=$(find "$grown" -type f | wc -l)
                run_valgrind "replay of the fuzzed corpus/$t ($n inputs)" "$LOGS/valgrind-fuzzed-$t.log" \
                    "$VALGRIND_DIR/tests/replay_$t" "$grown"
            done
        fi
    else
        FUZZ_ROWS+=("| (build) | - | - | - | - | - | - | **FAIL**: see $LOGS/fuzz-build.log |")
        fail "libFuzzer build"
        show_log "$LOGS/fuzz-build.log"
    fi
fi

# ------------------------------------------------------------ 4. the figures
OPEN=$(find tests/fuzz/crashes-open -type f ! -name '.*' ! -name '*.md' 2>/dev/null | sort | sed 's|^tests/fuzz/crashes-open/||' | tr '\n' ' ')
if [ -n "$OPEN" ]; then
    row "open fuzz findings (tests/fuzz/crashes-open, not replayed)" "$(echo $OPEN | wc -w) open" "\`${OPEN% }\`"
fi
ELAPSED=$(($(date +%s) - START))
COMMIT=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
if [ -n "$(git status --porcelain --untracked-files=no 2>/dev/null)" ]; then COMMIT="$COMMIT + uncommitted changes"; fi
GCC_V=$(gcc -dumpfullversion 2>/dev/null || echo "?")
CLANG_V=$(clang --version 2>/dev/null | sed -n 's/.*clang version \([0-9.]*\).*/\1/p' | head -n 1)
VG_V=$(valgrind --version 2>/dev/null || echo "?")
RESULT=$([ $FAILED = 0 ] && echo "all passed" || echo "FAILED")
BLOCK=$(
    echo "### Last run: $(date -u '+%Y-%m-%d %H:%M UTC') — $RESULT"
    echo
    echo "Command: \`$COMMAND\` (steps: $STEPS; ${ELAPSED} s in all) on commit $COMMIT;"
    echo "$(nproc) CPUs, gcc $GCC_V, clang ${CLANG_V:-?}, $VG_V."
    echo
    if [ ${#ROWS[@]} -gt 0 ]; then
        echo "| check | result | figures |"
        echo "| --- | --- | --- |"
        printf '%s\n' "${ROWS[@]}"
        echo
    fi
    if [ ${#FUZZ_ROWS[@]} -gt 0 ]; then
        echo "| target | seconds | executions | exec/s | corpus (seeds → after) | crashes | seed | result |"
        echo "| --- | ---: | ---: | ---: | --- | ---: | ---: | --- |"
        printf '%s\n' "${FUZZ_ROWS[@]}"
    fi
)
printf '\n%s\n' "$BLOCK"

if [ "$WRITE_DOCS" = 1 ]; then
    DOC=docs/reliability.md
    BEGIN='<!-- hardening.sh:begin -->'
    END='<!-- hardening.sh:end -->'
    mkdir -p docs
    [ -f "$DOC" ] || printf '# Reliability\n' >"$DOC"
    if ! grep -qF "$BEGIN" "$DOC" || ! grep -qF "$END" "$DOC"; then
        printf '\n%s\n%s\n' "$BEGIN" "$END" >>"$DOC"
    fi
    printf '%s\n' "$BLOCK" >"$TMP/block.md"
    awk -v begin="$BEGIN" -v end="$END" -v block="$TMP/block.md" '
        $0 == begin { print; while ((getline line < block) > 0) print line; skip = 1; next }
        $0 == end { skip = 0 }
        !skip { print }' "$DOC" >"$TMP/doc.md"
    cat "$TMP/doc.md" >"$DOC"
    echo "hardening: wrote the figures into $DOC" >&2
fi

if [ $FAILED != 0 ]; then
    echo "hardening: FAILED (logs in $LOGS)" >&2
    exit 1
fi
echo "hardening: all checks passed in ${ELAPSED} s" >&2
