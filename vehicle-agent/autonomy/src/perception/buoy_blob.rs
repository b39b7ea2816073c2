//! Buoys as blobs in the waterfall: returns wider than a rope (they survive an erosion that
//! removes a rope), brighter than their surroundings across range and along track, judged in a
//! window of pings around them, so a buoy is decided a fixed number of pings late.
//!
//! Streaming with bounded memory (one contrast row per ping of the window); no clock or IO.

use super::robust::{median_mad, sliding_min, window_mean, MAD_TO_SIGMA};

/// How buoys are found. The defaults were calibrated on SAM's real sidescan
/// (testdata/sidescan/sam-algae-farm: buoys 2.0-2.4x their neighbourhood, 8-19 samples and 11-20
/// pings above half contrast; the rope 3 samples wide).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuoyBlobConfig {
    /// First sample searched.
    pub search_start: usize,
    /// Samples before the tracked seabed not searched (its first return is a wide bright band).
    pub seabed_margin: usize,
    /// Erosion width, samples: a return narrower than this (a 3-sample rope) is removed.
    pub erosion_width: usize,
    /// The across-range flanks a sample is compared with: from `flank_inner` to `flank_outer`
    /// samples away; the dimmer flank counts (a buoy beside the ring-down or the seabed).
    pub flank_inner: usize,
    pub flank_outer: usize,
    /// A near flank shorter than this is not used (next to nadir only the far one counts).
    pub min_flank: usize,
    /// Along-track level per range bin: an average over about 1 / rate pings, each ping's value
    /// clipped at `profile_clip` times the level, so a buoy passing does not raise it much.
    /// It carries what every ping has at that range (the ring-down, a long kelp curtain).
    pub profile_rate: f64,
    pub profile_clip: f64,
    /// Contrast (eroded level over the larger of the along-track level and the dimmer flank) a
    /// blob's peak needs; also over its neighbourhood's median. 1.6: the buoy on the rope's bend
    /// (SAM waterfall ping 509 port) reaches only 1.6-1.75 by this measure.
    pub min_contrast: f64,
    /// Robust standard deviations of its along-track neighbourhood a blob's peak needs.
    pub min_z: f64,
    /// Pings either side of a candidate that its neighbourhood spans (the decision's lag).
    pub window_pings: usize,
    /// Pings either side of a candidate left out of its neighbourhood (the buoy itself) and
    /// within which it must be the brightest.
    pub exclude_pings: usize,
    /// Samples either side of the candidate's range in its neighbourhood.
    pub background_half_width: usize,
    /// Samples either side within which the candidate must be the brightest.
    pub peak_half_width: usize,
    /// The blob's extent: connected samples above background + this fraction of the peak's
    /// excess over it.
    pub extent_fraction: f64,
    /// Samples either side of the peak the extent may reach.
    pub extent_half_width: usize,
    /// Fewest neighbourhood values that make a background.
    pub min_background: usize,
    /// The neighbourhood's spread is at least this fraction of its median.
    pub relative_sigma_floor: f64,
}

impl Default for BuoyBlobConfig {
    fn default() -> Self {
        BuoyBlobConfig {
            search_start: 12,
            seabed_margin: 30,
            erosion_width: 6,
            flank_inner: 12,
            flank_outer: 40,
            min_flank: 10,
            profile_rate: 0.02,
            profile_clip: 1.2,
            min_contrast: 1.6,
            min_z: 4.0,
            window_pings: 30,
            exclude_pings: 12,
            background_half_width: 5,
            peak_half_width: 8,
            extent_fraction: 0.5,
            extent_half_width: 30,
            min_background: 20,
            relative_sigma_floor: 0.05,
        }
    }
}

