#!/usr/bin/env bash
# Reproduces the recogniser's figures in the README: renders the benchmark datasets, enrols them, runs
# objrec-eval and prints a summary table. Everything lands in out/bench/ (reports, predictions, plots).
#
#   bash scripts/benchmark.sh            # all runs (not timed end to end since the held-out sets were added)
#   bash scripts/benchmark.sh quick      # the 100-view benchmark with occlusion levels only (about 5 min)
#   bash scripts/benchmark.sh heldout    # the tuning sets and the held-out sets side by side only (not timed end
#                                        # to end; each held-out set takes 5-10 min at four occlusion levels)
#
# Tuned against held out: every threshold and weight of the recogniser was chosen on the tuning sets (objrec-datagen:
# the benchmark preset with stereo and turbid1-3 noise). The held-out sets share neither objects nor noise model with
# them: real meshes ray cast by objrec-scansim with a ToF or structured-light sensor (and ToF through water1-3), and
# real range scans queried leave-one-scan-out (objrec-realscans). The final table prints both, labelled.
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
#   benchmark-turbidN  tuning: the benchmark's objects and views, queries through turbid water (N = 1..3)
#   wide, wide-turbidN tuning: the same objects, views and queries from almost the whole sphere at 0.4-1.2 m
#   heldout*         held out: objrec-scansim presets heldout (ToF), heldout-structured, heldout-water1..3
#   heldout*-swap    held out, never used for a decision: the ToF and structured-light sensors with the roles
#                    swapped (another seed; four of the enrolled meshes are now the unknown objects, and the four
#                    unknown ones are enrolled), so that rejection is measured on other unknown shapes
#   heldout-vs-1000  held out: the heldout queries against its views plus benchmark-1000's (~1,100 views)
#   realscans-*      held out: real scans (Stanford bunny, Happy Buddha), each against views of the others, with
#                    the heldout preset's 12 objects as distractors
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

