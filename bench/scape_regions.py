"""Mean error per body region of the SCAPE pairs of a `shapematch bench` run.

Reads OUT/pairs.tsv and OUT/samples.tsv of `shapematch bench --set scape`
and assigns every evaluated sample to the body region of its nearest
SCAPE landmark (Dijkstra on the edge graph of mesh000, whose numbering all
SCAPE poses share): right leg, left leg, torso, right arm, left arm, head.
Prints, for every pair whose mean error is above --above, its mean error,
the error with reflection allowed and the mean per region.

Usage:
    python3 bench/scape_regions.py OUT SCAPE_DIR [--above 0.1]

SCAPE_DIR is `../shared/scb/Data/SCAPE`.
"""
import argparse
import collections
import heapq
import math

parser = argparse.ArgumentParser()
parser.add_argument('out')
parser.add_argument('scape')
parser.add_argument('--above', type=float, default=0.1)
args = parser.parse_args()

REGIONS = {
    'right leg': [0, 2, 4, 6], 'left leg': [1, 3, 5, 7],
    'torso': [8, 9, 10, 21, 22, 24, 25, 26, 34, 35],
    'right arm': [11, 13, 15, 17, 19], 'left arm': [12, 14, 16, 18, 20],
    'head': [23, 27, 28, 29, 30, 31, 32, 33],
}
region_of = {i: name for name, ids in REGIONS.items() for i in ids}


def read_off(path):
    with open(path) as f:
        assert f.readline().strip() == 'OFF'
        nv, nf, _ = map(int, f.readline().split())
        vertices = [tuple(map(float, f.readline().split()[:3])) for _ in range(nv)]
        faces = [tuple(map(int, f.readline().split()[1:4])) for _ in range(nf)]
    return vertices, faces


vertices, faces = read_off(args.scape + '/Meshes/mesh000.off')
adjacency = [dict() for _ in vertices]
for a, b, c in faces:
    for u, v in ((a, b), (b, c), (c, a)):
        d = math.dist(vertices[u], vertices[v])
        adjacency[u][v] = d
        adjacency[v][u] = d
landmarks = [int(line.split()[0]) for line in open(args.scape + '/Corrs/1.pid') if line.strip()]
# Multi-source Dijkstra: the nearest landmark of every vertex.
distance = [math.inf] * len(vertices)
nearest = [None] * len(vertices)
heap = []
for k, v in enumerate(landmarks):
    distance[v], nearest[v] = 0.0, k
    heap.append((0.0, v))
heapq.heapify(heap)
while heap:
    d, u = heapq.heappop(heap)
    if d > distance[u]:
        continue
    for w, length in adjacency[u].items():
        if d + length < distance[w]:
            distance[w], nearest[w] = d + length, nearest[u]
            heapq.heappush(heap, (d + length, w))

pairs = {}
for line in list(open(args.out + '/pairs.tsv'))[1:]:
    x = line.split('\t')
    pairs[(x[0], x[1])] = (float(x[3]), float(x[5]))
errors = collections.defaultdict(lambda: collections.defaultdict(list))
for line in list(open(args.out + '/samples.tsv'))[1:]:
    source, target, _, vertex, error = line.split('\t')
    errors[(source, target)][region_of[nearest[int(vertex)]]].append(float(error))

print('| pair | mean | reflection allowed | ' + ' | '.join(REGIONS) + ' |')
print('|---|---:|---:|' + '---:|' * len(REGIONS))
for (source, target), (mean, reflected) in sorted(pairs.items(), key=lambda kv: -kv[1][0]):
    if mean > args.above:
        by_region = errors[(source, target)]
        cells = ' | '.join('%.2f' % (sum(by_region[r]) / len(by_region[r])) for r in REGIONS)
        print(f'| {source} -> {target} | {mean:.3f} | {reflected:.3f} | {cells} |')
