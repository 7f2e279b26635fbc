#!/usr/bin/env bash
# The whole paper case (edges, 600 m/s, outputs written) on this tree and on
# an older commit, interleaved round by round with the shared plain spring
# stencil (../shared/bench/plain-springs/run.sh): per-round ratios, medians.
#
#   benches/interleave.sh [COMMIT] [ROUNDS]
#   benches/interleave.sh ab82e4e 7
#
# The old commit is built as benches/baseline.sh builds it (a worktree under
# /tmp, its own target directory); `OLD_BIN=path` uses a binary of it built
# already (its own worktree and target directory) instead.
set -euo pipefail
commit=${1:-ab82e4e}
rounds=${2:-7}
here=$(cd "$(dirname "$0")/.." && pwd)
stencil=$here/../shared/bench/plain-springs/run.sh
old=/tmp/maille-baseline-$commit
old_target=/tmp/maille-baseline-target-$commit
if [[ -z ${OLD_BIN:-} ]]; then
  [[ -d $old ]] || git -C "$here" worktree add --detach "$old" "$commit" >/dev/null
  CARGO_TARGET_DIR=$old_target cargo build --release --quiet --manifest-path "$old/Cargo.toml" --bin maille
fi
cargo build --release --quiet --manifest-path "$here/Cargo.toml" -p maille-cli --bin maille
new_bin=${CARGO_TARGET_DIR:-$here/target}/release/maille
old_bin=${OLD_BIN:-$old_target/release/maille}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
run() {
  local t0 t1
  t0=$(date +%s%N)
  "$1" run --supports edges --speed 600 --quiet --out "$out/$2" >/dev/null
  t1=$(date +%s%N)
  echo $(((t1 - t0) / 1000))
}
for _ in $(seq "$rounds"); do
  s=$("$stencil" 2>/dev/null | python3 -c "import json,sys; print(json.load(sys.stdin)['ns_per_link_step'])")
  echo "$s $(run "$old_bin" old) $(run "$new_bin" new)"
done | python3 -c "
import statistics as st, sys
rows = [list(map(float, l.split())) for l in sys.stdin]
per = 1e3 / (21840 * 618)  # µs -> ns per link-step of the paper case
sten = [r[0] for r in rows]; old = [r[1] * per for r in rows]; new = [r[2] * per for r in rows]
m = st.median
print(f'stencil {m(sten):.2f} ns/link-step; paper case: $commit {m(old):.2f}, this tree {m(new):.2f} ns/link-step')
print(f'this tree / stencil {m(n / s for n, s in zip(new, sten)):.2f} (rounds {min(n / s for n, s in zip(new, sten)):.2f}-{max(n / s for n, s in zip(new, sten)):.2f})')
print(f'$commit / this tree {m(o / n for o, n in zip(old, new)):.2f} (rounds {min(o / n for o, n in zip(old, new)):.2f}-{max(o / n for o, n in zip(old, new)):.2f})')
"
