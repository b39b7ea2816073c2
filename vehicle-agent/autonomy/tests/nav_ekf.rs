//! Specification of the dead-reckoning EKF against synthetic sensor streams generated from a
//! known trajectory (seeded noise and bias at SAM-like rates: IMU 50 Hz, compass 10 Hz, DVL and
//! depth 5 Hz, GPS 1 Hz at the surface).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use autonomy::nav::{Applied, Ekf, NavConfig};
use hardware::{
    CompassReading, DepthReading, DvlReading, GpsFix, ImuReading, SensorReading, Stamped,
};
use protocol::geo::LocalFrame;

/// The states this synthetic world knows the truth of: position, depth, heading, body velocity,
/// yaw-gyro bias (its compass has no bias and its GPS no wander; see `synthetic_config`).
const SYNTH_DIM: usize = 8;

/// The filter's configuration matched to this synthetic world: no compass bias to learn
/// (sigma 1e-4 rad) and GPS noise that is white.
fn synthetic_config() -> NavConfig {
    NavConfig {
        init_compass_bias_std_rad: 1e-4,
        compass_bias_walk_density: 0.0,
        gps_wander_std_m: 0.0,
        ..NavConfig::default()
    }
}
use hardware::pose::{wrap_angle, PoseEstimate};

const ORIGIN: LocalFrame = LocalFrame {
    lat: 58.249721,
    lon: 11.44624,
};
/// Truth integration step, s (the IMU samples every 4th step).
const DT_S: f64 = 0.005;

/// Noise levels of the synthetic sensors (one sigma), matched to `synthetic_config()`.
#[derive(Clone, Copy)]
struct Noise {
    gyro_radps: f64,
    compass_rad: f64,
    dvl_mps: f64,
    depth_m: f64,
    gps_m: f64,
}

const NOISE: Noise = Noise {
    gyro_radps: 7.0e-4 * 7.0710678,
    compass_rad: 0.02,
    dvl_mps: 0.01,
    depth_m: 0.02,
    gps_m: 1.0,
};

/// The true state: position, heading, body velocity over ground, gyro bias.
#[derive(Clone, Copy, Debug)]
struct Truth {
    t_s: f64,
    n: f64,
    e: f64,
    d: f64,
    psi: f64,
    u: f64,
    v: f64,
    w: f64,
    bias: f64,
}

impl Truth {
    fn vector(&self) -> [f64; SYNTH_DIM] {
        [
            self.n, self.e, self.d, self.psi, self.u, self.v, self.w, self.bias,
        ]
    }
}

/// A scenario: a deterministic manoeuvre profile plus optional model-matched random walks.
struct Scenario {
    duration_s: f64,
    /// Yaw rate and surge/depth-rate profiles of time.
    yaw_rate: fn(f64) -> f64,
    surge: fn(f64) -> f64,
    depth_rate: fn(f64) -> f64,
    /// Uniform current (north, east) the vehicle is carried by, m/s.
    current: (f64, f64),
    /// DVL silent in this window, s.
    dvl_gap: Option<(f64, f64)>,
    /// Random walks with the filter's own densities (for consistency tests).
    model_walks: bool,
}

struct Run {
    truth: Vec<Truth>,
    readings: Vec<Stamped<SensorReading>>,
}

fn gauss(rng: &mut ChaCha8Rng, std: f64) -> f64 {
    Normal::new(0.0, std).expect("valid sigma").sample(rng)
}

/// Generate truth at 200 Hz and sensor readings at their rates.
fn generate(sc: &Scenario, seed: u64, start: Truth) -> Run {
    generate_with(sc, seed, start, &synthetic_config())
}

