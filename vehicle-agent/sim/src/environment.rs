//! The sea around the farm: a flat or sloped seabed and a water current (constant plus a slow
//! variation). Pure functions of position and time; it never touches the vehicle.

use super::scenario::EnvironmentSpec;

/// Seabed and current of one scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Environment {
    /// Depth at the reference point (the farm centre).
    depth_at_ref_m: f64,
    ref_n_m: f64,
    ref_e_m: f64,
    /// Depth gained per metre north / east (the slope's gradient).
    grad_n: f64,
    grad_e: f64,
    current_n_mps: f64,
    current_e_mps: f64,
    variation_mps: f64,
    period_s: f64,
}

/// Seabed never shallower than this, so the vehicle always has water above a slope's high side.
const MIN_SEABED_DEPTH_M: f64 = 1.0;

impl Environment {
    /// The environment of a scenario, with the seabed's reference depth at (`ref_n_m`, `ref_e_m`).
    pub fn new(spec: &EnvironmentSpec, ref_n_m: f64, ref_e_m: f64) -> Self {
        let slope = spec.seabed_slope_deg.to_radians().tan();
        let dir = spec.seabed_downhill_deg.to_radians();
        Environment {
            depth_at_ref_m: spec.seabed_depth_m,
            ref_n_m,
            ref_e_m,
            grad_n: slope * dir.cos(),
            grad_e: slope * dir.sin(),
            current_n_mps: spec.current_n_mps,
            current_e_mps: spec.current_e_mps,
            variation_mps: spec.current_variation_mps,
            period_s: spec.current_period_s.max(1.0),
        }
    }

    /// Water depth (seabed below the surface) at a point, m.
    pub fn seabed_depth_m(&self, n_m: f64, e_m: f64) -> f64 {
        let d = self.depth_at_ref_m
            + self.grad_n * (n_m - self.ref_n_m)
            + self.grad_e * (e_m - self.ref_e_m);
        d.max(MIN_SEABED_DEPTH_M)
    }

    /// The seabed's gradient (depth gained per metre north, per metre east).
    pub fn seabed_gradient(&self) -> (f64, f64) {
        (self.grad_n, self.grad_e)
    }

    /// Water current (north, east) at a time, m/s. The slow variation is two sinusoids out of
    /// phase, so the current turns and pulses over `current_period_s`.
    pub fn current_mps(&self, t_s: f64) -> (f64, f64) {
        if self.variation_mps == 0.0 {
            return (self.current_n_mps, self.current_e_mps);
        }
        let phase = std::f64::consts::TAU * t_s / self.period_s;
        (
            self.current_n_mps + self.variation_mps * phase.sin(),
            self.current_e_mps + self.variation_mps * (0.7 * phase + 1.0).cos(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sloped_seabed_deepens_downhill() {
        let spec = EnvironmentSpec {
            seabed_slope_deg: 5.0,
            seabed_downhill_deg: 90.0,
            ..EnvironmentSpec::default()
        };
        let env = Environment::new(&spec, 0.0, 0.0);
        assert!((env.seabed_depth_m(0.0, 0.0) - 15.0).abs() < 1e-12);
        let d = env.seabed_depth_m(0.0, 10.0) - 15.0;
        assert!((d - 10.0 * 5f64.to_radians().tan()).abs() < 1e-9);
        assert!(env.seabed_depth_m(100.0, 0.0) == 15.0);
    }

    #[test]
    fn current_varies_slowly_around_its_mean() {
        let spec = EnvironmentSpec {
            current_n_mps: 0.2,
            current_variation_mps: 0.05,
            ..EnvironmentSpec::default()
        };
        let env = Environment::new(&spec, 0.0, 0.0);
        let (mut sum, n) = (0.0, 6000);
        for i in 0..n {
            let (cn, _) = env.current_mps(i as f64 * 0.1);
            assert!((cn - 0.2).abs() <= 0.05 + 1e-12);
            sum += cn;
        }
        assert!((sum / n as f64 - 0.2).abs() < 0.005);
    }
}
