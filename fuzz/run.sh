#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 600: the acceptance run), one after the
# other, on the stable toolchain without sanitizers (the code under test is safe Rust: what
# the fuzzer looks for is a panic, an abort, a hang or runaway memory).
#
#   bash fuzz/run.sh            # 10 min per target
#   bash fuzz/run.sh 20         # what CI runs
#   bash fuzz/run.sh 600 snapshot config   # only these targets
#
# New inputs go to target/fuzz-corpus/TARGET (the committed seeds in fuzz/corpus/TARGET are
# only read); a crash leaves its input in fuzz/artifacts/TARGET and fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-600}
shift || true
command -v cargo-fuzz >/dev/null 2>&1 || cargo install cargo-fuzz --locked
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <(cargo fuzz list)
fi
mkdir -p target/fuzz-logs
for t in "${targets[@]}"; do
    work="target/fuzz-corpus/$t"
    log="target/fuzz-logs/$t.log"
    mkdir -p "$work"
    echo "fuzz: $t for ${secs}s"
    status=0
    cargo fuzz run -s none "$t" "$work" "fuzz/corpus/$t" -- \
        -max_total_time="$secs" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1 >"$log" 2>&1 || status=$?
    grep -E "^(Done [0-9]+ runs|stat::number_of_executed_units|stat::peak_rss_mb)" "$log" || true
    if [ "$status" -ne 0 ]; then
        grep -E "panicked|ERROR|SUMMARY|Test unit written" "$log" || tail -20 "$log"
        echo "fuzz: $t FAILED (log $log, input in fuzz/artifacts/$t)"
        exit 1
    fi
done
echo "fuzz: ${#targets[@]} targets, ${secs}s each, no crash"