/// One buoy found: its peak and its extent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuoyBlob {
    /// The ping of its peak, counted from 0 since the detector's last reset.
    pub ping: u64,
    /// Sample of its peak.
    pub index: usize,
    /// Its extent in range: samples `[near, far)`.
    pub near: usize,
    pub far: usize,
    /// Its extent along track: pings `first..=last`.
    pub first_ping: u64,
    pub last_ping: u64,
    /// Peak contrast and its robust standard deviations over the neighbourhood.
    pub contrast: f64,
    pub z: f64,
}

/// The streaming blob detector of one side.
#[derive(Debug, Clone)]
pub struct BuoyBlobDetector {
    cfg: BuoyBlobConfig,
    bins: usize,
    /// Ring of `2 * window_pings + 1` contrast rows.
    rows: Vec<f32>,
    pushed: u64,
    profile: Vec<f64>,
    eroded: Vec<f64>,
    background: Vec<f64>,
    scratch: Vec<f64>,
    fill: Vec<bool>,
    stack: Vec<(usize, usize)>,
}

impl BuoyBlobDetector {
    /// A detector for pings of `bins` samples.
    pub fn new(cfg: BuoyBlobConfig, bins: usize) -> Self {
        BuoyBlobDetector {
            cfg,
            bins,
            rows: vec![0.0; (2 * cfg.window_pings + 1) * bins],
            pushed: 0,
            profile: Vec::new(),
            eroded: Vec::new(),
            background: Vec::new(),
            scratch: Vec::new(),
            fill: Vec::new(),
            stack: Vec::new(),
        }
    }

    /// Forget everything.
    pub fn reset(&mut self) {
        self.pushed = 0;
        self.profile.clear();
    }

    fn ring(&self) -> u64 {
        (2 * self.cfg.window_pings + 1) as u64
    }

    /// Where the contrast row of `ping` starts in the ring (a division: once a row, not a value).
    fn row_start(&self, ping: u64) -> usize {
        ((ping % self.ring()) as usize) * self.bins
    }

    fn at(&self, ping: u64, j: usize) -> f64 {
        f64::from(self.rows[self.row_start(ping) + j])
    }

    /// Add one ping (its prefix sums and 3-sample mean, `bins` samples) with its seabed where the
    /// tracker believes it now; get the buoy decided `window_pings` pings ago, if any.
    pub fn push(
        &mut self,
        prefix: &[f64],
        mean3: &[f64],
        seabed: Option<usize>,
    ) -> Option<BuoyBlob> {
        let n = self.bins.min(mean3.len());
        let c = self.cfg;
        sliding_min(mean3, c.erosion_width, &mut self.eroded);
        if self.profile.len() != n {
            self.profile.clear();
            self.profile.extend_from_slice(&self.eroded[..n]);
        }
        let end = seabed.map_or(n, |s| s.saturating_sub(c.seabed_margin).min(n));
        let r = ((self.pushed % self.ring()) as usize) * self.bins;
        for j in 0..n {
            let er = self.eroded[j];
            let mut value = 0.0;
            if j >= c.search_start && j < end {
                let left = (
                    j.saturating_sub(c.flank_outer),
                    (j + 1).saturating_sub(c.flank_inner),
                );
                let right = ((j + c.flank_inner).min(n), (j + c.flank_outer + 1).min(n));
                let l_ok = left.1 > left.0 && left.1 - left.0 >= c.min_flank;
                let r_ok = right.1 > right.0;
                let l = window_mean(prefix, left.0, left.1);
                let rr = window_mean(prefix, right.0, right.1);
                let flank = match (l_ok, r_ok) {
                    (true, true) => l.min(rr),
                    (false, true) => rr,
                    (true, false) => l,
                    (false, false) => er,
                };
                let level = self.profile[j].max(flank);
                if level > 0.0 {
                    value = er / level;
                }
            }
            self.rows[r + j] = value as f32;
            let p = self.profile[j];
            self.profile[j] = p + c.profile_rate * (er.min(c.profile_clip * p) - p);
        }
        self.pushed += 1;
        let w = c.window_pings as u64;
        if self.pushed <= w {
            return None;
        }
        self.examine(self.pushed - 1 - w)
    }

