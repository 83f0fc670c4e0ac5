#!/usr/bin/env python3
"""An independent LAS 1.4 reader, written from the ASPRS LAS 1.4 R15 specification with the standard library
only, so that Sieve's own reader is not the only judge of the LAS files Sieve writes.

Usage: las14_reader.py FILE.las  ->  one JSON object: version, point format, counts, the WKT record, the class
histogram, the extra-bytes fields and per field the sum of its values, the mean of the scaled coordinates, and
whether every point lies inside the header's bounds.
"""
import json
import struct
import sys

EXTRA_TYPES = {1: "B", 2: "b", 3: "H", 4: "h", 5: "I", 6: "i", 7: "Q", 8: "q", 9: "f", 10: "d"}


def main(path):
    data = open(path, "rb").read()
    if data[0:4] != b"LASF":
        raise SystemExit(path + ": no LASF signature")
    global_encoding, = struct.unpack_from("<H", data, 6)
    major, minor = data[24], data[25]
    header_size, offset_to_points, vlr_count = struct.unpack_from("<HII", data, 94)
    point_format, record_length, legacy_count = struct.unpack_from("<BHI", data, 104)
    scale = struct.unpack_from("<3d", data, 131)
    offset = struct.unpack_from("<3d", data, 155)
    max_x, min_x, max_y, min_y, max_z, min_z = struct.unpack_from("<6d", data, 179)
    count, = struct.unpack_from("<Q", data, 247)
    # Variable-length records (54-byte headers) between the header and the points.
    at = header_size
    wkt = None
    extras = []
    for _ in range(vlr_count):
        user_id = data[at + 2:at + 18].split(b"\0")[0].decode("ascii")
        record_id, length = struct.unpack_from("<HH", data, at + 18)
        body = data[at + 54:at + 54 + length]
        if user_id == "LASF_Projection" and record_id == 2112:
            wkt = body.split(b"\0")[0].decode("utf-8")
        if user_id == "LASF_Spec" and record_id == 4:
            for k in range(0, len(body), 192):
                data_type = body[k + 2]
                name = body[k + 4:k + 36].split(b"\0")[0].decode("ascii")
                extras.append((name, EXTRA_TYPES[data_type]))
        at += 54 + length
    base = {6: 30, 7: 36, 8: 38}[point_format]
    classes = {}
    sums = {name: 0 for name, _ in extras}
    mean = [0.0, 0.0, 0.0]
    inside = True
    eps = [s / 2 for s in scale]
    for i in range(count):
        p = offset_to_points + i * record_length
        xi, yi, zi = struct.unpack_from("<3i", data, p)
        x, y, z = (xi * scale[0] + offset[0], yi * scale[1] + offset[1], zi * scale[2] + offset[2])
        mean[0] += x
        mean[1] += y
        mean[2] += z
        inside = inside and min_x - eps[0] <= x <= max_x + eps[0] and min_y - eps[1] <= y <= max_y + eps[1] \
            and min_z - eps[2] <= z <= max_z + eps[2]
        code = data[p + 16]
        classes[code] = classes.get(code, 0) + 1
        q = p + base
        for name, fmt in extras:
            value, = struct.unpack_from("<" + fmt, data, q)
            sums[name] += value
            q += struct.calcsize("<" + fmt)
    print(json.dumps({
        "version": "%d.%d" % (major, minor), "point_format": point_format, "record_length": record_length,
        "legacy_count": legacy_count, "count": count, "wkt_bit": bool(global_encoding & 0x10), "wkt": wkt,
        "classes": {str(k): v for k, v in sorted(classes.items())}, "extras": [n for n, _ in extras],
        "sums": sums, "mean": [m / count if count else 0 for m in mean], "inside_bounds": inside}, sort_keys=True))


if __name__ == "__main__":
    main(sys.argv[1])
