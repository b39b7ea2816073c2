"""Scores per-ping sidescan detections (the seed detector's, or any detector writing the same CSV) on
the vendored real waterfall: seabed, rope recall and false ropes, buoys. Reads files; prints figures.

Ground truth (testdata/sidescan/sam-algae-farm, see its README):
  seabed  the traced first return (sss_data.seabed_reference), only where it is clear;
  rope    rope-visibility.csv (visible / not_visible stretches) and rope-track.csv (the rope's sample
          in every visible ping);
  buoys   buoys.csv (the recording author's) and buoys-checked.csv (the brightest point of each).

    .venv/bin/python tests/peers/seed_sidescan_detector.py > det.csv
    .venv/bin/python tests/peers/score_sidescan_detections.py det.csv [--json]

Input CSV columns: ping,side,seabed,rope,buoy_start,buoy_end (others ignored; empty = none).
"""

import argparse
import csv
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import sss_data  # noqa: E402

SEABED_TOLERANCE = 10  # samples
ROPE_TOLERANCE = 5  # samples from the traced rope
BUOY_PINGS = 15
BUOY_SAMPLES = 10


def read_detections(path):
    det = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            def num(k):
                v = r.get(k, "")
                return int(v) if v not in ("", None) else None
            det[(int(r["ping"]), r["side"])] = {
                "seabed": num("seabed"), "rope": num("rope"),
                "buoy_start": num("buoy_start"), "buoy_end": num("buoy_end"),
            }
    return det


def pct(a, b):
    return round(100.0 * a / b, 1) if b else None


def score_seabed(det, reference):
    out = {}
    for side in ("port", "stbd"):
        ref = reference[side]
        pings = [p for p in range(len(ref)) if ref[p] >= 0 and (p, side) in det]
        errors = []
        for p in pings:
            s = det[(p, side)]["seabed"]
            errors.append(abs(s - ref[p]) if s is not None else 10**6)
        errors = np.array(errors)
        found = errors <= SEABED_TOLERANCE
        all_pings = sorted(q for q, sd in det if sd == side)
        seq = np.array([det[(p, side)]["seabed"] if det[(p, side)]["seabed"] is not None else -1
                        for p in all_pings], dtype=float)
        steps = np.abs(np.diff(seq))
        # Jitter where the first return is clear on both pings of a step.
        pset = set(pings)
        clear = np.array([a in pset and b in pset and b == a + 1
                          for a, b in zip(all_pings, all_pings[1:])])
        clear_steps = steps[clear] if clear.size else np.array([])
        ref_ok = ref[ref >= 0]
        out[side] = {
            "pings": len(all_pings),
            "pings_with_reference": len(pings),
            "found_within_10": int(found.sum()),
            "found_pct": pct(found.sum(), len(pings)),
            "found_pct_of_all_pings": pct(found.sum(), len(all_pings)),
            "clear_jitter_median": float(np.median(clear_steps)) if clear_steps.size else None,
            "clear_jitter_mean": round(float(clear_steps.mean()), 1) if clear_steps.size else None,
            "within_20_pct": pct((errors <= 20).sum(), len(pings)),
            "median_abs_error_when_found": float(np.median(errors[found])) if found.any() else None,
            "ping_to_ping_jitter_median": float(np.median(steps)) if steps.size else None,
            "ping_to_ping_jitter_mean": round(float(steps.mean()), 1) if steps.size else None,
            "ping_to_ping_over_20_pct": pct((steps > 20).sum(), steps.size),
            "reference_jitter_median": float(np.median(np.abs(np.diff(ref_ok)))),
        }
    return out


def score_ropes(det, stretches, track):
    out = {}
    for side in ("port", "stbd", "both"):
        vis = [s for s in stretches if s["rope"] == "visible" and side in (s["side"], "both")]
        nov = [s for s in stretches if s["rope"] == "not_visible" and side in (s["side"], "both")]
        n_vis = hit = any_det = 0
        for s in vis:
            for p in range(s["first_ping"], s["last_ping"] + 1):
                d = det.get((p, s["side"]))
                if d is None:
                    continue
                n_vis += 1
                if d["rope"] is not None:
                    any_det += 1
                    if abs(d["rope"] - track[(s["side"], p)]) <= ROPE_TOLERANCE:
                        hit += 1
        n_nov = false = 0
        for s in nov:
            for p in range(s["first_ping"], s["last_ping"] + 1):
                d = det.get((p, s["side"]))
                if d is None:
                    continue
                n_nov += 1
                false += d["rope"] is not None
        out[side] = {
            "visible_pings": n_vis,
            "recall_pct": pct(hit, n_vis),
            "any_rope_detection_where_visible_pct": pct(any_det, n_vis),
            "not_visible_pings": n_nov,
            "false_rope_pct": pct(false, n_nov),
        }
    return out


