"""Whole-set figures of a bench run split in parts: python3 combine.py DIR..."""
import csv, re, statistics, sys
pairs=[]; samples=[]; runs=[]; sparse={}
for d in sys.argv[1:]:
    pairs += list(csv.DictReader(open(d+'/pairs.tsv'),delimiter='\t'))
    samples += [float(x['error']) for x in csv.DictReader(open(d+'/samples.tsv'),delimiter='\t')]
    runs += list(csv.DictReader(open(d+'/runs.tsv'),delimiter='\t'))
    for line in open(d+'/summary.md'):
        m=re.match(r'(.*): (\d+) matches, mean error ([0-9.]+), within 0.05 / 0.1 / 0.25: ([0-9.]+)% / ([0-9.]+)% / ([0-9.]+)%',line.strip())
        if m:
            sparse.setdefault(m.group(1),[]).append((int(m.group(2)),float(m.group(3)),float(m.group(4)),float(m.group(5)),float(m.group(6))))
f=lambda k: statistics.mean(float(x[k]) for x in pairs)
n=len(samples)
print(f"pairs {len(pairs)}: avg {f('mean'):.4f} / avg max {f('max'):.4f}; reflection allowed {f('reflected_mean'):.4f} / {f('reflected_max'):.4f}")
print("samples <= 0.05/0.1/0.25: " + " / ".join(f"{100*sum(e<=t for e in samples)/n:.1f}%" for t in (0.05,0.1,0.25)))
print(f"median seconds per pair {statistics.median(float(x['seconds']) for x in runs):.2f}")
for label, parts in sparse.items():
    tot=sum(p[0] for p in parts)
    w=lambda i: sum(p[0]*p[i] for p in parts)/tot
    print(f"{label}: {tot} matches, mean error {w(1):.4f}, within: {w(2):.1f}% / {w(3):.1f}% / {w(4):.1f}%")
