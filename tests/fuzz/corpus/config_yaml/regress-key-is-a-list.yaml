recognition:
  threads: 1
  preprocess:
    ? [cluster_tolerance, 2]
    : 0.02
  ? {a: 1}
  : 2
