#!/usr/bin/env bash
# The main job on a fresh machine: installs the packages, builds, creates the demo model database from the
# bundled demo objects (rendered by objrec-datagen), and recognises the demo queries, printing one JSON result
# per query (out/demo/results.jsonl) and a summary table. Everything lands in out/demo/.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
bash scripts/build.sh

bin="$root/build"
demo="$root/out/demo"
mkdir -p "$demo"
if [ ! -f "$demo/dataset/queries.csv" ]; then
  echo "== rendering the demo objects and queries"
  "$bin/tests/datagen/objrec-datagen" --preset demo --out "$demo/dataset" --force --quiet
fi
echo "== enrolling the demo objects into $demo/models.db"
"$bin/clients/objrec-enroll" --db "$demo/models.db" import --dataset "$demo/dataset"
"$bin/clients/objrec-enroll" --db "$demo/models.db" list

echo "== recognising the demo queries (offline, the same library call the service makes)"
shopt -s nullglob
queries=("$demo"/dataset/queries/*.pcd)
"$bin/clients/objrec-recognize" --db "$demo/models.db" --csv "$demo/predictions.csv" "${queries[@]}" > "$demo/results.jsonl"
echo "one JSON result per query in $demo/results.jsonl; the first one:"
head -n 1 "$demo/results.jsonl"

echo "== summary (true object vs recognised, from queries.csv and $demo/predictions.csv)"
python3 - "$demo/dataset/queries.csv" "$demo/predictions.csv" <<'PY'
import csv, sys, collections
truth = collections.defaultdict(list)
for r in csv.DictReader(open(sys.argv[1])):
    truth[r["id"]].append(r["object"])
found = collections.defaultdict(list)
for r in csv.DictReader(open(sys.argv[2])):
    found[r["id"]].append((r["object"], float(r["score"] or 0), float(r["latency_ms"] or 0)))
right = total = 0
print(f"{'query':8} {'true':28} {'recognised':40} {'ms':>6}")
for q in sorted(truth):
    t = sorted(truth[q]); f = sorted(o for o, _, _ in found[q] if o != "unknown") or ["unknown"]
    want = sorted(o for o in t if o != "unknown") or ["unknown"]
    ok = want == f
    right += ok; total += 1
    ms = max([l for _, _, l in found[q]] or [0])
    print(f"{q:8} {','.join(t):28} {','.join(f):40} {ms:6.0f} {'ok' if ok else 'MISS'}")
print(f"{right} of {total} queries answered exactly right")
PY
