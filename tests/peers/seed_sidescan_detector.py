"""The seed system's per-ping sidescan detector (SAM, smarc_perception cpd_detector), run with
ruptures exactly as SAM ran it, on the vendored real waterfall: the peer Kelpie's detector is judged
against. Reads a PNG or CSV waterfall; writes only to stdout.

Per side, index 0 nearest the vehicle (port columns reversed), with ruptures Window(model="l2") and
ruptures' defaults SAM kept (min_size 2, jump 5: every breakpoint falls on a multiple of 5 from its
search range's start; --jump 1 shows what a finer grid would find):
  seabed (SAM's "nadir"): ping[100:], width 100, 1 breakpoint -> its index.
  rope: ping[40:seabed], width 4, 1 breakpoint k; region [k-1, k+1); ratio = region mean over the
        mean of (the 50 samples before k-1, the samples k+2 .. k+50); a rope when ratio >= 1.55;
        reported at k-1 (SAM's 'pos').
  buoy: ping[40:seabed], width 19, 2 breakpoints b0 < b1; 9.5 <= b1-b0 <= 38; region [b0, b1);
        the same surroundings and 1.55 test; reported as b0, b1.
A ping whose search range is too short for ruptures gets no detection (SAM would have raised). An
empty surrounding window gives a NaN ratio, which SAM's "ratio < 1.55: reject" test lets through;
so does this peer (reported as nan).

ruptures takes about 2 s a ping on the shared machine, so --engine numpy (the default) computes the
same Window scores with numpy (each cost is ruptures' own var x length, the peak search is the same
scipy argrelmax and the same sort) and --check N runs both on N pings and fails on any difference.

    .venv/bin/python tests/peers/seed_sidescan_detector.py [--input PNG|CSV] [--rows A:B]
        [--format csv|json] [--engine numpy|ruptures] [--check N] > detections.csv

CSV columns: ping,side,seabed,rope,rope_ratio,buoy_start,buoy_end,buoy_ratio (empty: none).
"""

import argparse
import json
import os
import sys

import numpy as np
import ruptures as rpt
from numpy.lib.stride_tricks import sliding_window_view
from ruptures.utils import sanity_check
from scipy.signal import argrelmax

sys.path.insert(0, os.path.dirname(__file__))
import sss_data  # noqa: E402

RATIO = 1.55
BUOY_WIDTH = 19
SURROUNDING = 50
#: ruptures' default, which SAM's detector never changed.
JUMP = 5


ENGINE = "numpy"
MIN_SIZE = 2


def ruptures_bkps(x, width, n_bkps):
    """ruptures itself."""
    return rpt.Window(width=width, model="l2", jump=JUMP).fit(x).predict(n_bkps=n_bkps)