/// [`generate`] with the random walks of `cfg`.
fn generate_with(sc: &Scenario, seed: u64, start: Truth, cfg: &NavConfig) -> Run {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = start;
    // Extra body-velocity wander (model-matched random walk), on top of the profile.
    let (mut du, mut dv, mut dw) = (0.0, 0.0, 0.0);
    let steps = (sc.duration_s / DT_S).round() as u64;
    let mut truth = Vec::with_capacity(steps as usize + 1);
    let mut readings = Vec::new();
    for k in 0..=steps {
        let t = k as f64 * DT_S;
        x.t_s = t;
        // Body velocity over ground: water-relative surge plus the current seen in the body frame.
        let (s, c) = x.psi.sin_cos();
        let (cn, ce) = sc.current;
        x.u = (sc.surge)(t) + du + c * cn + s * ce;
        x.v = dv - s * cn + c * ce;
        x.w = (sc.depth_rate)(t) + dw;
        truth.push(x);
        let r_true = (sc.yaw_rate)(t);
        // Sensors.
        if k % 4 == 0 {
            readings.push(Stamped {
                t_s: t,
                reading: SensorReading::Imu(ImuReading {
                    gyro_radps: [
                        gauss(&mut rng, NOISE.gyro_radps),
                        gauss(&mut rng, NOISE.gyro_radps),
                        r_true + x.bias + gauss(&mut rng, NOISE.gyro_radps),
                    ],
                    accel_mps2: [0.0, 0.0, -9.81],
                    roll_rad: 0.0,
                    pitch_rad: 0.0,
                }),
            });
        }
        if k % 20 == 0 {
            readings.push(Stamped {
                t_s: t,
                reading: SensorReading::Compass(CompassReading {
                    heading_rad: wrap_angle(x.psi + gauss(&mut rng, NOISE.compass_rad)),
                }),
            });
        }
        if k % 40 == 0 {
            let in_gap = sc.dvl_gap.is_some_and(|(a, b)| t >= a && t < b);
            if !in_gap {
                readings.push(Stamped {
                    t_s: t,
                    reading: SensorReading::Dvl(DvlReading {
                        velocity_mps: [
                            x.u + gauss(&mut rng, NOISE.dvl_mps),
                            x.v + gauss(&mut rng, NOISE.dvl_mps),
                            x.w + gauss(&mut rng, NOISE.dvl_mps),
                        ],
                        altitude_m: 100.0 - x.d,
                    }),
                });
            }
            readings.push(Stamped {
                t_s: t,
                reading: SensorReading::Depth(DepthReading {
                    depth_m: x.d + gauss(&mut rng, NOISE.depth_m),
                }),
            });
        }
        if k % 200 == 0 && x.d < 0.3 {
            let (lat, lon) = ORIGIN.to_geo(
                x.n + gauss(&mut rng, NOISE.gps_m),
                x.e + gauss(&mut rng, NOISE.gps_m),
            );
            readings.push(Stamped {
                t_s: t,
                reading: SensorReading::Gps(GpsFix {
                    lat,
                    lon,
                    std_m: NOISE.gps_m,
                }),
            });
        }
        // Propagate the truth (exact kinematics, level attitude).
        x.n += (c * x.u - s * x.v) * DT_S;
        x.e += (s * x.u + c * x.v) * DT_S;
        x.d = (x.d + x.w * DT_S).max(0.0);
        x.psi = wrap_angle(x.psi + r_true * DT_S);
        if sc.model_walks {
            let sq = DT_S.sqrt();
            du += gauss(&mut rng, cfg.horizontal_velocity_walk_density * sq);
            dv += gauss(&mut rng, cfg.horizontal_velocity_walk_density * sq);
            dw += gauss(&mut rng, cfg.vertical_velocity_walk_density * sq);
            x.bias += gauss(&mut rng, cfg.gyro_bias_walk_density * sq);
            x.n += gauss(&mut rng, cfg.position_walk_density * sq);
            x.e += gauss(&mut rng, cfg.position_walk_density * sq);
        }
    }
    Run { truth, readings }
}

