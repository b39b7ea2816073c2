//! Statistics of a sidescan waterfall, the figures the simulated sonar is calibrated against:
//! speckle and its correlation, the seabed's first return, the ring-down, rope and buoy contrast,
//! ping-to-ping gain and the rope's range wander (the definitions of
//! `tests/peers/sidescan_stats.py`, whose figures on the real recording are in
//! `testdata/sidescan/sam-algae-farm/measured-statistics.json`).
//!
//! Never knows where the pings came from: the real recording and a simulated one go through the
//! same code with their annotations (by hand on the real one, from the geometry on a simulated
//! one). Pure functions; reading files is [`crate::recording`]'s job.

pub mod gain;
pub mod image;
pub mod numeric;
pub mod seabed;
pub mod speckle;
pub mod targets;

use serde::Serialize;

use hardware::Side;
pub use image::{ImageError, SideImage};
use numeric::Spread;

/// Both sides of a waterfall, ping by ping.
#[derive(Debug, Clone, PartialEq)]
pub struct Waterfall {
    pub port: SideImage,
    pub starboard: SideImage,
    /// The first ping of every pass (run of consecutive pings), ascending, starting with 0.
    pub runs: Vec<usize>,
}

impl Waterfall {
    /// Both sides must have the same pings and samples, and at least enough samples for the
    /// seabed trace.
    pub fn new(
        port: SideImage,
        starboard: SideImage,
        mut runs: Vec<usize>,
    ) -> Result<Waterfall, ImageError> {
        if port.pings() != starboard.pings() || port.samples() != starboard.samples() {
            return Err(ImageError::Sides {
                port: port.pings(),
                port_samples: port.samples(),
                starboard: starboard.pings(),
                starboard_samples: starboard.samples(),
            });
        }
        if port.samples() < MIN_SAMPLES {
            return Err(ImageError::TooShort {
                min: MIN_SAMPLES,
                got: port.samples(),
            });
        }
        runs.retain(|r| *r < port.pings());
        runs.push(0);
        runs.sort_unstable();
        runs.dedup();
        Ok(Waterfall {
            port,
            starboard,
            runs,
        })
    }

    pub fn pings(&self) -> usize {
        self.port.pings()
    }

    pub fn side(&self, side: Side) -> &SideImage {
        match side {
            Side::Port => &self.port,
            Side::Starboard => &self.starboard,
        }
    }

    /// Whether pings `p` and `p + 1` belong to one pass.
    pub fn same_run(&self, p: usize) -> bool {
        p + 1 < self.pings() && !self.runs.contains(&(p + 1))
    }
}

/// Fewest samples a ping needs (the seabed trace and the seabed region).
pub const MIN_SAMPLES: usize = 200;

/// A stretch of pings where the rope is seen on one side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stretch {
    pub side: Side,
    pub first: usize,
    pub last: usize,
}

/// What is where in a waterfall.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Annotations {
    /// The rope's sample per ping where it is seen, port then starboard.
    pub rope: [Vec<Option<u32>>; 2],
    /// The stretches the rope's range figures are measured over.
    pub rope_stretches: Vec<Stretch>,
    /// Buoys at their brightest point: (ping, side, sample).
    pub buoys: Vec<(usize, Side, usize)>,
    /// Ping stretches (first, last) where the seabed trace is not trusted, port then starboard.
    pub seabed_excluded: [Vec<(usize, usize)>; 2],
}

fn index(side: Side) -> usize {
    match side {
        Side::Port => 0,
        Side::Starboard => 1,
    }
}

/// The figures of one side.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct SideStatistics {
    pub water_column: speckle::Distribution,
    pub water_column_block_normalised: speckle::Distribution,
    pub seabed: speckle::Distribution,
    pub seabed_block_normalised: speckle::Distribution,
    pub water_column_correlation: speckle::Correlation,
    pub seabed_correlation: speckle::Correlation,
    pub seabed_over_water_mean: f64,
    /// Pings whose seabed reference is clear.
    pub seabed_reference_pings: usize,
    pub first_return: seabed::FirstReturn,
    pub ring_down: gain::RingDown,
    pub rope: targets::RopeContrast,
}

