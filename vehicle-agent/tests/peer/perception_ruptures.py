"""Peer for Kelpie's window change points: ruptures Window(model="l2").

Usage: perception_ruptures.py INPUT.csv WIDTH JUMP
Reads one signal per line (comma-separated numbers) and prints one JSON object:
{"indices": [k per line], "seconds": [best fit+predict time per line]}, where
k = Window(width=WIDTH, model="l2", jump=JUMP).fit(signal).predict(n_bkps=1)[0].
"""
import json
import os
import sys
import time

# One BLAS/OpenMP thread: on a small loaded machine a thread pool per call makes the peer tens of
# times slower, which would flatter Kelpie's ratio. Timings are the best of REPEATS after a warm-up.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
REPEATS = 3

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
            rpt.Window(width=width, model="l2", jump=jump).fit(signal).predict(n_bkps=1)  # warm-up
            dt = float("inf")
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                k = rpt.Window(width=width, model="l2", jump=jump).fit(signal).predict(n_bkps=1)[0]
                dt = min(dt, time.perf_counter() - t0)
            seconds.append(dt)
            indices.append(int(k))
    json.dump({"indices": indices, "seconds": seconds}, sys.stdout)


if __name__ == "__main__":
    main()