/// A pose the filter starts from, and the matching truth drawn from the stated uncertainty.
fn start_pair(seed: u64, depth_m: f64) -> (PoseEstimate, Truth) {
    let cfg = synthetic_config();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let pos_std = 1.0;
    let head_std = 0.05;
    let est = PoseEstimate {
        north_m: 0.0,
        east_m: 0.0,
        depth_m,
        heading_rad: 0.3,
        u_mps: 1.0,
        cov_ne_m2: [[pos_std * pos_std, 0.0], [0.0, pos_std * pos_std]],
        heading_var_rad2: head_std * head_std,
        ..PoseEstimate::default()
    };
    let truth = Truth {
        t_s: 0.0,
        n: gauss(&mut rng, pos_std),
        e: gauss(&mut rng, pos_std),
        d: depth_m + gauss(&mut rng, cfg.init_depth_std_m).abs().min(0.5),
        psi: 0.3 + gauss(&mut rng, head_std),
        u: 1.0,
        v: 0.0,
        w: 0.0,
        bias: gauss(&mut rng, cfg.init_gyro_bias_std_radps),
    };
    (est, truth)
}

/// Replay `run` through a filter, calling `each` at every truth step (200 Hz).
fn replay(run: &Run, initial: PoseEstimate, each: impl FnMut(&Ekf, &Truth)) -> Ekf {
    replay_with(run, initial, synthetic_config(), each)
}

fn replay_with(
    run: &Run,
    initial: PoseEstimate,
    cfg: NavConfig,
    mut each: impl FnMut(&Ekf, &Truth),
) -> Ekf {
    let mut ekf = Ekf::new(cfg, ORIGIN, Some(initial));
    let mut next = 0;
    for truth in &run.truth {
        while next < run.readings.len() && run.readings[next].t_s <= truth.t_s {
            ekf.handle(&run.readings[next])
                .expect("synthetic readings are valid");
            next += 1;
        }
        ekf.predict_to(truth.t_s);
        each(&ekf, truth);
    }
    ekf
}

fn horizontal_error(ekf: &Ekf, truth: &Truth) -> f64 {
    let est = ekf.estimate();
    (est.north_m - truth.n).hypot(est.east_m - truth.e)
}

/// Lawn-mower: 100 s legs at 1 m/s with 180-degree turns of 20 s, at 2 m depth.
fn lawnmower_yaw(t: f64) -> f64 {
    let phase = t % 120.0;
    if phase >= 100.0 {
        std::f64::consts::PI / 20.0
            * if (t / 120.0) as i64 % 2 == 0 {
                1.0
            } else {
                -1.0
            }
    } else {
        0.0
    }
}
fn surge_varying(t: f64) -> f64 {
    1.0 + 0.15 * (std::f64::consts::TAU * t / 90.0).sin()
}
fn constant_surge(_: f64) -> f64 {
    1.0
}
fn no_depth_rate(_: f64) -> f64 {
    0.0
}

fn submerged_run(dvl_gap: Option<(f64, f64)>, duration_s: f64) -> Scenario {
    Scenario {
        duration_s,
        yaw_rate: lawnmower_yaw,
        surge: surge_varying,
        depth_rate: no_depth_rate,
        current: (0.05, 0.1),
        dvl_gap,
        model_walks: false,
    }
}

#[test]
fn dead_reckoning_drift_with_dvl_is_under_one_percent_of_distance() {
    for seed in 1..=5 {
        let run = generate(&submerged_run(None, 600.0), seed, start_pair(seed, 2.0).1);
        let (mut est, _) = start_pair(seed, 2.0);
        // Start exactly at the truth so the drift is the filter's, not the initial error's.
        let t0 = run.truth[0];
        est.north_m = t0.n;
        est.east_m = t0.e;
        est.heading_rad = t0.psi;
        est.depth_m = t0.d;
        let mut distance = 0.0;
        let mut prev = (t0.n, t0.e);
        let ekf = replay(&run, est, |_, t| {
            distance += (t.n - prev.0).hypot(t.e - prev.1);
            prev = (t.n, t.e);
        });
        let last = run.truth.last().expect("truth");
        let err = horizontal_error(&ekf, last);
        let drift = err / distance;
        println!(
            "seed {seed}: drift {:.3} % over {distance:.0} m ({err:.2} m)",
            100.0 * drift
        );
        assert!(
            drift <= 0.01,
            "seed {seed}: drift {:.3} % of {distance:.0} m",
            100.0 * drift
        );
        assert!(distance > 500.0);
    }
}

