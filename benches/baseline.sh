#!/usr/bin/env bash
# The paper case (edges, 600 m/s, outputs written) on this tree's maille and
# on an older commit's, alternated: medians and the median of the pair ratios.
#
#   benches/baseline.sh [COMMIT] [PAIRS] [EXTRA ARGS FOR maille run...]
#   benches/baseline.sh f093eff 9                     # the speed-up issue 10 asks
#   benches/baseline.sh f093eff 9 --sheet-threads 2
#
# The old commit is built once in a worktree under /tmp (its own target
# directory); this tree's binary is built by cargo as usual.
set -euo pipefail
commit=${1:-f093eff}
pairs=${2:-9}
shift $(($# < 2 ? $# : 2))
here=$(cd "$(dirname "$0")/.." && pwd)
old=/tmp/maille-baseline-$commit
export CARGO_TARGET_DIR_OLD=/tmp/maille-baseline-target-$commit
if [[ ! -d $old ]]; then
  git -C "$here" worktree add --detach "$old" "$commit" >/dev/null
fi
CARGO_TARGET_DIR=$CARGO_TARGET_DIR_OLD cargo build --release --quiet --manifest-path "$old/Cargo.toml" --bin maille
cargo build --release --quiet --manifest-path "$here/Cargo.toml" -p maille-cli --bin maille
new_bin=${CARGO_TARGET_DIR:-$here/target}/release/maille
old_bin=$CARGO_TARGET_DIR_OLD/release/maille
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
time_run() {
  local start end
  start=$(date +%s%N)
  "$1" run --supports edges --speed 600 --quiet --out "$out/$2" "${@:3}" >/dev/null
  end=$(date +%s%N)
  echo "$(((end - start) / 1000))"
}
for _ in $(seq "$pairs"); do
  echo "old $(time_run "$old_bin" old "$@")"
  echo "new $(time_run "$new_bin" new "$@")"
done | python3 -c "
import statistics, sys
d = {'old': [], 'new': []}
for line in sys.stdin:
    k, v = line.split()
    d[k].append(int(v) / 1e6)
r = [a / b for a, b in zip(d['old'], d['new'])]
print(f'paper case, {len(r)} interleaved pairs: $commit {statistics.median(d[\"old\"]):.3f} s, '
      f'this tree {statistics.median(d[\"new\"]):.3f} s, speed-up {statistics.median(r):.2f} '
      f'(pairs {min(r):.2f}-{max(r):.2f})')
"
