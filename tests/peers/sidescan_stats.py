"""Measures the real SAM waterfall's statistics for the simulator's calibration: speckle of the water
column and the seabed, rope and buoy contrast, the seabed's first-return edge, the ring-down, ping
to ping gain, weak pings and the rope's along-track range variation. Reads the vendored files; writes
only to stdout, and with --write to measured-statistics.json.

    .venv/bin/python tests/peers/sidescan_stats.py            # summary on stdout
    .venv/bin/python tests/peers/sidescan_stats.py --write    # also measured-statistics.json

Grey levels are the PNG's 8-bit values (0-255) as SAM's pipeline saw them; whether they are
amplitude, intensity or log-compressed is not recorded. Sample indices count from nadir (index 0
nearest the vehicle, port reversed). The seabed is sss_data.seabed_reference (only pings where it is
clear), the rope rope-track.csv, the buoys buoys-checked.csv.
"""

import argparse
import json
import os
import sys

import numpy as np
from scipy import stats

sys.path.insert(0, os.path.dirname(__file__))
import sss_data  # noqa: E402

SIDES = ("port", "stbd")


def r(x, n=3):
    return None if x is None else round(float(x), n)


def distribution(v):
    """Shape of a sample of grey levels: moments, percentiles, gamma and Rayleigh fits, K shape."""
    v = np.asarray(v, dtype=float)
    m, s = v.mean(), v.std()
    pos = v[v > 0]
    k_gamma, _, scale_gamma = stats.gamma.fit(pos, floc=0)
    _, scale_ray = stats.rayleigh.fit(pos, floc=0)
    ks_ray = stats.kstest(pos, "rayleigh", args=(0, scale_ray)).statistic
    ks_gamma = stats.kstest(pos, "gamma", args=(k_gamma, 0, scale_gamma)).statistic
    # K distribution (single look) on intensity I = value^2: <I^2>/<I>^2 = 2 (1 + 1/nu).
    inten = v ** 2
    nsm = (inten ** 2).mean() / inten.mean() ** 2
    nu = 2.0 / (nsm - 2.0) if nsm > 2.0 else None
    return {
        "n": int(v.size), "mean": r(m, 2), "std": r(s, 2), "std_over_mean": r(s / m),
        "skewness": r(stats.skew(v)), "zero_fraction": r((v == 0).mean(), 4),
        "p05_p50_p95": [r(np.percentile(v, q), 1) for q in (5, 50, 95)],
        "gamma_shape": r(k_gamma), "gamma_ks": r(ks_gamma),
        "rayleigh_scale": r(scale_ray, 2), "rayleigh_ks": r(ks_ray),
        "intensity_second_moment_ratio": r(nsm), "k_shape_nu": r(nu),
    }


