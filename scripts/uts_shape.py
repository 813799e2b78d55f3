#!/usr/bin/env python3
"""Where a UTS's triangle count goes against eq. (19) (docs/stream.md "Measured"): reads the PLY of
`ptp prepare --dump-uts X.ply` and the summary of `--json X.json`, and prints the histograms of
every edge and of each triangle's longest edge over L_max, and the ratio UTS / eq. (19) split into
a size factor (the triangles' longest edges short of L_max: the equilateral count at each
triangle's own longest edge, over eq. 19's) and a shape factor (the triangles not equilateral: the
rest). Pure Python (no NumPy): about 10 s per 10^6 triangles.
Usage: scripts/uts_shape.py X.ply X.json"""
import json
import math
import struct
import sys


def read_ply(path):
    with open(path, "rb") as f:
        header = b""
        while not header.endswith(b"end_header\n"):
            line = f.readline()
            if not line:
                sys.exit("%s: no PLY header end" % path)
            header += line
        h = header.decode()
        if "binary_little_endian" not in h or "property double x" not in h:
            sys.exit("%s: not the binary PLY of ptp --dump-uts" % path)
        nv = int(h.split("element vertex ")[1].split()[0])
        nf = int(h.split("element face ")[1].split()[0])
        v = struct.unpack("<%dd" % (3 * nv), f.read(24 * nv))
        raw = f.read(13 * nf)
        if len(raw) != 13 * nf:
            sys.exit("%s: truncated face list" % path)
        faces = [struct.unpack_from("<3i", raw, 13 * i + 1) for i in range(nf)]
    return v, faces


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    v, faces = read_ply(sys.argv[1])
    u = json.load(open(sys.argv[2]))["uts"]
    l_max, eq19 = u["l_max"], u["n_t_eq19"]
    bins = [0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0 + 1e-9]
    h_all, h_long = [0] * len(bins), [0] * len(bins)
    eq_own = 0.0  # sum of (longest / L_max)^2: the area of equilateral triangles at each one's longest edge, in eq. 19's units
    for a, b, c in faces:
        pa, pb, pc = v[3 * a:3 * a + 3], v[3 * b:3 * b + 3], v[3 * c:3 * c + 3]
        e = [math.dist(pa, pb) / l_max, math.dist(pb, pc) / l_max, math.dist(pc, pa) / l_max]
        for x in e:
            h_all[next(i for i, t in enumerate(bins) if x < t) if x < bins[-1] else -1] += 1
        m = max(e)
        h_long[next(i for i, t in enumerate(bins) if m < t) if m < bins[-1] else -1] += 1
        eq_own += m * m
    n = len(faces)
    ratio = n / eq19
    size = n / eq_own  # n over the area of equilateral triangles at their own longest edges (eq. 19 units)
    labels = ["<0.5", "0.5-0.6", "0.6-0.7", "0.7-0.8", "0.8-0.9", "0.9-0.95", "0.95-1"]
    print("triangles %d, eq. (19) %.4g, ratio %.3f" % (n, eq19, ratio))
    print("every edge / L_max:   " + ", ".join("%s %.1f%%" % (l, 100.0 * c / (3 * n)) for l, c in zip(labels, h_all)))
    print("longest edge / L_max: " + ", ".join("%s %.1f%%" % (l, 100.0 * c / n) for l, c in zip(labels, h_long)))
    print("size factor (longest edges short of L_max) %.3f x shape factor (not equilateral) %.3f" % (size, ratio / size))


if __name__ == "__main__":
    main()
