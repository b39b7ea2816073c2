//! Cost of the EKF and the control cascade per second of vehicle time at SAM's sensor rates
//! (IMU 50 Hz, compass 10 Hz, DVL and depth 5 Hz) and 50 Hz control.
//! Run: `cargo bench -p vehicle-agent --bench nav_ekf` (or `--profile dev` to reuse the test build).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use autonomy::control::autopilot::{Autopilot, AutopilotConfig, Setpoints};
use autonomy::nav::{Ekf, NavConfig};
use hardware::pose::PoseEstimate;
use hardware::{CompassReading, DepthReading, DvlReading, ImuReading, SensorReading, Stamped};
use protocol::geo::LocalFrame;

fn one_second_of_readings(t0: f64) -> Vec<Stamped<SensorReading>> {
    let mut out = Vec::new();
    for k in 0..50 {
        let t_s = t0 + k as f64 * 0.02;
        out.push(Stamped {
            t_s,
            reading: SensorReading::Imu(ImuReading {
                gyro_radps: [0.0, 0.0, 0.01],
                accel_mps2: [0.0, 0.0, -9.81],
                roll_rad: 0.0,
                pitch_rad: 0.0,
            }),
        });
        if k % 5 == 0 {
            out.push(Stamped {
                t_s,
                reading: SensorReading::Compass(CompassReading {
                    heading_rad: 0.01 * t_s,
                }),
            });
        }
        if k % 10 == 0 {
            out.push(Stamped {
                t_s,
                reading: SensorReading::Dvl(DvlReading {
                    velocity_mps: [1.0, 0.0, 0.0],
                    altitude_m: 10.0,
                }),
            });
            out.push(Stamped {
                t_s,
                reading: SensorReading::Depth(DepthReading { depth_m: 2.0 }),
            });
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let origin = LocalFrame::new(58.25, 11.45);
    c.bench_function("ekf_one_second_of_sensors", |b| {
        let mut ekf = Ekf::new(
            NavConfig::default(),
            origin,
            Some(PoseEstimate {
                u_mps: 1.0,
                depth_m: 2.0,
                ..PoseEstimate::default()
            }),
        );
        let mut t0 = 0.0;
        b.iter(|| {
            for r in one_second_of_readings(t0) {
                let _ = black_box(ekf.handle(&r));
            }
            t0 += 1.0;
            black_box(ekf.estimate())
        })
    });
    c.bench_function("autopilot_one_second_at_50_hz", |b| {
        let mut ap = Autopilot::new(AutopilotConfig::default());
        let pose = PoseEstimate {
            u_mps: 0.9,
            depth_m: 1.8,
            heading_rad: 0.2,
            ..PoseEstimate::default()
        };
        let sp = Setpoints {
            heading_rad: 0.0,
            depth_m: 2.0,
            speed_mps: 1.0,
        };
        let mut t0 = 0.0;
        b.iter(|| {
            for k in 0..50 {
                black_box(ap.update(t0 + k as f64 * 0.02, black_box(&pose), sp));
            }
            t0 += 1.0;
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