    /// Decide the pings still waiting (the end of a recording), oldest first, with the
    /// neighbourhood cut at the last ping.
    pub fn flush(&mut self) -> Vec<(u64, Option<BuoyBlob>)> {
        let w = self.cfg.window_pings as u64;
        let first = self.pushed.saturating_sub(w);
        let out = (first..self.pushed).map(|p| (p, self.examine(p))).collect();
        self.reset();
        out
    }

    /// The strongest buoy peaking on `ping`, judged on the rows around it.
    fn examine(&mut self, ping: u64) -> Option<BuoyBlob> {
        let c = self.cfg;
        let n = self.bins;
        let w = c.window_pings as u64;
        let (lo, hi) = (ping.saturating_sub(w), (ping + w).min(self.pushed - 1));
        let g = c.exclude_pings as u64;
        let mut best: Option<BuoyBlob> = None;
        let row = self.row_start(ping);
        for j in c.search_start..n {
            let v = f64::from(self.rows[row + j]);
            if v < c.min_contrast || !self.is_peak(ping, j, v, lo, hi) {
                continue;
            }
            // The neighbourhood along track, without the blob itself.
            self.background.clear();
            let (a, b) = (
                j.saturating_sub(c.background_half_width),
                (j + c.background_half_width + 1).min(n),
            );
            for p in lo..=hi {
                if p.abs_diff(ping) < g {
                    continue;
                }
                let r = self.row_start(p);
                let values = self.rows[r + a..r + b].iter().map(|&x| f64::from(x));
                self.background.extend(values.filter(|&x| x > 0.0));
            }
            if self.background.len() < c.min_background {
                continue;
            }
            let Some((m, mad)) = median_mad(&self.background, &mut self.scratch) else {
                continue;
            };
            let sigma = (MAD_TO_SIGMA * mad).max(c.relative_sigma_floor * m);
            if !(m > 0.0 && sigma > 0.0) {
                continue;
            }
            let z = (v - m) / sigma;
            if z < c.min_z || v / m < c.min_contrast {
                continue;
            }
            if best.is_some_and(|b| b.z >= z) {
                continue;
            }
            let level = m + c.extent_fraction * (v - m);
            let (near, far, first, last) = self.extent(ping, j, level, lo, hi);
            best = Some(BuoyBlob {
                ping,
                index: j,
                near,
                far,
                first_ping: first,
                last_ping: last,
                contrast: v,
                z,
            });
        }
        best
    }

    /// Whether (ping, j) with value `v` is the brightest within the peak window (ties go to the
    /// first in ping-then-sample order).
    fn is_peak(&self, ping: u64, j: usize, v: f64, lo: u64, hi: u64) -> bool {
        let c = self.cfg;
        let g = c.exclude_pings as u64;
        let (p0, p1) = (ping.saturating_sub(g).max(lo), (ping + g).min(hi));
        let (k0, k1) = (
            j.saturating_sub(c.peak_half_width),
            (j + c.peak_half_width + 1).min(self.bins),
        );
        for p in p0..=p1 {
            let r = self.row_start(p);
            for k in k0..k1 {
                let x = f64::from(self.rows[r + k]);
                let earlier = (p, k) < (ping, j);
                if x > v || (earlier && x == v) {
                    return false;
                }
            }
        }
        true
    }

