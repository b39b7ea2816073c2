"""Loads the vendored real sidescan (testdata/sidescan/sam-algae-farm) as per-side arrays.

Index 0 of every side is the sample nearest the vehicle (port columns reversed), as SAM's detector
wants them. Reads only the vendored files; writes nothing.
"""

import csv
import os

import numpy as np

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))
FARM = os.path.join(ROOT, "testdata", "sidescan", "sam-algae-farm")
PNG = os.path.join(FARM, "pings-rows3000-7607.png")
CSV = os.path.join(FARM, "pings-last256.csv")
#: The CSV's pings are the PNG's last 256 rows (checked: mean |difference| 3.9 grey levels).
CSV_FIRST_ROW = 4352
SIDE_SAMPLES = 1000


def load_waterfall(path=PNG):
    """The waterfall as a (pings, 2000) uint8 array, from a PNG (Pillow) or a CSV of integers."""
    if path.endswith(".csv"):
        return np.loadtxt(path, delimiter=",", dtype=np.int64).clip(0, 255).astype(np.uint8)
    from PIL import Image

    with Image.open(path) as im:
        if im.mode != "L":
            raise ValueError(f"{path}: expected 8-bit greyscale (mode L), got {im.mode}")
        return np.asarray(im, dtype=np.uint8).copy()


def sides(waterfall):
    """(port, starboard), each (pings, 1000) float64 with index 0 at nadir."""
    if waterfall.shape[1] != 2 * SIDE_SAMPLES:
        raise ValueError(f"expected 2000 columns, got {waterfall.shape[1]}")
    w = waterfall.astype(np.float64)
    return w[:, SIDE_SAMPLES - 1 :: -1].copy(), w[:, SIDE_SAMPLES:].copy()


def read_comment_csv(path):
    """Rows of a CSV whose '#' lines are comments, as dicts."""
    with open(path, newline="") as f:
        lines = [line for line in f if not line.lstrip().startswith("#") and line.strip()]
    return list(csv.DictReader(lines))


def rope_stretches(path=os.path.join(FARM, "rope-visibility.csv")):
    """The hand-marked stretches: dicts with side, first_ping, last_ping, rope ('visible' or
    'not_visible'), near_sample, far_sample (visible stretches only)."""
    out = []
    for r in read_comment_csv(path):
        s = {
            "side": r["side"],
            "first_ping": int(r["first_ping"]),
            "last_ping": int(r["last_ping"]),
            "rope": r["rope"],
        }
        if r.get("near_sample"):
            s["near_sample"] = int(r["near_sample"])
            s["far_sample"] = int(r["far_sample"])
        out.append(s)
    for side in ("port", "stbd"):
        mine = sorted((s for s in out if s["side"] == side), key=lambda s: s["first_ping"])
        for a, b in zip(mine, mine[1:]):
            if a["last_ping"] >= b["first_ping"]:
                raise ValueError(f"{path}: {side} stretches {a} and {b} overlap")
    return out


def rope_track(path=os.path.join(FARM, "rope-track.csv")):
    """{(side, ping): sample} of the rope in the visible stretches."""
    return {
        (r["side"], int(r["ping"])): int(r["sample"]) for r in read_comment_csv(path)
    }


def buoys(path):
    """Buoys as (ping, side, samples_from_nadir) tuples."""
    return [
        (int(r["ping"]), r["side"], int(r["samples_from_nadir"])) for r in read_comment_csv(path)
    ]


# --- The seabed reference -------------------------------------------------------------------------
# Not hand-marked ping by ping: a traced line, checked by eye. For each side, the path through the
# waterfall (index >= 40, moving at most 4 samples a ping) that maximises, summed over all pings, the
# rise from the mean of the 15 samples before an index to the mean of the 40 after it (in the 3 x 5
# box-smoothed image): the seabed's first return, a step that stays up (a rope or buoy is too thin
# to raise a 40-sample mean). Drawn over the whole waterfall it follows the first return except in
# the stretches below, where the trace ran along other features or the seabed has no clear edge; they
# are left out, and so is every ping whose edge is weak (40-sample mean < 1.3 x the 15 before).
SEABED_EXCLUDED = {
    "port": [(0, 330), (2560, 2800)],
    "stbd": [(250, 520), (3330, 3760)],
}
SEABED_MIN_RISE = 1.3


def box_smooth(img, rows, cols):
    """Mean over a rows x cols box (edges repeat the border sample)."""
    pad = np.pad(img, ((rows // 2, rows // 2), (cols // 2, cols // 2)), mode="edge")
    c = np.cumsum(np.cumsum(pad, axis=0), axis=1)
    c = np.pad(c, ((1, 0), (1, 0)))
    h, w = img.shape
    s = c[rows:rows + h, cols:cols + w] - c[:h, cols:cols + w] - c[rows:rows + h, :w] + c[:h, :w]
    return s / (rows * cols)


def seabed_trace(img, lo=40, hi=950, before_n=15, after_n=40, step=4):
    """The traced first-return index of every ping of one side (see above)."""
    sm = box_smooth(img, 3, 5)
    c = np.cumsum(np.pad(sm, ((0, 0), (1, 0))), axis=1)
    s = np.arange(lo, hi)
    edge = (c[:, s + after_n] - c[:, s]) / after_n - (c[:, s] - c[:, s - before_n]) / before_n
    n, m = edge.shape
    score = edge[0].copy()
    back = np.zeros((n, m), dtype=np.int32)
    idx = np.arange(m)
    for k in range(1, n):
        best = np.full(m, -np.inf)
        arg = np.zeros(m, dtype=np.int32)
        for d in range(-step, step + 1):
            shifted = np.full(m, -np.inf)
            if d > 0:
                shifted[d:] = score[:m - d]
            elif d < 0:
                shifted[:d] = score[-d:]
            else:
                shifted = score
            better = shifted > best
            best[better] = shifted[better]
            arg[better] = (idx - d)[better]
        score = best + edge[k]
        back[k] = arg
    j = int(np.argmax(score))
    path = [j]
    for k in range(n - 1, 0, -1):
        j = back[k, j]
        path.append(j)
    return np.array(path[::-1]) + lo


def seabed_reference(port, stbd):
    """{side: array of the reference seabed index per ping, -1 where there is none}."""
    out = {}
    for side, img in (("port", port), ("stbd", stbd)):
        path = seabed_trace(img)
        rise = np.array([
            img[i, p:p + 40].mean() / max(img[i, p - 15:p].mean(), 1.0) for i, p in enumerate(path)
        ])
        ok = rise >= SEABED_MIN_RISE
        for a, b in SEABED_EXCLUDED[side]:
            ok[a:b + 1] = False
        out[side] = np.where(ok, path, -1)
    return out
