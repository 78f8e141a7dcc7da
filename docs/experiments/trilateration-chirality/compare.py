"""Per-run table of `shapematch bench` outputs against a baseline run.

    python3 compare.py BASELINE DIR...

For each DIR (a `--out` folder of `shapematch bench`): pairs, the sparse
matches within 0.1 (plain, flips allowed, through the dense map with flips
allowed; `runs.tsv`), the dense map's average / average maximum error
(`pairs.tsv`) and the pairs whose dense mean error changed by more than
0.05 against BASELINE (the pairs of DIR only are compared).
"""
import csv
import statistics
import sys


def load(folder):
    def read(name):
        with open(f"{folder}/{name}") as f:
            return {(x["source"], x["target"]): x for x in csv.DictReader(f, delimiter="\t")}
    return read("runs.tsv"), read("pairs.tsv")


_, base_pairs = load(sys.argv[1])
print("| run | pairs | sparse <= 0.1 | flips allowed | through the dense map | dense avg / avg max | changed by more than 0.05 |")
print("|---|---:|---:|---:|---:|---:|---|")
for folder in sys.argv[2:]:
    runs, pairs = load(folder)
    keys = [k for k in runs if k in pairs]
    pct = lambda key: 100 * statistics.mean(float(runs[k][key]) for k in keys)
    dense = lambda key: statistics.mean(float(pairs[k][key]) for k in keys)
    changed = [
        f"{s} -> {t} {float(base_pairs[(s, t)]['mean']):.3f} -> {float(pairs[(s, t)]['mean']):.3f}"
        for (s, t) in keys
        if abs(float(base_pairs[(s, t)]["mean"]) - float(pairs[(s, t)]["mean"])) > 0.05
    ]
    print(
        f"| {folder} | {len(keys)} | {pct('sparse_within_0.1'):.1f}% "
        f"| {pct('sparse_within_0.1_flips_allowed'):.1f}% "
        f"| {pct('refined_within_0.1_flips_allowed'):.1f}% "
        f"| {dense('mean'):.3f} / {dense('max'):.3f} | {'; '.join(changed)} |"
    )
