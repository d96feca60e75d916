#!/usr/bin/env bash
# Reproduces the recogniser's figures in the README: renders the benchmark datasets, enrols them, runs
# objrec-eval and prints a summary table. Everything lands in out/bench/ (reports, predictions, plots).
#
#   bash scripts/benchmark.sh            # all runs (about 20-30 min on 2 cores)
#   bash scripts/benchmark.sh quick      # the 100-view benchmark with occlusion levels only (about 5 min)
#
# Runs (each an objrec-eval report in out/bench/<run>.json):
#   benchmark        12 objects x 8 views, 400 isolated queries (60 of 4 unknown look-alikes), plus occluded
#                    copies at the seed's levels 10-20 %, 20-30 %, 30-40 % (Table IV)
#   exhaustive       the same queries, shortlist on and off, to show what the shortlist costs
#   benchmark-vs-1000  the same queries against a ~1,000-view database (the benchmark's objects plus 116 others,
#                    many of them dimension variants of the same shapes): the latency ratio to 'benchmark'
#   benchmark-1000   that database's own 500 queries
#   scenes           40 table-top scenes of 2-4 objects (plane removal and clustering)
#   near-confusers   60 queries of a held-out cup, which sensor noise makes a copy of the can or the mug
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
mode="${1:-all}"
[ -n "${OBJREC_NO_BUILD:-}" ] || bash scripts/build.sh   # OBJREC_NO_BUILD=1: use the existing build/
bin="$root/build"
out="$root/out/bench"
mkdir -p "$out"

generate() {  # preset
  if [ ! -f "$out/$1/queries.csv" ]; then
    echo "== rendering preset $1"
    "$bin/tests/datagen/objrec-datagen" --preset "$1" --out "$out/$1" --force --quiet
  fi
}
enrol() {  # preset -> out/bench/<preset>.db
  if [ ! -f "$out/$1.db" ]; then
    echo "== enrolling $1"
    "$bin/clients/objrec-enroll" --db "$out/$1.db" import --dataset "$out/$1"
  fi
}
evaluate() {  # run dataset db [objrec-eval options...]
  local run="$1" dataset="$2" db="$3"
  shift 3
  echo "== objrec-eval: $run"
  "$bin/clients/src/eval/objrec-eval" --db "$out/$db.db" --dataset "$out/$dataset" \
    --predictions "$out/$run.csv" --report "$out/$run.json" --plots "$out/plots-$run" "$@"
}

generate benchmark
enrol benchmark
evaluate benchmark benchmark benchmark --occlude 0.1:0.2,0.2:0.3,0.3:0.4
if [ "$mode" != quick ]; then
  evaluate exhaustive benchmark benchmark --compare-exhaustive
  generate benchmark-1000
  enrol benchmark-1000
  evaluate benchmark-vs-1000 benchmark benchmark-1000
  evaluate benchmark-1000 benchmark-1000 benchmark-1000
  generate scenes
  enrol scenes
  evaluate scenes scenes scenes
  generate near-confusers
  enrol near-confusers
  evaluate near-confusers near-confusers near-confusers
fi

python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
def pct(v): return "   n/a" if v is None else f"{100 * v:5.1f}%"
print(f"{'run':18} {'level':10} {'queries':>7} {'views':>5} {'identity':>8} {'TPR':>6} {'unk.rej':>7} {'f.rej':>6} "
      f"{'pose ok':>7} {'RRE50':>6} {'RTE50mm':>7} {'p50 ms':>7} {'p95 ms':>7} {'shortl.':>7}")
for run in ["benchmark", "exhaustive", "benchmark-vs-1000", "benchmark-1000", "scenes", "near-confusers"]:
    path = os.path.join(out, run + ".json")
    if not os.path.exists(path):
        continue
    r = json.load(open(path))
    views = r["settings"].get("enrolled_views", "")
    for lv in r["levels"]:
        c, t, p, l = lv["counts"], lv["at_threshold"], lv["pose"], lv["latency_ms"]
        rre, rte = p["rre_deg"]["median"], p["rte_m"]["median"]
        print(f"{run:18} {lv['level']:10} {c['queries']:7d} {views!s:>5} {pct(lv['no_threshold']['identity_accuracy']):>8} "
              f"{pct(t['tpr']):>6} {pct(t['unknown_rejection_rate']):>7} {pct(t['false_rejection_rate']):>6} "
              f"{pct(p['share_correct']):>7} {rre if rre is not None else float('nan'):6.2f} "
              f"{1000 * rte if rte is not None else float('nan'):7.2f} {l['p50']:7.1f} {l['p95']:7.1f} "
              f"{pct(lv['shortlist']['recall']):>7}")
    if "compare_exhaustive" in r:
        print("   shortlist vs exhaustive (report key compare_exhaustive):")
        print("   " + json.dumps(r["compare_exhaustive"])[:1500])
base, big = (os.path.join(out, f + ".json") for f in ("benchmark", "benchmark-vs-1000"))
if os.path.exists(base) and os.path.exists(big):
    a, b = (json.load(open(f))["levels"][0]["latency_ms"]["p50"] for f in (base, big))
    print(f"latency p50 against ~1,000 views / against ~100 views, same queries: {b / a:.2f}x")
PY
echo "reports: $out/*.json, predictions: $out/*.csv, plots: $out/plots-*/"
