"""Independent check of a Kelpie mission log: frame an LSF log (Data.lsf or Data.lsf.gz) by its
headers and parse every record with imcpy (DUNE's own C++ codec) and print, as JSON, how many messages of each type it holds and the
sidescan pings' shapes. Exits non-zero if imcpy cannot parse the log.

usage: lsf_check.py PATH
"""

import gzip
import json
import struct
import sys

import imcpy

HEADER_LEN = 20
FOOTER_LEN = 2


def records(data):
    """Every serialized packet of an LSF stream, framed by each header's size field."""
    at = 0
    while at < len(data):
        if len(data) - at < HEADER_LEN:
            raise ValueError("truncated header at byte %d" % at)
        sync, = struct.unpack_from("<H", data, at)
        fmt = "<H" if sync == 0xFE54 else ">H"
        size, = struct.unpack_from(fmt, data, at + 4)
        total = HEADER_LEN + size + FOOTER_LEN
        if at + total > len(data):
            raise ValueError("record at byte %d cut short" % at)
        yield data[at:at + total]
        at += total


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: lsf_check.py PATH/Data.lsf.gz")
    path = sys.argv[1]
    counts = {}
    first = None
    sonar = []
    positions = []
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rb") as f:
        data = f.read()
    for raw in records(data):
        msg = imcpy.Packet.deserialize(raw)
        if msg is None:
            sys.exit("imcpy could not deserialize a record")
        name = type(msg).__name__
        counts[name] = counts.get(name, 0) + 1
        if first is None:
            first = name
        if isinstance(msg, imcpy.SonarData):
            sonar.append({
                "type": int(msg.type),
                "frequency": int(msg.frequency),
                "max_range": int(msg.max_range),
                "bits_per_point": int(msg.bits_per_point),
                "samples": len(bytes(msg.data)),
            })
        elif isinstance(msg, imcpy.EstimatedState):
            positions.append([msg.lat, msg.lon, msg.depth, msg.x, msg.y, msg.z])
    json.dump({"first": first, "counts": counts, "sonar": sonar[:5],
               "positions": positions[:3] + positions[-3:]}, sys.stdout)


if __name__ == "__main__":
    main()
