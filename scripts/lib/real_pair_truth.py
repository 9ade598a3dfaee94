"""Verified inliers of a two-image COLMAP database against the ground truth of an opencv-doc pair.

Used by scripts/bench-match-real. Usage:
  real_pair_truth.py DB NAME IMAGE_A IMAGE_B DATA_DIR TOOL SECONDS
NAME graf: homography H1to3p.xml maps IMAGE_A to IMAGE_B; aloe: rectified pair, aloeGT.png the
disparity of IMAGE_A (full-size pixels, 0 = unknown); anything else: counts only. Prints one line.
"""
import array
import re
import sqlite3
import struct
import sys
import zlib

TOL_PX = 2.0


def read_grey_png(path):
    """8-bit greyscale, non-interlaced PNG -> (width, height, bytes of rows)."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise SystemExit(f"{path}: not a PNG")
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or colour != 0 or interlace != 0:
                raise SystemExit(f"{path}: only 8-bit greyscale non-interlaced PNGs are read")
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    rows, prev = [], bytearray(width)
    for y in range(height):
        f = raw[y * (width + 1)]
        line = bytearray(raw[y * (width + 1) + 1:(y + 1) * (width + 1)])
        for x in range(width):
            a = line[x - 1] if x else 0
            b = prev[x]
            c = prev[x - 1] if x else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return width, height, rows


def read_homography(path):
    text = open(path).read()
    values = [float(v) for v in re.search(r"<data>(.*?)</data>", text, re.S).group(1).split()]
    return [values[0:3], values[3:6], values[6:9]]


def keypoints(db, image_id):
    rows, cols, blob = db.execute("SELECT rows, cols, data FROM keypoints WHERE image_id = ?", (image_id,)).fetchone()
    a = array.array("f")
    a.frombytes(blob)
    # COLMAP's convention: the centre of the top-left pixel is (0.5, 0.5); the truths here use
    # (0, 0) for it (OpenCV's and the Oxford set's).
    return [(a[r * cols] - 0.5, a[r * cols + 1] - 0.5) for r in range(rows)]


def main():
    db_path, name, image_a, image_b, data_dir, tool, seconds = sys.argv[1:8]
    db = sqlite3.connect(db_path)
    ids = {n: i for i, n in db.execute("SELECT image_id, name FROM images")}
    ia, ib = ids[image_a], ids[image_b]
    ka, kb = keypoints(db, ia), keypoints(db, ib)
    lo, hi = min(ia, ib), max(ia, ib)
    row = db.execute("SELECT rows, cols, data FROM two_view_geometries WHERE pair_id = ?",
                     (lo * 2147483647 + hi,)).fetchone()
    matches = []
    if row and row[0] > 0:
        m = array.array("I")
        m.frombytes(row[2])
        matches = [(m[2 * r], m[2 * r + 1]) for r in range(row[0])]
        if lo != ia:
            matches = [(j, i) for i, j in matches]
    checked = good = 0
    if name == "graf":
        h = read_homography(f"{data_dir}/H1to3p.xml")
        for i, j in matches:
            x, y = ka[i]
            w = h[2][0] * x + h[2][1] * y + h[2][2]
            u = (h[0][0] * x + h[0][1] * y + h[0][2]) / w
            v = (h[1][0] * x + h[1][1] * y + h[1][2]) / w
            checked += 1
            good += (u - kb[j][0]) ** 2 + (v - kb[j][1]) ** 2 <= TOL_PX ** 2
    elif name == "aloe":
        width, height, gt = read_grey_png(f"{data_dir}/aloeGT.png")
        for i, j in matches:
            x, y = ka[i]
            xi, yi = int(round(x)), int(round(y))
            if not (0 <= xi < width and 0 <= yi < height) or gt[yi][xi] == 0:
                continue
            checked += 1
            good += abs(y - kb[j][1]) <= TOL_PX and abs((x - kb[j][0]) - gt[yi][xi]) <= TOL_PX
    share = f"{100.0 * good / checked:.2f} % of {checked} checked within {TOL_PX:g} px" if checked else "no truth"
    print(f"{name:7s} {tool:7s} keypoints {len(ka):6d} / {len(kb):6d}  inliers {len(matches):6d}  "
          f"true {good:6d} ({share})  {float(seconds):6.2f} s")


main()
