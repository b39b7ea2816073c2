"""Peer for Kelpie's window change points: ruptures Window(model="l2").

Usage: perception_ruptures.py INPUT.csv WIDTH JUMP
Reads one signal per line (comma-separated numbers) and prints one JSON object:
{"indices": [k per line], "seconds": [fit+predict time per line]}, where
k = Window(width=WIDTH, model="l2", jump=JUMP).fit(signal).predict(n_bkps=1)[0].
"""
import json
import sys
import time

import numpy as np
import ruptures as rpt


def main():
    path, width, jump = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    indices, seconds = [], []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            signal = np.array([float(v) for v in line.split(",")])
            t0 = time.perf_counter()
            k = rpt.Window(width=width, model="l2", jump=jump).fit(signal).predict(n_bkps=1)[0]
            seconds.append(time.perf_counter() - t0)
            indices.append(int(k))
    json.dump({"indices": indices, "seconds": seconds}, sys.stdout)


if __name__ == "__main__":
    main()
