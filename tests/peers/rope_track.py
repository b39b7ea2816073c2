"""Traces the rope ping by ping through the hand-marked visible stretches (rope-track.csv), and
renders review crops with the trace drawn beside the rope. Never changes rope-visibility.csv.

The knots below were placed by eye on contrast-stretched crops; the tracker only refines them:
the best path through the 5 (pings) x 3 (samples) box-smoothed image, moving at most STEP samples a
ping, never farther than WINDOW samples from the knots' linear interpolation.

    .venv/bin/python tests/peers/rope_track.py --write          # rope-track.csv, near/far check
    .venv/bin/python tests/peers/rope_track.py --render DIR     # review PNGs of every stretch
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import sss_data  # noqa: E402

WINDOW = 12

#: (side, first, last, step, knots) for every visible stretch of rope-visibility.csv.
KNOTS = [
    ("port", 395, 1150, 2, [(395, 148), (440, 115), (485, 85), (505, 78), (600, 72), (700, 74),
                            (800, 72), (900, 66), (1000, 62), (1100, 58), (1150, 50)]),
    ("port", 1898, 2560, 2, [(1898, 57), (1960, 45), (2020, 33), (2050, 36), (2100, 44),
                             (2150, 49), (2250, 50), (2400, 49), (2550, 48), (2560, 47)]),
    ("port", 2581, 2610, 4, [(2581, 45), (2590, 62), (2600, 88), (2610, 100)]),
    ("stbd", 2835, 2930, 2, [(2835, 196), (2880, 198), (2930, 194)]),
    ("stbd", 3177, 3240, 2, [(3177, 146), (3240, 140)]),
    ("stbd", 3262, 3340, 2, [(3262, 134), (3340, 121)]),
    ("stbd", 3568, 3705, 2, [(3568, 58), (3600, 54), (3650, 58), (3705, 60)]),
]


def trace(side_img, first, last, step, knots):
    """The ridge path: one sample index per ping first..=last."""
    smooth = sss_data.box_smooth(side_img, 5, 3)
    pings = np.arange(first, last + 1)
    guess = np.interp(pings, [k[0] for k in knots], [k[1] for k in knots])
    n, width = len(pings), side_img.shape[1]
    score = np.full((n, width), -np.inf)
    back = np.zeros((n, width), dtype=int)
    lo = np.clip(np.round(guess).astype(int) - WINDOW, 0, width - 1)
    hi = np.clip(np.round(guess).astype(int) + WINDOW, 0, width - 1)
    score[0, lo[0]:hi[0] + 1] = smooth[pings[0], lo[0]:hi[0] + 1]
    for k in range(1, n):
        for s in range(lo[k], hi[k] + 1):
            a, b = max(s - step, 0), min(s + step, width - 1)
            j = a + int(np.argmax(score[k - 1, a:b + 1]))
            score[k, s] = score[k - 1, j] + smooth[pings[k], s]
            back[k, s] = j
    s = int(np.argmax(score[-1]))
    path = [s]
    for k in range(n - 1, 0, -1):
        s = back[k, s]
        path.append(s)
    return list(zip(pings.tolist(), path[::-1]))


def all_traces():
    port, stbd = sss_data.sides(sss_data.load_waterfall())
    out = []
    for side, first, last, step, knots in KNOTS:
        img = port if side == "port" else stbd
        out.append((side, first, last, trace(img, first, last, step, knots)))
    return out


def write(path):
    traces = all_traces()
    stretches = [s for s in sss_data.rope_stretches() if s["rope"] == "visible"]
    with open(path, "w") as f:
        f.write("# The rope's sample (from nadir, index 0 nearest the vehicle) in every ping of the\n")
        f.write("# visible stretches of rope-visibility.csv, traced by tests/peers/rope_track.py\n")
        f.write("# from knots placed by eye and checked by eye on review crops. Written, not edited.\n")
        f.write("side,ping,sample\n")
        for side, _, _, tr in traces:
            for ping, sample in tr:
                f.write(f"{side},{ping},{sample}\n")
    for (side, first, last, tr), s in zip(traces, stretches):
        samples = [p for _, p in tr]
        same = (s["side"], s["first_ping"], s["last_ping"]) == (side, first, last)
        band = (min(samples), max(samples))
        ok = same and band == (s.get("near_sample"), s.get("far_sample"))
        print(f"{side} {first}-{last}: samples {band[0]}-{band[1]}"
              f"{'' if ok else '  <- rope-visibility.csv says otherwise'}")


def render(outdir):
    from PIL import Image, ImageDraw

    os.makedirs(outdir, exist_ok=True)
    port, stbd = sss_data.sides(sss_data.load_waterfall())
    for side, first, last, tr in all_traces():
        img = port if side == "port" else stbd
        r0, r1 = max(first - 20, 0), min(last + 21, img.shape[0])
        crop = img[r0:r1, :200]
        lo, hi = np.percentile(crop[:, 15:], [2, 99.7])
        g = np.clip((crop - lo) / max(hi - lo, 1) * 255, 0, 255).astype(np.uint8)
        scale = 3
        im = Image.fromarray(g).resize((200 * scale, (r1 - r0) * scale), Image.NEAREST).convert("RGB")
        d = ImageDraw.Draw(im)
        for ping, sample in tr[::2]:
            y = (ping - r0) * scale + 1
            for off in (-6, 6):
                d.point(((sample + off) * scale + 1, y), fill=(255, 0, 0))
        name = os.path.join(outdir, f"rope-{side}-{first}-{last}.png")
        im.save(name)
        print(name)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--write", action="store_true", help="write rope-track.csv")
    ap.add_argument("--render", metavar="DIR", help="write review crops to DIR")
    args = ap.parse_args()
    if args.write:
        write(os.path.join(sss_data.FARM, "rope-track.csv"))
    if args.render:
        render(args.render)
    if not args.write and not args.render:
        ap.print_help()


if __name__ == "__main__":
    main()
