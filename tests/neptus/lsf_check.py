"""Independent check of a Kelpie mission log: parse an LSF log (Data.lsf or Data.lsf.gz) with
imcpy (DUNE's own C++ codec) and print, as JSON, how many messages of each type it holds and the
sidescan pings' shapes. Exits non-zero if imcpy cannot parse the log.

usage: lsf_check.py PATH
"""

import json
import sys

import imcpy
from imcpy.lsf import LSFReader


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: lsf_check.py PATH/Data.lsf.gz")
    path = sys.argv[1]
    counts = {}
    first = None
    sonar = []
    positions = []
    with LSFReader(path, use_index=False, save_index=False) as reader:
        for msg in reader.read_message():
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
