#!/usr/bin/python3
"""Exact check of the build's fan-crossing test (host/sweep/part_geometry.cpp), written apart
from it: in a binary-PLY part, list the pairs of triangles that share exactly one vertex v and
meet anywhere else, decided with exact rational arithmetic (orientation predicates on the
file's float coordinates; no tolerance). Slivers are skipped as the engine skips them.

    /usr/bin/python3 scripts/exact_fan_crossings.py PART.ply [MAX_LISTED]

Prints the first MAX_LISTED (default 4) crossing pairs and the count. 2026-12-18: 30 pairs in
automate_isaacgymenvs/00506 Part_0 and 10 in automate_isaacgymenvs/00700 Part_0 (coplanar
overlaps in flat caps), the two real parts only that test flags (tests/test_inside_ness.cpp).
Pure Python (Debian's python3, no numpy): a few seconds per part.
"""
import struct
import sys
from fractions import Fraction

PLY_TYPES = {'float': 'f', 'float32': 'f', 'double': 'd', 'float64': 'd', 'uchar': 'B', 'uint8': 'B',
             'char': 'b', 'int8': 'b', 'short': 'h', 'int16': 'h', 'ushort': 'H', 'uint16': 'H',
             'int': 'i', 'int32': 'i', 'uint': 'I', 'uint32': 'I'}


def load_binary_ply(path):
    data = open(path, 'rb').read()
    end = data.index(b'end_header\n') + len(b'end_header\n')
    header = data[:end].decode('ascii').split('\n')
    if not any(l.startswith('format binary_little_endian') for l in header):
        sys.exit(f'{path}: only binary little-endian PLY is read here')
    element, counts, vertex_props, face_prop = None, {}, [], None
    for line in header:
        w = line.split()
        if not w:
            continue
        if w[0] == 'element':
            element = w[1]
            counts[element] = int(w[2])
        elif w[0] == 'property' and element == 'vertex':
            vertex_props.append(PLY_TYPES[w[1]])
        elif w[0] == 'property' and element == 'face':
            face_prop = (PLY_TYPES[w[2]], PLY_TYPES[w[3]])
    vfmt = '<' + ''.join(vertex_props)
    off, verts, tris = end, [], []
    for _ in range(counts['vertex']):
        verts.append(struct.unpack_from(vfmt, data, off)[:3])
        off += struct.calcsize(vfmt)
    count_fmt, index_fmt = face_prop
    for _ in range(counts.get('face', 0)):
        (k,) = struct.unpack_from('<' + count_fmt, data, off)
        off += struct.calcsize(count_fmt)
        ids = struct.unpack_from('<' + index_fmt * k, data, off)
        off += struct.calcsize(index_fmt) * k
        tris.extend((ids[0], ids[j], ids[j + 1]) for j in range(1, k - 1))
    return verts, tris


def sub(a, b): return (a[0] - b[0], a[1] - b[1], a[2] - b[2])
def cross(a, b): return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
def dot(a, b): return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
def sign(x): return (x > 0) - (x < 0)
def orient3(a, b, c, d): return sign(dot(cross(sub(b, a), sub(c, a)), sub(d, a)))
def orient2(a, b, c): return sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def segments_meet_2d(p, q, r, s):
    d1, d2, d3, d4 = orient2(r, s, p), orient2(r, s, q), orient2(p, q, r), orient2(p, q, s)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return True
    def within(a, b, c): return all(min(a[i], b[i]) <= c[i] <= max(a[i], b[i]) for i in range(2))
    return ((d1 == 0 and within(r, s, p)) or (d2 == 0 and within(r, s, q)) or
            (d3 == 0 and within(p, q, r)) or (d4 == 0 and within(p, q, s)))


def point_in_triangle_2d(p, a, b, c):
    s = (orient2(a, b, p), orient2(b, c, p), orient2(c, a, p))
    return not (max(s) > 0 and min(s) < 0)


def segment_meets_triangle(p, q, a, b, c):
    """Closed segment pq against closed triangle abc, exactly."""
    sp, sq = orient3(a, b, c, p), orient3(a, b, c, q)
    if sp * sq > 0:
        return False
    if sp == 0 and sq == 0:  # in the triangle's plane: drop the normal's largest axis
        n = cross(sub(b, a), sub(c, a))
        drop = max(range(3), key=lambda i: abs(n[i]))
        P = lambda v: tuple(v[i] for i in range(3) if i != drop)
        p2, q2, a2, b2, c2 = P(p), P(q), P(a), P(b), P(c)
        return (point_in_triangle_2d(p2, a2, b2, c2) or point_in_triangle_2d(q2, a2, b2, c2) or
                segments_meet_2d(p2, q2, a2, b2) or segments_meet_2d(p2, q2, b2, c2) or
                segments_meet_2d(p2, q2, c2, a2))
    s = (orient3(p, q, a, b), orient3(p, q, b, c), orient3(p, q, c, a))
    return not (max(s) > 0 and min(s) < 0)


def is_sliver(verts, tri):  # the engine's test, in floating point as there
    a, b, c = (verts[i] for i in tri)
    e0, e1, e2 = sub(b, a), sub(c, b), sub(a, c)
    longest2 = max(dot(e0, e0), dot(e1, e1), dot(e2, e2))
    n = cross(e0, (-e2[0], -e2[1], -e2[2]))
    return not (dot(n, n) ** 0.5 > 1e-4 * longest2)


def main():
    path = sys.argv[1]
    listed = int(sys.argv[2]) if len(sys.argv) > 2 else 4
    verts, tris = load_binary_ply(path)
    exact = [tuple(Fraction(x) for x in v) for v in verts]
    fans = {}
    for t, tri in enumerate(tris):
        for i in set(tri):
            fans.setdefault(i, []).append(t)
    sliver = [is_sliver(verts, tri) for tri in tris]
    found = 0
    for v, fan in fans.items():
        for x in range(len(fan)):
            for y in range(x + 1, len(fan)):
                t, u = fan[x], fan[y]
                if len(set(tris[t]) & set(tris[u])) != 1 or sliver[t] or sliver[u]:
                    continue
                for s, o in ((t, u), (u, t)):
                    p, q = (exact[i] for i in tris[s] if i != v)
                    if segment_meets_triangle(p, q, *(exact[i] for i in tris[o])):
                        found += 1
                        if found <= listed:
                            print(f'vertex {v}: triangle {s} {tris[s]} (edge opposite it) meets triangle {o} {tris[o]}')
                        break
    print(f'{path}: {found} pairs of triangles sharing one vertex meet elsewhere')


if __name__ == '__main__':
    main()