#[test]
fn dvl_dropout_grows_error_and_covariance_then_recovers() {
    for seed in 11..=14 {
        let gap = (200.0, 260.0);
        let run = generate(
            &submerged_run(Some(gap), 400.0),
            seed,
            start_pair(seed, 2.0).1,
        );
        let mut at = std::collections::BTreeMap::new();
        let mut peak_vel_err: f64 = 0.0;
        let mut after_vel_err: f64 = 0.0;
        let ekf = replay(&run, start_pair(seed, 2.0).0, |ekf, t| {
            let key = (t.t_s * 1000.0).round() as i64;
            if [199_000, 260_000, 320_000, 400_000].contains(&key) {
                at.insert(
                    key,
                    (horizontal_error(ekf, t), ekf.estimate().position_std_m()),
                );
            }
            let x = ekf.state();
            let vel_err = (x[4] - t.u).hypot(x[5] - t.v);
            if t.t_s >= gap.0 && t.t_s < gap.1 {
                peak_vel_err = peak_vel_err.max(vel_err);
            }
            if t.t_s >= gap.1 + 20.0 {
                after_vel_err = after_vel_err.max(vel_err);
            }
        });
        let (e_before, s_before) = at[&199_000];
        let (e_gap, s_gap) = at[&260_000];
        let (e_after, s_after) = at[&320_000];
        println!(
            "seed {seed}: err {e_before:.2} -> {e_gap:.2} -> {e_after:.2} m, std {s_before:.2} -> {s_gap:.2} -> {s_after:.2} m, vel err peak {peak_vel_err:.3} after {after_vel_err:.3}"
        );
        assert!(e_gap > e_before + 0.2, "error must grow without the DVL");
        assert!(
            s_gap > s_before + 0.5,
            "covariance must grow without the DVL"
        );
        // The error stays within the filter's own 3-sigma bound: degraded, not corrupted.
        assert!(e_gap < 3.0 * s_gap);
        // Once the DVL is back the velocity is re-acquired and the growth stops.
        assert!(
            after_vel_err < 0.05,
            "velocity re-acquired, got {after_vel_err}"
        );
        assert!(
            s_after - s_gap < 0.1 * (s_gap - s_before),
            "covariance growth slows after the gap"
        );
        assert!(e_after < e_gap + 0.3);
        assert_eq!(
            ekf.rejected().dvl,
            0,
            "no DVL reading should be gated after a gap"
        );
    }
}

fn surface_after(t: f64) -> f64 {
    // Dive at 0.1 m/s... hold 2 m ... surface from 300 s.
    if t < 20.0 {
        0.1
    } else if (300.0..320.0).contains(&t) {
        -0.2
    } else {
        0.0
    }
}

#[test]
fn gps_fix_at_the_surface_pulls_the_estimate_back() {
    for seed in 21..=24 {
        let sc = Scenario {
            duration_s: 380.0,
            yaw_rate: lawnmower_yaw,
            surge: surge_varying,
            depth_rate: surface_after,
            current: (0.05, 0.1),
            dvl_gap: Some((100.0, 250.0)),
            model_walks: false,
        };
        let (est, mut t0) = start_pair(seed, 0.0);
        t0.d = 0.0;
        let run = generate(&sc, seed, t0);
        let mut before = (0.0, 0.0);
        let mut after = (0.0, 0.0);
        let ekf = replay(&run, est, |ekf, t| {
            let key = (t.t_s * 1000.0).round() as i64;
            if key == 299_000 {
                before = (horizontal_error(ekf, t), ekf.estimate().position_std_m());
            }
            if key == 380_000 {
                after = (horizontal_error(ekf, t), ekf.estimate().position_std_m());
            }
        });
        println!(
            "seed {seed}: before surfacing err {:.2} std {:.2}; after GPS err {:.2} std {:.2}",
            before.0, before.1, after.0, after.1
        );
        assert!(before.0 > 2.0, "the DVL gap should have left a large error");
        assert!(
            after.0 < 1.5,
            "GPS must pull the estimate back, error {:.2}",
            after.0
        );
        assert!(after.1 < 0.5 * before.1);
        assert!(ekf.rejected().gps <= 2);
    }
}

