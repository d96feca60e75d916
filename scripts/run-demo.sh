#!/usr/bin/env bash
# The main job on a fresh machine: installs the packages, builds, creates the demo model database from the
# bundled demo objects (rendered by objrec-datagen), starts objrec-service on it (SQLite, DDS on loopback,
# domain $OBJREC_DEMO_DOMAIN or 17) and sends it the demo queries with objrec-recognize, printing one JSON result
# per query (out/demo/results.jsonl) and a summary table. Everything lands in out/demo/.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
if [ -z "${OBJREC_NO_BUILD:-}" ]; then  # OBJREC_NO_BUILD=1: use the existing build/
  bash scripts/setup.sh
  bash scripts/build.sh
fi

bin="$root/build"
demo="$root/out/demo"
domain="${OBJREC_DEMO_DOMAIN:-17}"
mkdir -p "$demo"
if [ ! -f "$demo/dataset/queries.csv" ]; then
  echo "== rendering the demo objects and queries"
  "$bin/tests/datagen/objrec-datagen" --preset demo --out "$demo/dataset" --force --quiet
fi
echo "== enrolling the demo objects into $demo/models.db"
"$bin/clients/objrec-enroll" --db "$demo/models.db" import --dataset "$demo/dataset"
"$bin/clients/objrec-enroll" --db "$demo/models.db" list

echo "== starting objrec-service on the demo database (DDS domain $domain, loopback only)"
"$bin/service/dds/objrec-service" --db "$demo/models.db" --domain "$domain" --interface lo --workers 2 \
  2> "$demo/service.log" &
service_pid=$!
trap 'kill -TERM $service_pid 2>/dev/null; wait $service_pid 2>/dev/null || true' EXIT
for _ in $(seq 1 60); do  # until the service answers (it loads the models first)
  if "$bin/clients/objrec-enroll" --service --domain "$domain" --interface lo --timeout-ms 1000 list \
       > "$demo/catalogue.txt" 2>/dev/null; then break; fi
  kill -0 $service_pid 2>/dev/null || { echo "objrec-service exited; see $demo/service.log" >&2; exit 1; }
  sleep 0.5
done
echo "the service's catalogue:"
cat "$demo/catalogue.txt"

echo "== sending the demo queries to the service (objrec-recognize over DDS)"
shopt -s nullglob
queries=("$demo"/dataset/queries/*.pcd)
"$bin/clients/objrec-recognize" --domain "$domain" --interface lo --timeout-ms 10000 \
  --csv "$demo/predictions.csv" "${queries[@]}" > "$demo/results.jsonl"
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
