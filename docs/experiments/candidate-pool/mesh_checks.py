"""For each OFF mesh given: vertex and face counts, the number of directed
edges not matched by exactly one opposite edge (0: consistently oriented
and closed), the number of connected components, the Euler characteristic
and the signed volume (positive: faces oriented outwards).

Usage: python3 mesh_checks.py ../shared/scb/Data/watertight_shrec07/Meshes/{41..60}.off
"""
import collections
import sys


def load_off(path):
    toks = open(path).read().split()
    i = 1 if toks[0].upper() == 'OFF' else 0
    nv, nf = int(toks[i]), int(toks[i + 1])
    i += 3
    vertices = [tuple(map(float, toks[i + 3 * k:i + 3 * k + 3])) for k in range(nv)]
    i += 3 * nv
    faces = []
    for _ in range(nf):
        n = int(toks[i])
        faces.append(tuple(map(int, toks[i + 1:i + 1 + n])))
        i += 1 + n
    return vertices, faces


for path in sys.argv[1:]:
    V, F = load_off(path)
    directed = collections.Counter()
    for f in F:
        for k in range(3):
            directed[(f[k], f[(k + 1) % 3])] += 1
    unmatched = sum(1 for e, c in directed.items() if c > 1 or (e[1], e[0]) not in directed)
    parent = list(range(len(V)))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for f in F:
        for k in range(3):
            a, b = find(f[k]), find(f[(k + 1) % 3])
            if a != b:
                parent[a] = b
    components = len({find(v) for v in range(len(V))})
    edges = len({tuple(sorted(e)) for e in directed})
    volume = 0.0
    for f in F:
        a, b, c = V[f[0]], V[f[1]], V[f[2]]
        volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                   + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6
    print(f'{path}: {len(V)} vertices, {len(F)} faces, {unmatched} unmatched directed edges, '
          f'{components} component(s), Euler characteristic {len(V) - edges + len(F)}, '
          f'signed volume {volume:+.4g}')