/// Chi-square quantile by the Wilson-Hilferty approximation (accurate to <1 % for k > 30).
fn chi2_quantile(p_z: f64, k: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + p_z * a.sqrt()).powi(3)
}

#[test]
fn nees_stays_within_its_95_percent_bounds_over_seeded_runs() {
    const RUNS: usize = 20;
    const DURATION_S: f64 = 300.0;
    let sc = Scenario {
        duration_s: DURATION_S,
        // Only what the filter models: unmodelled current rotation and speed profiles would be
        // (correctly) seen as inconsistency.
        yaw_rate: lawnmower_yaw,
        surge: constant_surge,
        depth_rate: no_depth_rate,
        current: (0.0, 0.0),
        dvl_gap: Some((150.0, 190.0)),
        model_walks: true,
    };
    let samples = DURATION_S as usize; // one NEES value per second
                                       // A gentler vertical wander than the default, so the true depth stays far from the surface.
    let cfg = NavConfig {
        vertical_velocity_walk_density: 0.005,
        ..synthetic_config()
    };
    let mut sum = vec![0.0; samples];
    let mut per_state = [0.0; SYNTH_DIM];
    for seed in 0..RUNS as u64 {
        // Deep water, so the vertical random walk never meets the surface (which the filter
        // does not model).
        let (est, truth0) = start_pair(100 + seed, 50.0);
        let truth0 = Truth { d: 50.0, ..truth0 };
        let run = generate_with(&sc, 100 + seed, truth0, &cfg);
        replay_with(&run, est, cfg.clone(), |ekf, t| {
            let key = (t.t_s * 1000.0).round() as i64;
            if key % 1000 != 500 || key as usize / 1000 >= samples {
                return;
            }
            let x = ekf.state();
            let p = ekf
                .covariance()
                .fixed_view::<SYNTH_DIM, SYNTH_DIM>(0, 0)
                .into_owned();
            let tv = t.vector();
            let mut err = nalgebra::SVector::<f64, SYNTH_DIM>::zeros();
            for i in 0..SYNTH_DIM {
                err[i] = x[i] - tv[i];
            }
            err[3] = wrap_angle(err[3]);
            let nees = (err.transpose() * p.try_inverse().expect("P invertible") * err)[(0, 0)];
            sum[key as usize / 1000] += nees;
            for i in 0..SYNTH_DIM {
                per_state[i] += err[i] * err[i] / p[(i, i)];
            }
        });
    }
    let k = (RUNS * SYNTH_DIM) as f64;
    let lo = chi2_quantile(-1.959964, k) / RUNS as f64;
    let hi = chi2_quantile(1.959964, k) / RUNS as f64;
    let inside = sum.iter().filter(|s| {
        let m = *s / RUNS as f64;
        m >= lo && m <= hi
    });
    let fraction = inside.count() as f64 / samples as f64;
    let mean: f64 = sum.iter().sum::<f64>() / (samples * RUNS) as f64;
    let per_state: Vec<String> = per_state
        .iter()
        .map(|v| format!("{:.2}", v / (samples * RUNS) as f64))
        .collect();
    println!(
        "per-state normalised squared error: {}",
        per_state.join(" ")
    );
    println!(
        "average NEES {mean:.2} (dim {SYNTH_DIM}), bounds [{lo:.2}, {hi:.2}], inside {:.1} %",
        100.0 * fraction
    );
    assert!(
        fraction >= 0.90,
        "only {:.1} % of epochs inside the 95 % bounds",
        100.0 * fraction
    );
}