/// One stretch's rope range figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StretchRange {
    pub side: &'static str,
    pub first: usize,
    pub last: usize,
    pub range: targets::RopeRange,
}

/// One buoy's figures and its side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Buoy {
    pub side: &'static str,
    pub figures: targets::BuoyFigures,
}

/// Everything measured on a waterfall.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Statistics {
    pub pings: usize,
    pub port: SideStatistics,
    pub starboard: SideStatistics,
    /// Both sides' rope widths at half height, samples.
    pub rope_width_at_half_height_samples: Spread,
    pub rope_range: Vec<StretchRange>,
    pub buoys: Vec<Buoy>,
    pub buoy_peak_over_background: Spread,
    pub gain: gain::Gain,
}

fn side_name(side: Side) -> &'static str {
    match side {
        Side::Port => "port",
        Side::Starboard => "starboard",
    }
}

/// Measure a waterfall with its annotations.
pub fn measure(w: &Waterfall, notes: &Annotations) -> Statistics {
    let mut widths = Vec::new();
    let mut buoys = Vec::new();
    let mut sides = [SideStatistics::default(), SideStatistics::default()];
    for side in [Side::Port, Side::Starboard] {
        let k = index(side);
        let img = w.side(side);
        let mut path = Vec::with_capacity(w.pings());
        let mut bounds = w.runs.clone();
        bounds.push(w.pings());
        for pair in bounds.windows(2) {
            path.extend(seabed::trace(&img.rows(pair[0], pair[1])));
        }
        let reference = seabed::reference(img, &path, &notes.seabed_excluded[k]);
        let rope = &notes.rope[k];
        let side_buoys: Vec<(usize, usize)> = notes
            .buoys
            .iter()
            .filter(|b| b.1 == side)
            .map(|b| (b.0, b.2))
            .collect();
        let mask = speckle::target_mask(img, rope, side_buoys.iter().copied());
        let ((water, rw), (bed, rs)) = speckle::regions(img, &reference, &mask);
        let water_d = speckle::Distribution::of(&water);
        let bed_d = speckle::Distribution::of(&bed);
        let (rope_c, mut rope_w) = targets::rope_contrast(img, rope);
        widths.append(&mut rope_w);
        let smooth = targets::buoy_smooth(img);
        for figures in targets::buoy_figures(img, &smooth, &side_buoys) {
            buoys.push(Buoy {
                side: side_name(side),
                figures,
            });
        }
        sides[k] = SideStatistics {
            water_column_block_normalised: speckle::Distribution::of(&speckle::block_normalised(
                img, &rw,
            )),
            seabed_block_normalised: speckle::Distribution::of(&speckle::block_normalised(
                img, &rs,
            )),
            water_column_correlation: speckle::correlation(img, &rw, |p| w.same_run(p)),
            seabed_correlation: speckle::correlation(img, &rs, |p| w.same_run(p)),
            seabed_over_water_mean: if water_d.mean > 0.0 {
                bed_d.mean / water_d.mean
            } else {
                0.0
            },
            seabed_reference_pings: reference.iter().filter(|r| r.is_some()).count(),
            first_return: seabed::first_return(img, &reference, &w.runs),
            ring_down: gain::ring_down(img, water_d.mean),
            rope: rope_c,
            water_column: water_d,
            seabed: bed_d,
        };
    }
    let rope_range = notes
        .rope_stretches
        .iter()
        .map(|s| {
            let track = &notes.rope[index(s.side)];
            let pos: Vec<f64> = (s.first..=s.last)
                .filter_map(|p| track.get(p).copied().flatten().map(|v| v as f64))
                .collect();
            StretchRange {
                side: side_name(s.side),
                first: s.first,
                last: s.last,
                range: targets::rope_range(&pos),
            }
        })
        .collect();
    let mut ratios: Vec<f64> = buoys
        .iter()
        .map(|b| b.figures.peak_over_background)
        .collect();
    let [port, starboard] = sides;
    Statistics {
        pings: w.pings(),
        port,
        starboard,
        rope_width_at_half_height_samples: Spread::of(&mut widths),
        rope_range,
        buoy_peak_over_background: Spread::of(&mut ratios),
        buoys,
        gain: gain::gain(&w.port, &w.starboard, |p| w.same_run(p)),
    }
}