def local_normalised(img, pings, lo, hi, block_pings=5, block_samples=25):
    """Values divided by their block mean (block_pings x block_samples): the speckle alone, with the
    slow changes of gain and range taken out."""
    out = []
    for p in pings:
        a, b = max(p - block_pings // 2, 0), p + block_pings // 2 + 1
        for s0 in range(lo[p], hi[p] - block_samples + 1, block_samples):
            block = img[a:b, s0:s0 + block_samples]
            mu = block.mean()
            if mu > 0:
                out.extend(img[p, s0:s0 + block_samples] / mu)
    return np.array(out)


def regions(img, ref, rope_mask):
    """Water column (45 .. seabed-15, rope and buoys masked out) and seabed (seabed+10 ..
    seabed+110) samples of the pings with a clear seabed and at least 60 water samples."""
    water, seabed, pings_w, pings_s = [], [], [], []
    lo_w, hi_w, lo_s, hi_s = {}, {}, {}, {}
    for p in range(img.shape[0]):
        sb = ref[p]
        if sb < 0:
            continue
        if sb - 15 - 45 >= 60:
            keep = np.ones(img.shape[1], bool)
            keep[:45] = False
            keep[sb - 15:] = False
            keep &= ~rope_mask[p]
            water.append(img[p, keep])
            pings_w.append(p)
            lo_w[p], hi_w[p] = 45, sb - 15
        if sb + 110 <= img.shape[1]:
            seabed.append(img[p, sb + 10:sb + 110])
            pings_s.append(p)
            lo_s[p], hi_s[p] = sb + 10, sb + 110
    return (np.concatenate(water), pings_w, lo_w, hi_w), (np.concatenate(seabed), pings_s, lo_s, hi_s)


def correlation(img, pings, lo, hi):
    """Correlation of the speckle between neighbouring samples (along range) and neighbouring pings
    (along track), on values minus their ping's mean in the region."""
    out = {}
    for lag in (1, 2, 5):
        a, b = [], []
        for p in pings:
            row = img[p, lo[p]:hi[p]]
            row = row - row.mean()
            a.append(row[:-lag])
            b.append(row[lag:])
        out[f"range_lag_{lag}"] = r(np.corrcoef(np.concatenate(a), np.concatenate(b))[0, 1])
    a, b = [], []
    pset = set(pings)
    for p in pings:
        if p + 1 in pset:
            x0, x1 = max(lo[p], lo[p + 1]), min(hi[p], hi[p + 1])
            if x1 - x0 > 10:
                u, v = img[p, x0:x1], img[p + 1, x0:x1]
                a.append(u - u.mean())
                b.append(v - v.mean())
    out["track_lag_1"] = r(np.corrcoef(np.concatenate(a), np.concatenate(b))[0, 1])
    return out


def rope_and_buoy_mask(shape, side, track, buoys):
    mask = np.zeros(shape, bool)
    for (sd, p), s in track.items():
        if sd == side:
            mask[p, max(s - 6, 0):s + 7] = True
    for p, sd, s in buoys:
        if sd == side:
            mask[max(p - 15, 0):p + 16, max(s - 20, 0):s + 21] = True
    return mask


def rope_contrast(port, stbd, track):
    """Rope peak (max of track +-2) over its local surroundings (median of track +-6..30), per
    visible ping; also SAM's own ratio at the rope (mean of the 2-sample region at the peak over the
    mean of 50 samples each side) and the rope's width at half its height above the surroundings."""
    peak_ratio, sam_ratio, widths = {"port": [], "stbd": []}, {"port": [], "stbd": []}, []
    for (side, p), s in track.items():
        row = (port if side == "port" else stbd)[p]
        a, b = max(s - 2, 0), s + 3
        i = a + int(np.argmax(row[a:b]))
        bg = np.median(np.concatenate([row[max(i - 30, 0):max(i - 6, 0)], row[i + 7:i + 31]]))
        if bg <= 0:
            continue
        peak_ratio[side].append(row[i] / bg)
        j = i if row[i + 1] < row[i - 1] else i + 1  # the 2-sample region [j-1, j+1) on the peak
        region = row[j - 1:j + 1].mean()
        before, after = row[max(j - 1 - 50, 0):j - 1], row[j + 2:j + 51]
        sam_ratio[side].append(region / ((before.mean() + after.mean()) / 2))
        half = bg + (row[i] - bg) / 2
        lo = i
        while lo > 0 and row[lo - 1] >= half:
            lo -= 1
        hi = i
        while hi + 1 < row.size and row[hi + 1] >= half:
            hi += 1
        widths.append(hi - lo + 1)
    out = {}
    for side in SIDES:
        v, w = np.array(peak_ratio[side]), np.array(sam_ratio[side])
        out[side] = {
            "pings": int(v.size),
            "peak_over_local_median": {"median": r(np.median(v)), "p10": r(np.percentile(v, 10)),
                                       "p90": r(np.percentile(v, 90))},
            "sam_region_ratio_at_rope": {"median": r(np.median(w)), "p10": r(np.percentile(w, 10)),
                                         "p90": r(np.percentile(w, 90)),
                                         "share_at_least_1_55": r((w >= 1.55).mean())},
        }
    widths = np.array(widths)
    out["width_at_half_height_samples"] = {"median": r(np.median(widths), 1),
                                           "p10": r(np.percentile(widths, 10), 1),
                                           "p90": r(np.percentile(widths, 90), 1)}
    return out


def buoy_contrast(port, stbd, buoys):
    """Each buoy's peak (5x5 mean) over the median of its neighbourhood (+-40 pings, +-40 samples,
    without the buoy's +-12), and its extent above half that contrast."""
    sm = {"port": sss_data.box_smooth(port, 5, 5), "stbd": sss_data.box_smooth(stbd, 5, 5)}
    raw = {"port": port, "stbd": stbd}
    out = []
    for p, side, s in buoys:
        img, smooth = raw[side], sm[side]
        a, b = max(p - 40, 0), p + 41
        c, d = max(s - 40, 0), s + 41
        nb = img[a:b, c:d].copy().astype(float)
        nb[p - 12 - a:p + 13 - a, max(s - 12 - c, 0):s + 13 - c] = np.nan
        bg = np.nanmedian(nb)
        peak = smooth[p, s]
        half = bg + (peak - bg) / 2
        blob = smooth[max(p - 20, 0):p + 21, max(s - 20, 0):s + 21] >= half
        rows = np.where(blob.any(axis=1))[0]
        cols = np.where(blob.any(axis=0))[0]
        out.append({"ping": p, "side": side, "sample": s, "peak_5x5": r(peak, 1),
                    "raw_max": int(img[max(p - 2, 0):p + 3, max(s - 2, 0):s + 3].max()),
                    "background_median": r(bg, 1), "peak_over_background": r(peak / bg),
                    "extent_pings": int(rows.size), "extent_samples": int(cols.size)})
    ratios = np.array([b["peak_over_background"] for b in out])
    return {"buoys": out, "peak_over_background_median": r(np.median(ratios)),
            "peak_over_background_range": [r(ratios.min()), r(ratios.max())]}


def seabed_edge(img, ref):
    """The first return: the mean profile aligned on the reference, its 10-90 % rise, and per ping
    the contrast (mean of seabed+5..+45 over mean of seabed-40..-10) and 10-90 % rise."""
    rows = [p for p in range(img.shape[0]) if ref[p] >= 60 and ref[p] + 80 <= img.shape[1]]
    prof = np.array([img[p, ref[p] - 60:ref[p] + 80] for p in rows])
    mean = prof.mean(axis=0)  # index 60 is the reference
    water, bed = mean[20:50].mean(), mean[65:105].mean()

    def rise(profile, w, b):
        lo_level, hi_level = w + 0.1 * (b - w), w + 0.9 * (b - w)
        i10 = next((i for i in range(40, 100) if profile[i] >= lo_level), None)
        i90 = next((i for i in range(40, 100) if profile[i] >= hi_level), None)
        return None if i10 is None or i90 is None else i90 - i10, i10

    mean_rise, i10 = rise(mean, water, bed)
    contrast = [row[65:105].mean() / row[20:50].mean() for row in prof if row[20:50].mean() > 0]
    # A single ping's rise is lost in speckle: groups of 9 consecutive aligned pings instead.
    per = []
    for g in range(0, len(prof) - 8, 9):
        if rows[g + 8] - rows[g] != 8:
            continue
        m = prof[g:g + 9].mean(axis=0)
        w, b = m[20:50].mean(), m[65:105].mean()
        if b > w * 1.2:
            x, _ = rise(m, w, b)
            if x is not None:
                per.append(x)
    per, contrast = np.array(per), np.array(contrast)
    return {
        "pings": len(rows),
        "mean_profile_rise_10_90_samples": mean_rise,
        "mean_profile_10pct_at_reference_plus": None if i10 is None else i10 - 60,
        "mean_water_level": r(water, 1), "mean_seabed_level": r(bed, 1),
        "mean_profile_seabed_over_water": r(bed / water),
        "mean_profile_every_5_samples_from_minus_30": [r(x, 1) for x in mean[30:120:5]],
        "rise_10_90_samples_9_ping_groups": {"median": r(np.median(per), 1),
                                        "p10": r(np.percentile(per, 10), 1),
                                        "p90": r(np.percentile(per, 90), 1)},
        "per_ping_seabed_over_water": {"median": r(np.median(contrast)),
                                       "p10": r(np.percentile(contrast, 10)),
                                       "p90": r(np.percentile(contrast, 90))},
    }


def ring_down(img, water_level):
    """Mean of samples 0..59 over all pings, and where it falls below 2x and 1.2x the water
    column's mean level."""
    mean = img[:, :60].mean(axis=0)
    below2 = next((i for i in range(60) if mean[i] < 2 * water_level), None)
    below12 = next((i for i in range(60) if mean[i] < 1.2 * water_level), None)
    return {"mean_samples_0_59_every_2": [r(x, 1) for x in mean[::2]],
            "first_below_2x_water": below2, "first_below_1_2x_water": below12,
            "sample_0_over_water": r(mean[0] / water_level, 2),
            "sample_20_over_water": r(mean[20] / water_level, 2),
            "sample_40_over_water": r(mean[40] / water_level, 2)}


def runs(idx, rel):
    """Consecutive pings as (first, last, extreme ratio)."""
    if idx.size == 0:
        return []
    out = []
    for x in np.split(idx, np.where(np.diff(idx) > 1)[0] + 1):
        ext = rel[x].min() if rel[x].mean() < 1 else rel[x].max()
        out.append([int(x[0]), int(x[-1]), r(ext, 2)])
    return out


def gain(port, stbd):
    """Per ping, the mean grey level of samples 45..999 of both sides: its ping-to-ping changes,
    and the runs of pings below 0.9 (weak) or above 1.1 (bright) times the running median of the
    101 pings around them."""
    level = np.hstack([port[:, 45:], stbd[:, 45:]]).mean(axis=1)
    step = np.diff(np.log(np.maximum(level, 1)))
    run = np.array([np.median(level[max(i - 50, 0):i + 51]) for i in range(level.size)])
    rel = level / np.maximum(run, 1)
    lp, ls = port[:, 45:].mean(axis=1), stbd[:, 45:].mean(axis=1)
    slow = [np.median(level[i:i + 101]) for i in range(0, level.size - 100, 50)]
    return {
        "ping_mean_level": {"median": r(np.median(level), 1), "p05": r(np.percentile(level, 5), 1),
                            "p95": r(np.percentile(level, 95), 1)},
        "ping_to_ping_log_step_std": r(step.std(), 4),
        "ping_to_ping_step_abs_median_pct": r(100 * np.median(np.abs(np.expm1(step))), 2),
        "ping_to_ping_step_over_5pct_share": r((np.abs(np.expm1(step)) > 0.05).mean(), 4),
        "ratio_to_running_median_101": {"p001": r(np.percentile(rel, 0.1)),
                                        "p01": r(np.percentile(rel, 1)),
                                        "p99": r(np.percentile(rel, 99)),
                                        "p999": r(np.percentile(rel, 99.9))},
        "weak_runs_below_0_9": runs(np.where(rel < 0.9)[0], rel),
        "bright_runs_above_1_1": runs(np.where(rel > 1.1)[0], rel),
        "slow_level_range_101_ping_median": [r(min(slow), 1), r(max(slow), 1)],
        "port_over_stbd_level": {"median": r(np.median(lp / ls)), "p10": r(np.percentile(lp / ls, 10)),
                                 "p90": r(np.percentile(lp / ls, 90))},
    }


def rope_range(track, stretches):
    """The rope's sample position along each visible stretch: spread, ping-to-ping steps, the slow
    trend (101-ping moving mean) and the waviness about it."""
    out = []
    for s in stretches:
        if s["rope"] != "visible":
            continue
        pos = np.array([track[(s["side"], p)] for p in range(s["first_ping"], s["last_ping"] + 1)],
                       dtype=float)
        steps = np.abs(np.diff(pos))
        n = pos.size
        k = min(101, n // 2 * 2 - 1) if n >= 5 else 1
        trend = np.convolve(np.pad(pos, k // 2, mode="edge"), np.ones(k) / k, mode="valid")
        wav = pos - trend
        fit = np.polyval(np.polyfit(np.arange(n), pos, 1), np.arange(n))
        out.append({
            "side": s["side"], "pings": f"{s['first_ping']}-{s['last_ping']}", "n": int(n),
            "min_max": [int(pos.min()), int(pos.max())],
            "std": r(pos.std(), 2), "std_about_line": r((pos - fit).std(), 2),
            "slope_samples_per_100_pings": r(100 * (fit[-1] - fit[0]) / max(n - 1, 1), 2),
            "step_abs_mean": r(steps.mean(), 2), "steps_over_2_share": r((steps > 2).mean(), 3),
            "waviness_std_about_moving_mean": r(wav.std(), 2), "moving_mean_window": int(k),
        })
    return out


def measure():
    port, stbd = sss_data.sides(sss_data.load_waterfall())
    ref = sss_data.seabed_reference(port, stbd)
    track = sss_data.rope_track()
    stretches = sss_data.rope_stretches()
    buoys = sss_data.buoys(os.path.join(sss_data.FARM, "buoys-checked.csv"))
    result = {"source": "testdata/sidescan/sam-algae-farm/pings-rows3000-7607.png", "sides": {}}
    for side, img in (("port", port), ("stbd", stbd)):
        mask = rope_and_buoy_mask(img.shape, side, track, buoys)
        (w, pw, lw, hw), (b, pb, lb, hb) = regions(img, ref[side], mask)
        wn = local_normalised(img, pw, lw, hw)
        bn = local_normalised(img, pb, lb, hb)
        water_level = w.mean()
        result["sides"][side] = {
            "water_column": distribution(w),
            "water_column_block_normalised": distribution(wn),
            "seabed": distribution(b),
            "seabed_block_normalised": distribution(bn),
            "water_column_correlation": correlation(img, pw, lw, hw),
            "seabed_correlation": correlation(img, pb, lb, hb),
            "seabed_over_water_mean": r(b.mean() / w.mean()),
            "first_return": seabed_edge(img, ref[side]),
            "ring_down": ring_down(img, water_level),
        }
    result["rope"] = rope_contrast(port, stbd, track)
    result["rope_range"] = rope_range(track, stretches)
    result["buoys"] = buoy_contrast(port, stbd, buoys)
    result["gain"] = gain(port, stbd)
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--write", action="store_true", help="write measured-statistics.json")
    args = ap.parse_args()
    res = measure()
    text = json.dumps(res, indent=1)
    print(text)
    if args.write:
        with open(os.path.join(sss_data.FARM, "measured-statistics.json"), "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