#[test]
fn outliers_are_gated_and_counted_without_moving_the_estimate() {
    let run = generate(&submerged_run(None, 60.0), 7, start_pair(7, 2.0).1);
    let mut ekf = replay(&run, start_pair(7, 2.0).0, |_, _| {});
    let before = ekf.estimate();
    let counts_before = ekf.rejected();
    let t = ekf.time_s();
    let bad = [
        SensorReading::Dvl(DvlReading {
            velocity_mps: [4.0, -3.0, 1.0],
            altitude_m: 13.0,
        }),
        SensorReading::Compass(CompassReading {
            heading_rad: wrap_angle(before.heading_rad + 1.5),
        }),
        SensorReading::Depth(DepthReading {
            depth_m: before.depth_m + 5.0,
        }),
    ];
    for reading in bad {
        let what = format!("{reading:?}");
        assert_eq!(
            ekf.handle(&Stamped { t_s: t, reading }).expect("finite"),
            Applied::Gated,
            "{what} with {:?}",
            ekf.rejected()
        );
    }
    let after = ekf.estimate();
    println!("gated before the outliers: {counts_before:?}");
    assert_eq!(ekf.rejected().dvl, counts_before.dvl + 1);
    assert_eq!(ekf.rejected().compass, counts_before.compass + 1);
    assert_eq!(ekf.rejected().depth, counts_before.depth + 1);
    assert!(
        (after.north_m - before.north_m).abs() < 1e-9 && (after.u_mps - before.u_mps).abs() < 1e-9
    );
}

#[test]
fn non_finite_and_stale_readings_are_refused_with_a_named_error() {
    let mut ekf = Ekf::new(NavConfig::default(), ORIGIN, None);
    ekf.predict_to(10.0);
    let nan = Stamped {
        t_s: 10.0,
        reading: SensorReading::Depth(DepthReading { depth_m: f64::NAN }),
    };
    assert!(matches!(
        ekf.handle(&nan),
        Err(autonomy::nav::NavError::NonFinite { .. })
    ));
    let old = Stamped {
        t_s: 1.0,
        reading: SensorReading::Depth(DepthReading { depth_m: 1.0 }),
    };
    assert!(matches!(
        ekf.handle(&old),
        Err(autonomy::nav::NavError::Stale { .. })
    ));
    let bad_gps = Stamped {
        t_s: 10.0,
        reading: SensorReading::Gps(GpsFix {
            lat: 95.0,
            lon: 0.0,
            std_m: 1.0,
        }),
    };
    assert!(matches!(
        ekf.handle(&bad_gps),
        Err(autonomy::nav::NavError::BadGpsPosition { .. })
    ));
}

#[test]
fn gps_under_water_is_ignored() {
    let mut ekf = Ekf::new(
        NavConfig::default(),
        ORIGIN,
        Some(PoseEstimate {
            depth_m: 3.0,
            ..PoseEstimate::default()
        }),
    );
    let (lat, lon) = ORIGIN.to_geo(5.0, 5.0);
    let fix = Stamped {
        t_s: 0.1,
        reading: SensorReading::Gps(GpsFix {
            lat,
            lon,
            std_m: 1.0,
        }),
    };
    assert_eq!(ekf.handle(&fix).expect("valid"), Applied::Ignored);
}

#[test]
fn without_an_initial_pose_the_first_gps_and_compass_fix_the_estimate() {
    // White GPS noise: with the default 1.5 m wander the filter (rightly) stays at ~1.5 m.
    let mut ekf = Ekf::new(synthetic_config(), ORIGIN, None);
    let (lat, lon) = ORIGIN.to_geo(40.0, -25.0);
    for k in 0..5 {
        let t = 0.2 * k as f64;
        ekf.handle(&Stamped {
            t_s: t,
            reading: SensorReading::Depth(DepthReading { depth_m: 0.0 }),
        })
        .expect("ok");
        ekf.handle(&Stamped {
            t_s: t,
            reading: SensorReading::Compass(CompassReading { heading_rad: 2.0 }),
        })
        .expect("ok");
        ekf.handle(&Stamped {
            t_s: t,
            reading: SensorReading::Gps(GpsFix {
                lat,
                lon,
                std_m: 1.0,
            }),
        })
        .expect("ok");
    }
    let est = ekf.estimate();
    assert!(
        (est.north_m - 40.0).abs() < 1.0 && (est.east_m + 25.0).abs() < 1.0,
        "{est:?}"
    );
    assert!((est.heading_rad - 2.0).abs() < 0.05);
    assert!(est.position_std_m() < 1.0);
}