def numpy_bkps(x, width, n_bkps):
    """What ruptures.Window(width, "l2", min_size=2, jump=JUMP).fit(x).predict(n_bkps) returns,
    computed for all windows at once."""
    n = x.shape[0]
    if not sanity_check(n_samples=n, n_bkps=n_bkps, jump=JUMP, min_size=MIN_SIZE):
        raise rpt.exceptions.BadSegmentationParameters
    w = 2 * (width // 2)
    h = w // 2
    inds = np.arange(n, step=JUMP)
    inds = inds[(inds >= h) & (inds < n - h)]
    if inds.size:
        whole = sliding_window_view(x, w)[inds - h].var(axis=1) * w
        halves = sliding_window_view(x, h)
        score = whole - (halves[inds - h].var(axis=1) * h + halves[inds].var(axis=1) * h)
    else:
        score = np.array([])
    bkps = [n]
    order = max(max(w, 2 * MIN_SIZE) // (2 * JUMP), 1)
    peaks = argrelmax(score, order=order, mode="wrap")[0]
    if peaks.size == 0:
        return bkps
    ranked = [k for _, k in sorted(zip(np.take(score, peaks), np.take(inds, peaks)))]
    while ranked and len(bkps) - 1 < n_bkps:
        bkps.append(ranked.pop())
        bkps.sort()
    return [int(b) for b in bkps]


def window_bkps(signal, start, end, width, n_bkps):
    """ruptures Window breakpoints of signal[start:end], as indices into signal (the last one,
    ruptures' end marker, included), or None when ruptures refuses the segment."""
    x = signal[start:end]
    try:
        if ENGINE == "ruptures":
            bkps = ruptures_bkps(x, width, n_bkps)
        else:
            bkps = numpy_bkps(x, width, n_bkps)
        return [b + start for b in bkps]
    except (rpt.exceptions.BadSegmentationParameters, ValueError):
        return None


def region_ratio(ping, a, b):
    """Mean of ping[a:b] over the mean of its surroundings, as SAM computed it (NaN when a window
    is empty)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        region = np.mean(ping[a:b]) if b > a else np.nan
        before = ping[max(a - SURROUNDING, 0):a]
        after = ping[b + 1:min(b + SURROUNDING, ping.shape[0])]
        mb = np.mean(before) if before.size else np.nan
        ma = np.mean(after) if after.size else np.nan
        return float(region / ((mb + ma) / 2))


def accepted(ratio):
    """SAM's test: reject when ratio < 1.55 (so NaN passes)."""
    return not ratio < RATIO


def detect(ping):
    """One side of one ping (index 0 nearest the vehicle) -> dict of seabed, rope, buoy."""
    out = {"seabed": None, "rope": None, "rope_ratio": None,
           "buoy_start": None, "buoy_end": None, "buoy_ratio": None}
    bk = window_bkps(ping, 100, ping.shape[0], 100, 1)
    if bk is None:
        return out
    seabed = bk[0]
    out["seabed"] = int(seabed)
    bk = window_bkps(ping, 40, seabed, 4, 1)
    if bk is not None:
        a, b = bk[0] - 1, bk[0] + 1
        ratio = region_ratio(ping, a, b)
        if accepted(ratio):
            out["rope"], out["rope_ratio"] = int(a), round(ratio, 4)
    bk = window_bkps(ping, 40, seabed, BUOY_WIDTH, 2)
    if bk is not None and len(bk) >= 3:
        b0, b1 = bk[0], bk[1]
        if BUOY_WIDTH * 0.5 <= b1 - b0 <= BUOY_WIDTH * 2:
            ratio = region_ratio(ping, b0, b1)
            if accepted(ratio):
                out["buoy_start"], out["buoy_end"], out["buoy_ratio"] = (
                    int(b0), int(b1), round(ratio, 4))
    return out


def run(waterfall, first_row=0):
    port, stbd = sss_data.sides(waterfall)
    for i in range(waterfall.shape[0]):
        for side, img in (("port", port), ("stbd", stbd)):
            d = detect(img[i])
            d.update(ping=first_row + i, side=side)
            yield d


COLUMNS = ["ping", "side", "seabed", "rope", "rope_ratio", "buoy_start", "buoy_end", "buoy_ratio"]


def check(waterfall, n, first):
    """Runs both engines on n pings spread over the waterfall; exits 1 on any difference."""
    global ENGINE
    rows = np.unique(np.linspace(0, waterfall.shape[0] - 1, n).astype(int))
    port, stbd = sss_data.sides(waterfall)
    bad = 0
    for i in rows:
        for side, img in (("port", port), ("stbd", stbd)):
            ENGINE = "ruptures"
            a = detect(img[i])
            ENGINE = "numpy"
            b = detect(img[i])
            if a != b:
                bad += 1
                sys.stderr.write(f"ping {first + i} {side}: ruptures {a} numpy {b}\n")
    sys.stderr.write(f"checked {len(rows)} pings x 2 sides against ruptures: {bad} differ\n")
    sys.exit(1 if bad else 0)


def main():
    global JUMP, ENGINE
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--input", default=sss_data.PNG, help="waterfall PNG or CSV (default: the PNG)")
    ap.add_argument("--rows", default=None, help="A:B, only these rows (PNG row numbers kept)")
    ap.add_argument("--first-row", type=int, default=None,
                    help="row number of the input's first ping (default 0; 4352 for the CSV)")
    ap.add_argument("--format", choices=["csv", "json"], default="csv")
    ap.add_argument("--jump", type=int, default=JUMP,
                    help="ruptures' jump (default 5, as SAM ran it)")
    ap.add_argument("--engine", choices=["numpy", "ruptures"], default="numpy")
    ap.add_argument("--check", type=int, metavar="N", help="compare both engines on N pings")
    args = ap.parse_args()
    JUMP, ENGINE = args.jump, args.engine
    w = sss_data.load_waterfall(args.input)
    first = args.first_row
    if first is None:
        first = sss_data.CSV_FIRST_ROW if args.input.endswith(".csv") else 0
    if args.rows:
        a, b = (int(x) for x in args.rows.split(":"))
        w, first = w[a:b], first + a
    if args.check:
        check(w, args.check, first)
    rows = run(w, first)
    if args.format == "json":
        json.dump(list(rows), sys.stdout)
        sys.stdout.write("\n")
        return
    sys.stdout.write(",".join(COLUMNS) + "\n")
    for d in rows:
        sys.stdout.write(",".join("" if d[c] is None else str(d[c]) for c in COLUMNS) + "\n")


if __name__ == "__main__":
    main()