def score_buoys(det, labels):
    """A label is found when a buoy detection on its side lies within BUOY_PINGS pings and its
    start (SAM's reported position) within BUOY_SAMPLES samples; 'region' also accepts a label
    inside or within BUOY_SAMPLES of the detection's [start, end)."""
    dets = [(p, side, d["buoy_start"], d["buoy_end"]) for (p, side), d in det.items()
            if d["buoy_start"] is not None]
    found = found_region = 0
    per = []
    for ping, side, s in labels:
        near = [(p, a, b) for p, sd, a, b in dets if sd == side and abs(p - ping) <= BUOY_PINGS]
        by_start = [x for x in near if abs(x[1] - s) <= BUOY_SAMPLES]
        by_region = [x for x in near if x[1] - BUOY_SAMPLES <= s <= x[2] + BUOY_SAMPLES]
        found += bool(by_start)
        found_region += bool(by_region)
        per.append({"ping": ping, "side": side, "samples": s, "detections_by_start": len(by_start),
                    "detections_by_region": len(by_region), "buoy_detections_within_15_pings": len(near)})
    unmatched = [x for x in dets if not any(
        x[1] == side and abs(x[0] - ping) <= BUOY_PINGS and x[2] - BUOY_SAMPLES <= s <= x[3] + BUOY_SAMPLES
        for ping, side, s in labels)]
    return {
        "labels": len(labels),
        "found_by_start": found,
        "found_by_region": found_region,
        "buoy_detections": len(dets),
        "buoy_detections_near_no_label": len(unmatched),
        "per_label": per,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("detections", help="detections CSV (ping,side,seabed,rope,buoy_start,buoy_end)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a summary")
    args = ap.parse_args()
    det = read_detections(args.detections)
    port, stbd = sss_data.sides(sss_data.load_waterfall())
    result = {
        "pings": len({p for p, _ in det}),
        "seabed": score_seabed(det, sss_data.seabed_reference(port, stbd)),
        "rope": score_ropes(det, sss_data.rope_stretches(), sss_data.rope_track()),
        "buoys_author": score_buoys(det, sss_data.buoys(os.path.join(sss_data.FARM, "buoys.csv"))),
        "buoys_checked": score_buoys(
            det, sss_data.buoys(os.path.join(sss_data.FARM, "buoys-checked.csv"))),
    }
    if args.json:
        json.dump(result, sys.stdout, indent=1)
        print()
        return
    print(f"pings: {result['pings']}")
    for side, s in result["seabed"].items():
        print(f"seabed {side}: found (within {SEABED_TOLERANCE} samples of the reference) in "
              f"{s['found_pct']}% of {s['pings_with_reference']} pings with a clear first return "
              f"(within 20: {s['within_20_pct']}%), i.e. {s['found_pct_of_all_pings']}% of all "
              f"{s['pings']}; ping-to-ping jitter where clear: median {s['clear_jitter_median']}, "
              f"mean {s['clear_jitter_mean']} samples (reference: median "
              f"{s['reference_jitter_median']}); over all pings: median "
              f"{s['ping_to_ping_jitter_median']}, mean {s['ping_to_ping_jitter_mean']}, "
              f"{s['ping_to_ping_over_20_pct']}% of steps > 20")
    for side, r in result["rope"].items():
        print(f"rope {side}: recall {r['recall_pct']}% of {r['visible_pings']} visible pings "
              f"(within {ROPE_TOLERANCE} samples of the rope; any rope detection: "
              f"{r['any_rope_detection_where_visible_pct']}%); false ropes in {r['false_rope_pct']}% "
              f"of {r['not_visible_pings']} pings without a visible rope")
    for name in ("buoys_author", "buoys_checked"):
        b = result[name]
        print(f"{name}: {b['found_by_start']}/{b['labels']} found by start (<= {BUOY_PINGS} pings, "
              f"<= {BUOY_SAMPLES} samples), {b['found_by_region']}/{b['labels']} by region; "
              f"{b['buoy_detections']} buoy detections, {b['buoy_detections_near_no_label']} near no label")


if __name__ == "__main__":
    main()
