//! One side of a waterfall as the statistics see it: pings x samples of grey levels (0-255, as
//! SAM's pipeline stored them), index 0 at nadir; plus the box smoothing several figures use.
//!
//! Plain data and pure functions; knows nothing of where the pings came from.

/// Why a waterfall cannot be measured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImageError {
    #[error(
        "a side image of {pings} pings x {samples} samples needs {expected} values, got {got}"
    )]
    Size {
        pings: usize,
        samples: usize,
        expected: usize,
        got: usize,
    },
    #[error("port has {port} pings x {port_samples} samples, starboard {starboard} x {starboard_samples}: both sides must match")]
    Sides {
        port: usize,
        port_samples: usize,
        starboard: usize,
        starboard_samples: usize,
    },
    #[error("a waterfall needs at least {min} samples a ping, got {got}")]
    TooShort { min: usize, got: usize },
}

/// One side's pings, row-major (ping, sample), grey levels.
#[derive(Debug, Clone, PartialEq)]
pub struct SideImage {
    pings: usize,
    samples: usize,
    data: Vec<f32>,
}

impl SideImage {
    /// An image from row-major grey levels; the length must be `pings x samples`.
    pub fn new(pings: usize, samples: usize, data: Vec<f32>) -> Result<SideImage, ImageError> {
        if data.len() != pings * samples {
            return Err(ImageError::Size {
                pings,
                samples,
                expected: pings * samples,
                got: data.len(),
            });
        }
        Ok(SideImage {
            pings,
            samples,
            data,
        })
    }

    pub fn pings(&self) -> usize {
        self.pings
    }

    pub fn samples(&self) -> usize {
        self.samples
    }

    /// One ping's samples, nadir first.
    pub fn row(&self, ping: usize) -> &[f32] {
        &self.data[ping * self.samples..(ping + 1) * self.samples]
    }

    pub fn at(&self, ping: usize, sample: usize) -> f32 {
        self.data[ping * self.samples + sample]
    }

    /// Pings `from..to` as a new image.
    pub fn rows(&self, from: usize, to: usize) -> SideImage {
        let (from, to) = (
            from.min(self.pings),
            to.min(self.pings).max(from.min(self.pings)),
        );
        SideImage {
            pings: to - from,
            samples: self.samples,
            data: self.data[from * self.samples..to * self.samples].to_vec(),
        }
    }
}

/// Mean over a `rows` x `cols` box centred on every value, the border repeated beyond the edges
/// (as numpy's edge padding); `rows` and `cols` odd.
pub fn box_smooth(img: &SideImage, rows: usize, cols: usize) -> Vec<f64> {
    let (h, w) = (img.pings, img.samples);
    let (hr, hc) = (rows / 2, cols / 2);
    let (ph, pw) = (h + 2 * hr, w + 2 * hc);
    // Integral image of the padded image, one row and column of zeros in front.
    let mut integral = vec![0.0f64; (ph + 1) * (pw + 1)];
    for i in 0..ph {
        let src_r = i.saturating_sub(hr).min(h.saturating_sub(1));
        let mut row_sum = 0.0;
        for j in 0..pw {
            let src_c = j.saturating_sub(hc).min(w.saturating_sub(1));
            row_sum += img.at(src_r, src_c) as f64;
            integral[(i + 1) * (pw + 1) + j + 1] = integral[i * (pw + 1) + j + 1] + row_sum;
        }
    }
    let area = (rows * cols) as f64;
    let mut out = vec![0.0; h * w];
    for i in 0..h {
        for j in 0..w {
            let (r0, r1, c0, c1) = (i, i + rows, j, j + cols);
            let s = integral[r1 * (pw + 1) + c1]
                - integral[r0 * (pw + 1) + c1]
                - integral[r1 * (pw + 1) + c0]
                + integral[r0 * (pw + 1) + c0];
            out[i * w + j] = s / area;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wrong_size_is_refused_with_the_sizes() {
        let err = SideImage::new(2, 3, vec![0.0; 5]).unwrap_err();
        assert_eq!(
            err,
            ImageError::Size {
                pings: 2,
                samples: 3,
                expected: 6,
                got: 5
            }
        );
    }

    #[test]
    fn box_smoothing_repeats_the_border() {
        let img = SideImage::new(2, 3, vec![0.0, 3.0, 6.0, 0.0, 3.0, 6.0]).unwrap();
        let s = box_smooth(&img, 1, 3);
        // First column: (0 + 0 + 3) / 3; middle: (0 + 3 + 6) / 3; last: (3 + 6 + 6) / 3.
        assert_eq!(&s[..3], &[1.0, 3.0, 5.0]);
        let s = box_smooth(&img, 3, 1);
        assert_eq!(&s[..3], &[0.0, 3.0, 6.0]);
    }
}
