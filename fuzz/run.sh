#!/usr/bin/env bash
# Runs every cargo-fuzz target for a number of seconds each, one target at a time,
# and prints per target the runs, execs/s and the crashes (panics, timeouts,
# out-of-memory) found. Not part of `cargo test` or CI.
#
#   fuzz/run.sh [SECONDS_PER_TARGET] [TARGET...]     (default 600 s, every target)
#
# Environment: FUZZ_SANITIZER (default `address`; `none` for a plain build).
# Each target starts from its committed seeds (fuzz/seeds/TARGET) and its
# untracked corpus (fuzz/corpus/TARGET); failures land in fuzz/artifacts/TARGET
# and the libFuzzer log in fuzz/logs/TARGET.log. A failure is a panic, an input
# taking over 10 s, or an RSS over 2048 MB; libFuzzer's fork mode keeps fuzzing
# after one, so each target runs its full time.
set -euo pipefail
cd "$(dirname "$0")"
secs=${1:-600}
shift || true
sanitizer=${FUZZ_SANITIZER:-address}
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <(RUSTC_BOOTSTRAP=1 cargo fuzz list)
fi
export RUSTC_BOOTSTRAP=1 # cargo-fuzz passes -Z flags; the toolchain is stable
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_odr_violation=0} # as `cargo fuzz run` sets it
# Build once, then run the binaries: later source edits do not touch a run.
cargo fuzz build -O -a --sanitizer "$sanitizer"
bin="target/$(rustc -vV | sed -n 's/^host: //p')/release"
mkdir -p logs
echo "machine: $(nproc) cores, sanitizer: $sanitizer, $secs s per target, $(date -u +%FT%TZ)"
printf '| target | seconds | runs | execs/s | crashes | timeouts | ooms |\n|---|---|---|---|---|---|---|\n'
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "artifacts/$t"
    before=$(find "artifacts/$t" -type f | wc -l)
    start=$(date +%s)
    "$bin/$t" "corpus/$t" "seeds/$t" -artifact_prefix="artifacts/$t/" \
        -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -fork=1 \
        -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 -print_final_stats=1 \
        >"logs/$t.log" 2>&1 || true
    took=$(($(date +%s) - start))
    # Fork mode's status lines: `#RUNS: cov: .. exec/s: E oom/timeout/crash: O/T/C time: ..`
    last=$(grep -E '^#[0-9]+: ' "logs/$t.log" | tail -n 1 || true)
    runs=$(sed -nE 's/^#([0-9]+):.*/\1/p' <<<"$last")
    # The status line's exec/s is the last job's; report the average instead.
    fuzzed=$(sed -nE 's/.* time: ([0-9]+)s.*/\1/p' <<<"$last")
    rate=$([ -n "$runs" ] && [ "${fuzzed:-0}" -gt 0 ] && echo $((runs / fuzzed)) || echo "?")
    read -r ooms timeouts crashes < <(sed -nE 's/.*oom\/timeout\/crash: ([0-9]+)\/([0-9]+)\/([0-9]+).*/\1 \2 \3/p' <<<"$last" || true)
    new=$(($(find "artifacts/$t" -type f | wc -l) - before))
    printf '| %s | %s | %s | %s | %s | %s | %s |\n' "$t" "${fuzzed:-$took}" "${runs:-?}" "$rate" \
        "${crashes:-?} ($new new files in artifacts/$t)" "${timeouts:-?}" "${ooms:-?}"
done