#[test]
fn persistent_gps_disagreement_reanchors_the_position() {
    // A filter wrongly confident 500 m away: the gate refuses a few fixes, then re-anchors.
    let start = PoseEstimate {
        cov_ne_m2: [[0.01, 0.0], [0.0, 0.01]],
        ..PoseEstimate::default()
    };
    let mut ekf = Ekf::new(NavConfig::default(), ORIGIN, Some(start));
    let (lat, lon) = ORIGIN.to_geo(500.0, 0.0);
    for k in 0..10 {
        let _ = ekf.handle(&Stamped {
            t_s: k as f64,
            reading: SensorReading::Gps(GpsFix {
                lat,
                lon,
                std_m: 1.0,
            }),
        });
    }
    assert!((ekf.estimate().north_m - 500.0).abs() < 2.0);
    assert_eq!(ekf.rejected().gps, 5);
}

#[test]
fn a_compass_bias_from_a_previous_calibration_is_subtracted_from_the_compass() {
    let bias = 0.03;
    let cfg = NavConfig {
        compass_bias_rad: bias,
        init_compass_bias_std_rad: 1e-3,
        ..NavConfig::default()
    };
    let mut ekf = Ekf::new(cfg, ORIGIN, None);
    for k in 0..50 {
        ekf.handle(&Stamped {
            t_s: 0.1 * k as f64,
            reading: SensorReading::Compass(CompassReading { heading_rad: 1.0 }),
        })
        .expect("ok");
    }
    assert!((ekf.estimate().heading_rad - (1.0 - bias)).abs() < 2e-3);
    assert!((ekf.compass_bias_rad() - bias).abs() < 1e-3);
    // Compass readings alone cannot tell bias from heading: the sigma stays the prior's.
    assert!(ekf.compass_bias_std_rad() < 1.1e-3);
}

#[test]
fn gps_fixes_a_second_apart_are_not_averaged_below_the_receivers_wander() {
    // A receiver reporting 2.1 m of which 1.5 m wanders slowly: a minute of fixes at rest on
    // the surface cannot give the 0.3 m that 60 independent fixes would.
    let mut ekf = Ekf::new(NavConfig::default(), ORIGIN, None);
    let (lat, lon) = ORIGIN.to_geo(10.0, 20.0);
    for k in 0..60 {
        let t = k as f64;
        for reading in [
            SensorReading::Depth(DepthReading { depth_m: 0.08 }),
            SensorReading::Compass(CompassReading { heading_rad: 0.5 }),
            SensorReading::Gps(GpsFix {
                lat,
                lon,
                std_m: 2.12,
            }),
        ] {
            ekf.handle(&Stamped { t_s: t, reading }).expect("ok");
        }
    }
    let std_m = ekf.estimate().position_std_m();
    assert!(std_m > 1.2 && std_m < 2.2, "position sigma {std_m:.2} m");
}

/// Awash with neither DVL nor GPS: a vehicle under way keeps the velocity it had (its position
/// sigma grows slowly), one that stopped its propellers drifts unknown (the surface's fast walk).
#[test]
fn awash_under_way_the_velocity_is_held_and_stopped_it_walks() {
    let awash = PoseEstimate {
        depth_m: 0.15,
        u_mps: 1.0,
        cov_ne_m2: [[0.01, 0.0], [0.0, 0.01]],
        heading_var_rad2: 1e-4,
        ..PoseEstimate::default()
    };
    let sigma_after_8_s = |propelled: bool| {
        // The velocity as well known as a DVL leaves it.
        let config = NavConfig {
            init_velocity_std_mps: 0.02,
            ..NavConfig::default()
        };
        let mut ekf = Ekf::new(config, ORIGIN, Some(awash));
        ekf.set_propelled(propelled);
        ekf.predict_to(8.0);
        ekf.estimate().position_std_m()
    };
    let (held, walked) = (sigma_after_8_s(true), sigma_after_8_s(false));
    eprintln!("position sigma after 8 s awash: under way {held:.2} m, stopped {walked:.2} m");
    assert!(held < 1.0, "under way: {held} m");
    assert!(
        walked > 2.0 * held,
        "stopped {walked} m vs under way {held} m"
    );
}
