#!/usr/bin/env python3
"""Writes a small seed corpus for the point-cloud reader fuzzers: fuzz/make_corpus.py OUTDIR.

One folder per format (ply las pcd xyz) with a few valid files of different layouts, so the
fuzzer starts from inputs that reach deep into each parser. Nothing here is committed as binary.
"""
import os
import struct
import sys


def ply(encoding, faces=False, double=False):
    fmt = {"ascii": None, "binary_little_endian": "<", "binary_big_endian": ">"}[encoding]
    ct = "double" if double else "float"
    head = ["ply", f"format {encoding} 1.0", "comment seed", "element vertex 3",
            f"property {ct} x", f"property {ct} y", f"property {ct} z",
            "property uchar red", "property uchar green", "property uchar blue",
            "property ushort intensity", "property list uchar float extra"]
    if faces:
        head += ["element face 2", "property list uchar int vertex_indices", "property int set_id"]
    head += ["element junk 1", "property short a", "end_header"]
    text = ("\n".join(head) + "\n").encode()
    pts = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.5), (0.0, 1.0, 1e5)]
    if fmt is None:
        body = "".join(f"{x} {y} {z} 255 0 7 1000 2 0.5 0.25\n" for x, y, z in pts)
        if faces:
            body += "3 0 1 2 9\n4 0 1 2 0 3\n"
        body += "5\n"
        return text + body.encode()
    c = "d" if double else "f"
    body = b"".join(struct.pack(fmt + 3 * c + "BBBH" + "B2f", x, y, z, 255, 0, 7, 1000, 2, 0.5, 0.25)
                    for x, y, z in pts)
    if faces:
        body += struct.pack(fmt + "B3ii", 3, 0, 1, 2, 9) + struct.pack(fmt + "B4ii", 4, 0, 1, 2, 0, 3)
    body += struct.pack(fmt + "h", 5)
    return text + body


def las(point_format, minor):
    sizes = {0: 20, 1: 28, 2: 26, 3: 34, 6: 30, 7: 36, 8: 38}
    header_size = 375 if minor >= 4 else 227
    extra = struct.pack("<2xBB32s4x", 9, 0, b"curvature") + bytes(192 - 40)
    vlr = struct.pack("<H16sHH32s", 0, b"LASF_Spec", 4, len(extra), b"extra bytes") + extra
    record = sizes[point_format] + 4
    offset = header_size + len(vlr)
    n = 3
    h = bytearray(header_size)
    h[0:4] = b"LASF"
    h[24], h[25] = 1, minor
    struct.pack_into("<HIIBHI", h, 94, header_size, offset, 1, point_format, record,
                     n if point_format < 6 else 0)
    struct.pack_into("<3d3d", h, 131, 0.001, 0.001, 0.001, 500000.0, 4000000.0, 0.0)
    struct.pack_into("<6d", h, 179, 500001.0, 500000.0, 4000001.0, 4000000.0, 1.0, 0.0)
    if minor >= 4:
        struct.pack_into("<Q", h, 247, n)
    pts = b""
    for i in range(n):
        p = bytearray(record)
        struct.pack_into("<iiiH", p, 0, i * 500, i * 300, i * 100, 1000 + i)
        if point_format < 6:
            p[14], p[15] = 0x09, 2 + i
        else:
            p[14], p[16] = 0x11, 40 + i
            struct.pack_into("<d", p, 22, 1.5 * i)
        if point_format in (2, 3, 7, 8):
            rgb = {2: 20, 3: 28, 7: 30, 8: 30}[point_format]
            struct.pack_into("<3H", p, rgb, 65535, 257 * i, 0)
        struct.pack_into("<f", p, sizes[point_format], 0.125 * i)
        pts += bytes(p)
    return bytes(h) + vlr + pts


def pcd(data):
    head = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb label hist _\nSIZE 4 4 4 4 2 1 1\n"
            "TYPE F F F U U U U\nCOUNT 1 1 1 1 1 3 1\nWIDTH 2\nHEIGHT 1\n"
            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA " + data + "\n").encode()
    pts = [(1.0, 2.0, 3.0, 0xFF8001, 7), (4.0, 5.0, 6.0, 0x0000FF, 9)]
    if data == "ascii":
        return head + b"".join(f"{x} {y} {z} {c} {l} 1 2 3 0\n".encode() for x, y, z, c, l in pts)
    rows = [struct.pack("<3fIH3BB", x, y, z, c, l, 1, 2, 3, 0) for x, y, z, c, l in pts]
    if data == "binary":
        return head + b"".join(rows)
    # binary_compressed: columns, as LZF literal runs of at most 32 bytes.
    widths = [4, 4, 4, 4, 2, 3, 1]
    cols, at = b"", 0
    for w in widths:
        cols += b"".join(r[at:at + w] for r in rows)
        at += w
    lzf = b"".join(bytes([len(cols[i:i + 32]) - 1]) + cols[i:i + 32] for i in range(0, len(cols), 32))
    return head + struct.pack("<II", len(lzf), len(cols)) + lzf


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "build-fuzz/corpus"
    seeds = {
        "ply": {f"{e}{'_mesh' if f else ''}{'_d' if d else ''}.ply": ply(e, f, d)
                for e in ("ascii", "binary_little_endian", "binary_big_endian")
                for f in (False, True) for d in (False, True)},
        "las": {f"v1{m}_f{p}.las": las(p, m) for p, m in ((0, 2), (3, 2), (1, 3), (6, 4), (8, 4))},
        "pcd": {f"{d}.pcd": pcd(d) for d in ("ascii", "binary", "binary_compressed")},
        "xyz": {"plain.xyz": b"1 2 3\n4 5 6\n", "header.csv": b"x,y,z,label\n1,2,3,4\n5,6,7,8\n",
                "cc.txt": b"//X;Y;Z;R;G;B\n1;2;3;4;5;6\n", "tabs.xyz": b"# c\n1\t2\t3\t0.5\n"},
    }
    for fmt, files in seeds.items():
        os.makedirs(os.path.join(out, fmt), exist_ok=True)
        for name, data in files.items():
            with open(os.path.join(out, fmt, name), "wb") as f:
                f.write(data)
    print(f"make_corpus: {sum(len(f) for f in seeds.values())} seeds in {out}")


if __name__ == "__main__":
    main()
