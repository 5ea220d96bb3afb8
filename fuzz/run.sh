#!/bin/bash
# Runs every libFuzzer harness (or those named) for SECONDS each, from the seeds, and writes
# BUILD/fuzz/stats.txt: "harness executions seconds corpus_units findings".
# Usage: fuzz/run.sh BUILD SECONDS [JOBS [HARNESS...]]   (JOBS harnesses at a time, default 1)
# Seeds: fuzz/corpus/<harness>/ (small, checked in), the shipped scenes and experiments, the
# golden files of tests/core/data, and BUILD/fuzz/seeds/<harness>/ generated once here by
# make_seeds and from a one-frame render and one smoke-sweep cell of this build. The growing
# corpus is BUILD/fuzz/corpus/<harness>/; a finding is written to BUILD/fuzz/findings/<harness>/.
set -eu
BUILD=$(cd "$1" && pwd)
SECONDS_EACH=$2
JOBS=${3:-1}
shift 2; [ $# -gt 0 ] && shift
SRC=$(cd "$(dirname "$0")/.." && pwd)
HARNESSES=${*:-"calib_json cell_json dataset_json exr experiment_yaml gltf ply png scene_yaml sequence_json"}
F=$BUILD/fuzz
SEEDS=$F/seeds

if [ ! -f "$SEEDS/.done" ]; then
  echo "fuzz: generating seeds into $SEEDS"
  rm -rf "$SEEDS" "$F/render" "$F/smoke"
  mkdir -p "$SEEDS"
  # Seeds from this build's own render and sweep cell when the aquatof binary is built.
  rendered=""
  if [ -x "$BUILD/aquatof" ]; then
    "$BUILD/aquatof" render "$SRC/scenes/pool_wall.yaml" --out "$F/render" --frames 1 --ideal \
      --threads 2 > /dev/null
    rendered=$F/render
  fi
  "$F/make_seeds" "$SEEDS" "$SRC" $rendered
  mkdir -p "$SEEDS"/{calib_json,cell_json,dataset_json,experiment_yaml,scene_yaml,sequence_json}
  cp "$SRC"/tests/core/data/calib_v1_*.json "$SEEDS/calib_json/"
  cp "$SRC"/tests/core/data/dataset_v1_*.json "$SEEDS/dataset_json/"
  [ -n "$rendered" ] && cp "$rendered/dataset.json" "$SEEDS/dataset_json/rendered_v2.json"
  cp "$SRC"/tests/core/data/sequence_v1.json "$SEEDS/sequence_json/"
  for s in "$SRC"/scenes/*.yaml; do cp "$s" "$SEEDS/scene_yaml/scenes_$(basename "$s")"; done
  for s in "$SRC"/experiments/scenes/*.yaml; do
    cp "$s" "$SEEDS/scene_yaml/experiments_scenes_$(basename "$s")"
  done
  cp "$SRC"/experiments/*.yaml "$SEEDS/experiment_yaml/"
  # One finished cell of the smoke experiment: the cell.json the cell_json harness reads.
  if [ -n "$rendered" ]; then
    "$BUILD/aquatof" sweep "$SRC/experiments/smoke.yaml" --cell 0 --out "$F/smoke" --threads 2 \
      > /dev/null
    cp "$F/smoke/cells/cell_0000/cell.json" "$SEEDS/cell_json/smoke_cell_0000.json"
  fi
  rm -rf "$F/render" "$F/smoke"
  [ -n "$rendered" ] && touch "$SEEDS/.done"
fi

run_one() {
  h=$1
  mkdir -p "$F/corpus/$h" "$F/findings/$h" "$F/logs" "$SEEDS/$h"
  extra=""
  [ -d "$SRC/fuzz/corpus/$h" ] && extra="$SRC/fuzz/corpus/$h"
  log=$F/logs/$h.log
  # -timeout: a parse that takes 20 s is a hang; -rss_limit_mb: 2.5 GB is unbounded memory.
  "$F/${h}_fuzz" -max_total_time="$SECONDS_EACH" -timeout=20 -rss_limit_mb=2560 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$F/findings/$h/" \
    "$F/corpus/$h" "$SEEDS/$h" $extra > "$log" 2>&1 || true
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  units=$(ls "$F/corpus/$h" | wc -l)
  # crash-, leak-, timeout- and oom- inputs are findings; slow-unit- ones (> 10 s) are noted only.
  found=$(ls "$F/findings/$h" | grep -c -v "^slow-unit-" || true)
  echo "$h ${execs:-0} $SECONDS_EACH $units $found"
}

# JOBS harnesses at a time; stats.txt lists them in the order given.
mkdir -p "$F/stats"
running=0
for h in $HARNESSES; do
  run_one "$h" > "$F/stats/$h" &
  running=$((running + 1))
  if [ "$running" -ge "$JOBS" ]; then wait -n; running=$((running - 1)); fi
done
wait
echo "# harness executions seconds corpus_units findings" > "$F/stats.txt"
for h in $HARNESSES; do cat "$F/stats/$h"; done >> "$F/stats.txt"
cat "$F/stats.txt"
# Any finding fails the run.
! awk '!/^#/ && $5 > 0 {bad = 1} END {exit !bad}' "$F/stats.txt"
