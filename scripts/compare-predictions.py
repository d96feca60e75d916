#!/usr/bin/env python3
"""Compares two objrec-eval --predictions CSVs of the same dataset, old then new: every column but latency_ms must
match row for row (the differing rows are printed). Per occlusion level (the id's @ suffix) it prints the median
and the total of new over old latency per query, and both p50 and p95. Exit status 1 when any row differs.

  python3 scripts/compare-predictions.py old.csv new.csv
"""
import csv, sys, statistics, collections
def load(p):
    with open(p) as f:
        r = csv.DictReader(f)
        return r.fieldnames, list(r)
fo, old = load(sys.argv[1]); fn, new = load(sys.argv[2])
assert fo == fn, (fo, fn)
cols = [c for c in fo if not c.endswith('_ms')]
assert len(old) == len(new), 'different row counts'
diff = 0
lat = collections.defaultdict(dict)  # level -> id -> (old, new)
for a, b in zip(old, new):
    assert a['id'] == b['id'], (a['id'], b['id'])
    if any(a[c] != b[c] for c in cols):
        diff += 1
        print('DIFF', a['id'], {c: (a[c], b[c]) for c in cols if a[c] != b[c]})
    level = a['id'].split('@')[1] if '@' in a['id'] else 'none'
    lat[level][a['id']] = (float(a['latency_ms']), float(b['latency_ms']))
print(f'{len(old)} rows, {diff} differ in {",".join(cols)}')
for level, d in lat.items():
    o = [v[0] for v in d.values()]; n = [v[1] for v in d.values()]
    r = [v[1] / v[0] for v in d.values()]
    print(f'{level:12s} {len(d)} queries: median ratio {statistics.median(r):.3f}, total ratio {sum(n)/sum(o):.3f}, '
          f'p50 old / new {statistics.median(o):.1f} / {statistics.median(n):.1f} ms, '
          f'p95 old / new {statistics.quantiles(o, n=20)[18]:.1f} / {statistics.quantiles(n, n=20)[18]:.1f} ms')
sys.exit(1 if diff else 0)