levels="0.1:0.2,0.2:0.3,0.3:0.4"
generate benchmark
enrol benchmark
evaluate benchmark benchmark benchmark --occlude "$levels" --evidence "$out/benchmark.ev.csv"
if [ "$mode" = all ] || [ "$mode" = heldout ]; then
  # Tuning sets beside the benchmark: its objects and views, queries through turbid water; the wide preset (the same
  # objects from almost the whole sphere at 0.4-1.2 m) with the same four noise levels.
  generate wide
  enrol wide
  evaluate wide wide wide --occlude "$levels" --evidence "$out/wide.ev.csv"
  for preset in benchmark wide; do
    for level in turbid1 turbid2 turbid3; do
      if [ ! -f "$out/$preset-$level/queries.csv" ]; then
        echo "== rendering $preset-$level"
        "$bin/tests/datagen/objrec-datagen" --preset "$preset" --noise "$level" --model-noise stereo \
          --out "$out/$preset-$level" --force --quiet
      fi
      evaluate "$preset-$level" "$preset-$level" "$preset" --occlude "$levels" --evidence "$out/$preset-$level.ev.csv"
    done
  done
  # Held-out sets: real meshes (Debian's libcgal-demo), ray cast with other sensor and water models.
  meshes="${OBJREC_MESHES:-$out/meshes}"
  bash tests/datagen/fetch-meshes.sh "$meshes" >/dev/null
  for preset in heldout heldout-structured heldout-water1 heldout-water2 heldout-water3; do
    if [ ! -f "$out/$preset/queries.csv" ]; then
      echo "== ray casting $preset"
      "$bin/tests/scansim/objrec-scansim" --preset "$preset" --meshes "$meshes" --out "$out/$preset" --force --quiet
    fi
    enrol "$preset"
    evaluate "$preset" "$preset" "$preset" --occlude "$levels" --evidence "$out/$preset.ev.csv"
  done
  # The same sensors with the objects' roles swapped: no setting was ever looked at on these.
  swap_objects=diplodocus,blobby,man,blade,bunny00,armadillo,mushroom,femur,turbine,pig,head,bones
  for preset in heldout heldout-structured; do
    if [ ! -f "$out/$preset-swap/queries.csv" ]; then
      echo "== ray casting $preset-swap"
      "$bin/tests/scansim/objrec-scansim" --preset "$preset" --meshes "$meshes" --out "$out/$preset-swap" --seed 7 \
        --objects "$swap_objects" --unknown bull,elk,knot1,cheese --force --quiet
    fi
    enrol "$preset-swap"
    evaluate "$preset-swap" "$preset-swap" "$preset-swap" --occlude "$levels" --evidence "$out/$preset-swap.ev.csv"
  done
  # The acceptance model refitted on the 8 tuning sets' evidence, and checked on the held-out sets' (it prints both;
  # nothing is written: `--write my.yaml` would).
  echo "== objrec-fit-acceptance: tuning sets -> held-out sets"
  tuning=(); for f in benchmark wide {benchmark,wide}-turbid{1,2,3}; do tuning+=(--evidence "$out/$f.ev.csv"); done
  heldout=(); for f in heldout heldout-structured heldout-water{1,2,3}; do heldout+=(--validate "$out/$f.ev.csv"); done
  "$bin/clients/src/eval/objrec-fit-acceptance" "${tuning[@]}" "${heldout[@]}" --unknown-rejection 0.97
  # ~1,100 views: the held-out views plus benchmark-1000's as distractors.
  generate benchmark-1000
  if [ ! -f "$out/heldout-1000.db" ]; then
    echo "== enrolling heldout-1000"
    "$bin/clients/objrec-enroll" --db "$out/heldout-1000.db" import --dataset "$out/heldout"
    "$bin/clients/objrec-enroll" --db "$out/heldout-1000.db" import --dataset "$out/benchmark-1000"
  fi
  evaluate heldout-vs-1000 heldout heldout-1000
  # Real scans, leave one scan out, with the held-out objects as distractors.
  for scans in "bunny stanford_bunny/bun.conf" "buddha stanford_happy_buddha/happyStandRight.conf"; do
    set -- $scans
    conf="$root/../shared/data/$2"
    [ -f "$conf" ] || { echo "== no $conf: realscans-$1 skipped"; continue; }
    folds="$out/realscans-$1"
    [ -d "$folds" ] || "$bin/tests/datagen/objrec-realscans" --conf "$conf" --object "$1" --range 0.6 \
      --distractors "$out/heldout" --out "$folds" >/dev/null
    for fold in "$folds"/*/; do
      name="$(basename "$fold")"
      [ -f "$folds/$name.db" ] || "$bin/clients/objrec-enroll" --db "$folds/$name.db" import --dataset "$fold" >/dev/null
      "$bin/clients/src/eval/objrec-eval" --db "$folds/$name.db" --dataset "$fold" --predictions "$folds/$name.csv" \
        --report "$folds/$name.json" --outcomes "$folds/$name.outcomes.csv" 2>/dev/null
    done
  done
fi
if [ "$mode" = all ]; then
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
# Tuned against held out, side by side: the same columns for every set, labelled.
print()
print(f"{'set':22} {'kind':8} {'level':10} {'identity':>8} {'right acc':>9} {'unk.rej':>7} {'pose e2e':>8} "
      f"{'RRE50':>6} {'p50 ms':>7} {'p95 ms':>7}")
sets = [("benchmark", "tuning"), ("benchmark-turbid1", "tuning"), ("benchmark-turbid2", "tuning"),
        ("benchmark-turbid3", "tuning"), ("wide", "tuning"), ("wide-turbid1", "tuning"), ("wide-turbid2", "tuning"),
        ("wide-turbid3", "tuning"), ("heldout", "held-out"), ("heldout-structured", "held-out"),
        ("heldout-water1", "held-out"), ("heldout-water2", "held-out"), ("heldout-water3", "held-out"),
        ("heldout-swap", "held-out"), ("heldout-structured-swap", "held-out"), ("heldout-vs-1000", "held-out")]
for run, kind in sets:
    path = os.path.join(out, run + ".json")
    if not os.path.exists(path):
        continue
    for lv in json.load(open(path))["levels"]:
        t, p, l = lv["at_threshold"], lv["pose"], lv["latency_ms"]
        rre = p["rre_deg"]["median"]
        print(f"{run:22} {kind:8} {lv['level']:10} {pct(lv['no_threshold']['identity_accuracy']):>8} {pct(t['tpr']):>9} "
              f"{pct(t['unknown_rejection_rate']):>7} {pct(p.get('end_to_end_rate')):>8} "
              f"{rre if rre is not None else float('nan'):6.2f} {l['p50']:7.1f} {l['p95']:7.1f}")
import csv, glob
for name in ("bunny", "buddha"):
    rows = []
    for f in sorted(glob.glob(os.path.join(out, f"realscans-{name}", "*.outcomes.csv"))):
        rows += [r for r in csv.DictReader(open(f)) if r["level"] == "none"]
    if rows:
        right = sum(r["outcome"] == "correct" for r in rows)
        pose = sum(r["pose_correct"] == "1" for r in rows)
        rre = sorted(float(r["rre_deg"]) for r in rows if r["rre_deg"])
        med = rre[len(rre) // 2] if rre else float("nan")
        print(f"realscans-{name:12} held-out leave-one-scan-out: {right}/{len(rows)} recognised, {pose}/{len(rows)} "
              f"poses correct, median RRE {med:.2f} deg (12 distractor objects)")
base, big = (os.path.join(out, f + ".json") for f in ("benchmark", "benchmark-vs-1000"))
if os.path.exists(base) and os.path.exists(big):
    a, b = (json.load(open(f))["levels"][0]["latency_ms"]["p50"] for f in (base, big))
    print(f"latency p50 against ~1,000 views / against ~100 views, same queries: {b / a:.2f}x")
small, large = (os.path.join(out, f + ".json") for f in ("heldout", "heldout-vs-1000"))
if os.path.exists(small) and os.path.exists(large):
    a, b = (json.load(open(f))["levels"][0] for f in (small, large))
    print(f"held out, ~1,100 views against 96: identity {100 * b['no_threshold']['identity_accuracy']:.1f} % vs "
          f"{100 * a['no_threshold']['identity_accuracy']:.1f} %, latency p50 {b['latency_ms']['p50'] / a['latency_ms']['p50']:.2f}x")
PY
echo "reports: $out/*.json, predictions: $out/*.csv, plots: $out/plots-*/"