    /// The connected samples (4-neighbours) at or above `level` around the peak, within the
    /// window: (near, far, first ping, last ping).
    fn extent(
        &mut self,
        ping: u64,
        j: usize,
        level: f64,
        lo: u64,
        hi: u64,
    ) -> (usize, usize, u64, u64) {
        let c = self.cfg;
        let (k0, k1) = (
            j.saturating_sub(c.extent_half_width),
            (j + c.extent_half_width + 1).min(self.bins),
        );
        let (rows, cols) = ((hi - lo + 1) as usize, k1 - k0);
        self.fill.clear();
        self.fill.resize(rows * cols, false);
        self.stack.clear();
        let start = ((ping - lo) as usize, j - k0);
        self.fill[start.0 * cols + start.1] = true;
        self.stack.push(start);
        let (mut near, mut far, mut first, mut last) = (j, j + 1, ping, ping);
        while let Some((r, k)) = self.stack.pop() {
            let (p, col) = (lo + r as u64, k0 + k);
            near = near.min(col);
            far = far.max(col + 1);
            first = first.min(p);
            last = last.max(p);
            let visit = |r2: usize, k2: usize, this: &mut Self| {
                let idx = r2 * cols + k2;
                if !this.fill[idx] && this.at(lo + r2 as u64, k0 + k2) >= level {
                    this.fill[idx] = true;
                    this.stack.push((r2, k2));
                }
            };
            if r > 0 {
                visit(r - 1, k, self);
            }
            if r + 1 < rows {
                visit(r + 1, k, self);
            }
            if k > 0 {
                visit(r, k - 1, self);
            }
            if k + 1 < cols {
                visit(r, k + 1, self);
            }
        }
        (near, far, first, last)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::robust::{mean3, prefix_sums};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Pings of water at 44 with speckle, a rope at 70 throughout and a buoy (2.2x, 12 samples,
    /// 14 pings) on it at ping 60; the seabed at 300.
    fn waterfall(seed: u64, pings: usize) -> Vec<Vec<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..pings)
            .map(|t| {
                (0..500)
                    .map(|j| {
                        let mut v = 44.0 * (1.0 + 0.19 * 1.7 * (rng.random::<f64>() - 0.5) * 2.0);
                        if (69..72).contains(&j) {
                            v *= 1.8;
                        }
                        if (53..67).contains(&t) && (64..76).contains(&j) {
                            v *= 2.2;
                        }
                        if j >= 300 {
                            v *= 1.5;
                        }
                        v
                    })
                    .collect()
            })
            .collect()
    }

    fn run(pings: &[Vec<f64>]) -> Vec<BuoyBlob> {
        let mut d = BuoyBlobDetector::new(BuoyBlobConfig::default(), 500);
        let (mut p, mut m3) = (Vec::new(), Vec::new());
        let mut out = Vec::new();
        for x in pings {
            prefix_sums(x, &mut p);
            mean3(x, &mut m3);
            out.extend(d.push(&p, &m3, Some(300)));
        }
        out.extend(d.flush().into_iter().filter_map(|(_, b)| b));
        out
    }

    #[test]
    fn a_buoy_on_a_rope_is_found_once_and_the_rope_is_not_a_buoy() {
        for seed in 0..5 {
            let found = run(&waterfall(seed, 140));
            assert_eq!(found.len(), 1, "seed {seed}: {found:?}");
            let b = found[0];
            assert!(
                (53..67).contains(&b.ping) && (64..76).contains(&b.index),
                "{b:?}"
            );
            assert!(b.near <= 68 && b.far >= 73, "{b:?}");
            // Its extent along track lies on the buoy's pings (it comes out shorter than the
            // buoy's 14 pings: 4-8 here).
            assert!(b.first_ping >= 51 && b.last_ping <= 68, "{b:?}");
            assert!(b.first_ping <= b.ping && b.ping <= b.last_ping, "{b:?}");
        }
    }

    #[test]
    fn every_ping_is_decided_once() {
        let pings = waterfall(1, 50);
        let mut d = BuoyBlobDetector::new(BuoyBlobConfig::default(), 500);
        let (mut p, mut m3) = (Vec::new(), Vec::new());
        let mut decided = 0;
        for x in &pings {
            prefix_sums(x, &mut p);
            mean3(x, &mut m3);
            d.push(&p, &m3, Some(300));
            decided += usize::from(d.pushed > 30);
        }
        let rest = d.flush();
        assert_eq!(decided + rest.len(), 50);
        assert_eq!(rest.first().map(|r| r.0), Some(20));
    }
}
