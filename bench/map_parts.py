"""The parts a dense map cuts the source into (the tear repair's view).

Reads the two meshes (OFF) and a map (`--out-map` of `shapematch match`:
one 0-based target vertex per source vertex) and cuts every source edge
whose two images lie more than JUMP sqrt(area) + 3 times the edge's own
normalised length apart (Euclidean), as `shape_corr::repair_tears` does.
Prints the connected parts that are left, largest first: their share of the
area (vertex area, a third of each incident triangle), vertex count and
centroid, and the centroid of their images.

Usage:
    python3 bench/map_parts.py SOURCE.off TARGET.off MAP.txt [--jump 0.1]

Pure Python (no NumPy); a few seconds for 50,000 vertices.
"""
import argparse
import math


def load_off(path):
    with open(path) as f:
        tokens = f.read().split()
    if tokens[0] != 'OFF':
        raise SystemExit(f'{path}: not an OFF file')
    nv, nf = int(tokens[1]), int(tokens[2])
    i = 4
    vertices = [tuple(float(x) for x in tokens[i + 3 * k:i + 3 * k + 3]) for k in range(nv)]
    i += 3 * nv
    faces = []
    for _ in range(nf):
        n = int(tokens[i])
        faces.append(tuple(int(x) for x in tokens[i + 1:i + 1 + n]))
        i += 1 + n
    return vertices, faces


def distance(p, q):
    return math.sqrt(sum((a - b) ** 2 for a, b in zip(p, q)))


def triangle_area(p, q, r):
    u = [q[i] - p[i] for i in range(3)]
    v = [r[i] - p[i] for i in range(3)]
    c = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    return 0.5 * math.sqrt(sum(x * x for x in c))


def vertex_areas(vertices, faces):
    area = [0.0] * len(vertices)
    for f in faces:
        a = triangle_area(*(vertices[v] for v in f[:3]))
        for v in f[:3]:
            area[v] += a / 3
    return area


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('source')
    parser.add_argument('target')
    parser.add_argument('map')
    parser.add_argument('--jump', type=float, default=0.1)
    args = parser.parse_args()
    sv, sf = load_off(args.source)
    tv, tf = load_off(args.target)
    with open(args.map) as f:
        image = [int(line) for line in f if line.strip()]
    if len(image) != len(sv):
        raise SystemExit(f'{args.map}: {len(image)} lines for {len(sv)} source vertices')
    s_area, t_area = vertex_areas(sv, sf), vertex_areas(tv, tf)
    s_unit, t_unit = math.sqrt(sum(s_area)), math.sqrt(sum(t_area))
    parent = list(range(len(sv)))

    def root(v):
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    torn = 0
    for f in sf:
        for a, b in zip(f, f[1:] + f[:1]):
            apart = distance(tv[image[a]], tv[image[b]]) / t_unit
            if apart <= args.jump + 3 * distance(sv[a], sv[b]) / s_unit:
                parent[root(a)] = root(b)
            else:
                torn += 1
    parts = {}
    for v in range(len(sv)):
        parts.setdefault(root(v), []).append(v)
    total = sum(s_area)
    rows = sorted(parts.values(), key=lambda p: -sum(s_area[v] for v in p))
    print(f'{len(rows)} parts, {torn} torn edge sides (jump {args.jump})')
    for part in rows:
        share = sum(s_area[v] for v in part) / total
        centre = [sum(sv[v][i] for v in part) / len(part) for i in range(3)]
        mapped = [sum(tv[image[v]][i] for v in part) / len(part) for i in range(3)]
        print(f'  area {share:.4f}  vertices {len(part):6d}  centroid '
              + ' '.join(f'{x:.3f}' for x in centre) + '  image centroid '
              + ' '.join(f'{x:.3f}' for x in mapped))


if __name__ == '__main__':
    main()
