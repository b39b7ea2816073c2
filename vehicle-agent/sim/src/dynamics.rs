//! SAM-like vehicle dynamics: surge with quadratic drag, sway and heave with cross-flow drag and
//! hull lift, yaw from thrust vectoring, depth from pitch (thrust vectoring, variable buoyancy in
//! the nose, metacentric restoring), actuators with their own lags, and advection by the current.
//!
//! A reduced Fossen-style model in the body frame, integrated with semi-implicit Euler at the
//! caller's fixed step. Roll is held at zero (SAM's counter-rotating propellers cancel the torque
//! and its rotating weights trim roll). It never reads the farm or any sensor.

use hardware::pose::wrap_angle;
use hardware::{ActuatorCommand, RPM_LIMIT, THRUST_VECTOR_LIMIT_RAD};

/// Standard gravity, m/s^2.
pub const GRAVITY_MPS2: f64 = 9.81;
/// Sea water density, kg/m^3.
pub const SEAWATER_DENSITY_KGPM3: f64 = 1025.0;

/// Physical parameters of the vehicle. Defaults are SAM's where public (sam-system.md), else
/// estimated from its hull (1.4 m x 0.16 m) as noted.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleParams {
    /// Dry mass (sam_common fossen.py: 15.4 kg).
    pub mass_kg: f64,
    /// Added mass in surge (slender body: about 10 % of the mass; estimated).
    pub added_mass_surge_kg: f64,
    /// Added mass in sway and heave (slender-body theory rho*pi*r^2*L for r 0.08 m, L 1.4 m).
    pub added_mass_cross_kg: f64,
    /// Pitch and yaw inertia with added inertia (m L^2/12 plus slender-body added inertia).
    pub inertia_kgm2: f64,
    /// Quadratic surge drag, N/(m/s)^2: 0.5 rho Cd A with Cd 0.29 on the 0.02 m^2 frontal area,
    /// which with `thrust_n_per_rpm2` gives SAM's 2.5 m/s at 1525 rpm.
    pub drag_surge_quadratic: f64,
    /// Linear surge drag (skin friction at low speed), N/(m/s).
    pub drag_surge_linear: f64,
    /// Quadratic cross-flow drag in sway and heave, N/(m/s)^2 (0.5 rho Cd 1.0 L D).
    pub drag_cross_quadratic: f64,
    /// Hull lift against sideslip and heave, N per (m/s forward x m/s across).
    pub hull_lift: f64,
    /// Yaw and pitch damping proportional to speed, N m s/rad per m/s (sets the turn radius).
    pub rotation_damping_per_speed: f64,
    /// Yaw damping at zero speed, N m s/rad.
    pub yaw_damping_linear: f64,
    /// Pitch damping at zero speed, N m s/rad (hull cross-flow; damps the pendulum of the
    /// metacentric height and the bobbing of a floating vehicle to about half critical).
    pub pitch_damping_linear: f64,
    /// Quadratic yaw and pitch damping, N m s^2/rad^2.
    pub rotation_damping_quadratic: f64,
    /// Thrust of both propellers together per rpm^2 ahead, N/rpm^2 (2.5 m/s at 1525 rpm).
    pub thrust_n_per_rpm2: f64,
    /// Thrust astern relative to ahead at the same rpm.
    pub astern_efficiency: f64,
    /// Distance from the centre of gravity back to the thrust-vector pivot, m.
    pub thrust_lever_m: f64,
    /// Propeller speed first-order lag, s.
    pub rpm_time_constant_s: f64,
    /// Thrust-vector servo slew rate, rad/s.
    pub thrust_vector_rate_radps: f64,
    /// Time for the VBS piston to go from empty to full, s.
    pub vbs_stroke_time_s: f64,
    /// Net buoyancy change between neutral and either end of the VBS, N (about 0.5 kg; estimated).
    pub vbs_authority_n: f64,
    /// The VBS sits in the nose, this far ahead of the centre of gravity, m.
    pub vbs_lever_m: f64,
    /// Centre of gravity below the centre of buoyancy, m (metacentric restoring in pitch).
    pub metacentric_height_m: f64,
    /// Hull radius, m (SAM's hull is about 0.16 m across).
    pub hull_radius_m: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        let drag_surge_quadratic = 3.0;
        VehicleParams {
            mass_kg: 15.4,
            added_mass_surge_kg: 1.5,
            added_mass_cross_kg: 28.8,
            inertia_kgm2: 7.0,
            drag_surge_quadratic,
            drag_surge_linear: 0.3,
            drag_cross_quadratic: 115.0,
            hull_lift: 40.0,
            rotation_damping_per_speed: 1.1,
            yaw_damping_linear: 0.3,
            pitch_damping_linear: 6.0,
            rotation_damping_quadratic: 0.5,
            thrust_n_per_rpm2: (drag_surge_quadratic * 2.5 * 2.5 + 0.3 * 2.5) / (1525.0 * 1525.0),
            astern_efficiency: 0.6,
            thrust_lever_m: 0.6,
            rpm_time_constant_s: 0.2,
            thrust_vector_rate_radps: 1.0,
            vbs_stroke_time_s: 8.0,
            vbs_authority_n: 5.0,
            vbs_lever_m: 0.45,
            metacentric_height_m: 0.01,
            hull_radius_m: 0.08,
        }
    }
}

impl VehicleParams {
    /// Weight in water of the fully immersed hull at neutral VBS equals its buoyancy.
    pub fn weight_n(&self) -> f64 {
        self.mass_kg * GRAVITY_MPS2
    }

    /// Propeller thrust at an rpm (negative rpm: astern), N.
    pub fn thrust_n(&self, rpm: f64) -> f64 {
        let t = self.thrust_n_per_rpm2 * rpm * rpm;
        if rpm >= 0.0 {
            t
        } else {
            -self.astern_efficiency * t
        }
    }
}

/// The vehicle's true state. Velocities are relative to the water, in the body frame
/// (u forward, v starboard, w down); angles NED (pitch positive nose up).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleState {
    pub north_m: f64,
    pub east_m: f64,
    pub depth_m: f64,
    pub pitch_rad: f64,
    pub heading_rad: f64,
    pub u_mps: f64,
    pub v_mps: f64,
    pub w_mps: f64,
    pub q_radps: f64,
    pub r_radps: f64,
    /// Actuators as they are (they lag the commands).
    pub rpm: f64,
    pub thrust_yaw_rad: f64,
    pub thrust_pitch_rad: f64,
    pub vbs_fraction: f64,
    /// Specific force the last step produced, body frame, m/s^2 (what an accelerometer feels).
    pub specific_force_mps2: [f64; 3],
    /// Resting on the seabed.
    pub on_bottom: bool,
}

/// The sea as the dynamics need it at the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surroundings {
    pub current_n_mps: f64,
    pub current_e_mps: f64,
    pub seabed_depth_m: f64,
    /// Fraction of the thrust the propellers deliver (1 healthy; less when degraded).
    pub thrust_factor: f64,
}

/// The command clamped to what the hardware can do (the hardware protects itself).
pub fn clamp_command(cmd: &ActuatorCommand) -> ActuatorCommand {
    let finite_or = |v: f64, fallback: f64| if v.is_finite() { v } else { fallback };
    ActuatorCommand {
        rpm: finite_or(cmd.rpm, 0.0).clamp(-RPM_LIMIT, RPM_LIMIT),
        thrust_yaw_rad: finite_or(cmd.thrust_yaw_rad, 0.0)
            .clamp(-THRUST_VECTOR_LIMIT_RAD, THRUST_VECTOR_LIMIT_RAD),
        thrust_pitch_rad: finite_or(cmd.thrust_pitch_rad, 0.0)
            .clamp(-THRUST_VECTOR_LIMIT_RAD, THRUST_VECTOR_LIMIT_RAD),
        vbs_fraction: finite_or(cmd.vbs_fraction, 0.5).clamp(0.0, 1.0),
        sonar_on: cmd.sonar_on,
    }
}

fn slew(current: f64, target: f64, max_step: f64) -> f64 {
    current + (target - current).clamp(-max_step, max_step)
}

impl VehicleState {
    /// At rest at a position, neutral buoyancy. A depth above `hull_radius_m` means floating at
    /// the surface, hull awash (where neutral buoyancy floats).
    pub fn at_rest(
        north_m: f64,
        east_m: f64,
        depth_m: f64,
        heading_rad: f64,
        hull_radius_m: f64,
    ) -> Self {
        VehicleState {
            north_m,
            east_m,
            depth_m: depth_m.max(hull_radius_m),
            heading_rad: wrap_angle(heading_rad),
            vbs_fraction: 0.5,
            ..Default::default()
        }
    }

    /// Velocity over the ground in the body frame (u, v, w), m/s: what a DVL measures.
    pub fn ground_velocity_body(&self, current_n_mps: f64, current_e_mps: f64) -> [f64; 3] {
        let (sp, cp) = self.pitch_rad.sin_cos();
        let (sy, cy) = self.heading_rad.sin_cos();
        // Current in body axes (roll zero): R^T [cn, ce, 0].
        let cx = cp * (cy * current_n_mps + sy * current_e_mps);
        let cyb = -sy * current_n_mps + cy * current_e_mps;
        let cz = sp * (cy * current_n_mps + sy * current_e_mps);
        [self.u_mps + cx, self.v_mps + cyb, self.w_mps + cz]
    }

    /// Rate of depth change, m/s (positive descending).
    pub fn depth_rate_mps(&self) -> f64 {
        -self.pitch_rad.sin() * self.u_mps + self.pitch_rad.cos() * self.w_mps
    }

    /// Advance by `dt_s` under a (clamped) command.
    pub fn step(
        &mut self,
        cmd: &ActuatorCommand,
        p: &VehicleParams,
        sea: &Surroundings,
        dt_s: f64,
    ) {
        // Actuators.
        let lag = (dt_s / p.rpm_time_constant_s.max(dt_s)).min(1.0);
        self.rpm += (cmd.rpm - self.rpm) * lag;
        let servo = p.thrust_vector_rate_radps * dt_s;
        self.thrust_yaw_rad = slew(self.thrust_yaw_rad, cmd.thrust_yaw_rad, servo);
        self.thrust_pitch_rad = slew(self.thrust_pitch_rad, cmd.thrust_pitch_rad, servo);
        self.vbs_fraction = slew(
            self.vbs_fraction,
            cmd.vbs_fraction,
            dt_s / p.vbs_stroke_time_s.max(dt_s),
        );

        // Forces and moments in the body frame.
        let thrust = p.thrust_n(self.rpm) * sea.thrust_factor.clamp(0.0, 1.0);
        let (sdy, cdy) = self.thrust_yaw_rad.sin_cos();
        let (sdp, cdp) = self.thrust_pitch_rad.sin_cos();
        let fx_thrust = thrust * cdy * cdp;
        let fy_thrust = -thrust * sdy;
        let fz_thrust = -thrust * sdp * cdy;
        let yaw_moment_thrust = p.thrust_lever_m * thrust * sdy;
        let pitch_moment_thrust = -p.thrust_lever_m * thrust * sdp * cdy;

        // Buoyancy: the hull loses buoyancy as it emerges; the VBS (in the nose) as the nose does.
        let r = p.hull_radius_m;
        let (sp, cp) = self.pitch_rad.sin_cos();
        let immersion = ((self.depth_m + r) / (2.0 * r)).clamp(0.0, 1.0);
        let nose_depth = self.depth_m - p.vbs_lever_m * sp;
        let nose_immersion = ((nose_depth + r) / (2.0 * r)).clamp(0.0, 1.0);
        let vbs_down_n = p.vbs_authority_n * 2.0 * (self.vbs_fraction - 0.5) * nose_immersion;
        let net_down_n = p.weight_n() * (1.0 - immersion) + vbs_down_n;
        let fx_static = -net_down_n * sp;
        let fz_static = net_down_n * cp;
        let pitch_moment_static =
            -p.vbs_lever_m * vbs_down_n * cp - p.metacentric_height_m * p.weight_n() * sp;

        let (u, v, w, q, rr) = (
            self.u_mps,
            self.v_mps,
            self.w_mps,
            self.q_radps,
            self.r_radps,
        );
        let speed = u.abs();
        let m_u = p.mass_kg + p.added_mass_surge_kg;
        let m_c = p.mass_kg + p.added_mass_cross_kg;
        let fx =
            fx_thrust + fx_static - p.drag_surge_quadratic * u.abs() * u - p.drag_surge_linear * u;
        let fy = fy_thrust - p.drag_cross_quadratic * v.abs() * v - p.hull_lift * speed * v;
        let fz =
            fz_thrust + fz_static - p.drag_cross_quadratic * w.abs() * w - p.hull_lift * speed * w;
        let du = (fx + m_c * (v * rr - w * q)) / m_u;
        let dv = (fy - m_u * u * rr) / m_c;
        let dw = (fz + m_u * u * q) / m_c;
        let rot_damp = p.rotation_damping_per_speed * speed;
        let dq = (pitch_moment_thrust + pitch_moment_static
            - (rot_damp + p.pitch_damping_linear) * q
            - p.rotation_damping_quadratic * q.abs() * q)
            / p.inertia_kgm2;
        let dr = (yaw_moment_thrust
            - (rot_damp + p.yaw_damping_linear) * rr
            - p.rotation_damping_quadratic * rr.abs() * rr)
            / p.inertia_kgm2;

        // Specific force = kinematic acceleration minus gravity, body frame.
        let g = GRAVITY_MPS2;
        self.specific_force_mps2 = [
            du - rr * v + q * w + g * sp,
            dv + rr * u,
            dw - q * u - g * cp,
        ];

        // Semi-implicit Euler: velocities first, then positions with the new velocities.
        self.u_mps += du * dt_s;
        self.v_mps += dv * dt_s;
        self.w_mps += dw * dt_s;
        self.q_radps += dq * dt_s;
        self.r_radps += dr * dt_s;
        self.pitch_rad = (self.pitch_rad + self.q_radps * dt_s).clamp(-1.5, 1.5);
        self.heading_rad =
            wrap_angle(self.heading_rad + self.r_radps / self.pitch_rad.cos() * dt_s);

        let (sp, cp) = self.pitch_rad.sin_cos();
        let (sy, cy) = self.heading_rad.sin_cos();
        let (u, v, w) = (self.u_mps, self.v_mps, self.w_mps);
        let horizontal_forward = cp * u + sp * w;
        let n_rate = cy * horizontal_forward - sy * v + sea.current_n_mps;
        let e_rate = sy * horizontal_forward + cy * v + sea.current_e_mps;
        let d_rate = -sp * u + cp * w;
        self.north_m += n_rate * dt_s;
        self.east_m += e_rate * dt_s;
        self.depth_m += d_rate * dt_s;

        // The surface and the seabed are hard limits.
        let floor = sea.seabed_depth_m - r;
        self.on_bottom = self.depth_m >= floor;
        if self.on_bottom {
            self.depth_m = floor;
            if d_rate > 0.0 {
                self.w_mps -= d_rate * cp;
                self.u_mps += d_rate * sp;
            }
        }
        let ceiling = -r;
        if self.depth_m < ceiling {
            self.depth_m = ceiling;
            if d_rate < 0.0 {
                self.w_mps -= d_rate * cp;
                self.u_mps += d_rate * sp;
            }
        }
    }
}

/// Steady forward speed through the water at an rpm, level and neutral, m/s (simulated 60 s).
pub fn steady_speed_mps(p: &VehicleParams, rpm: f64) -> f64 {
    settle(p, rpm, 0.0).u_mps
}

/// Steady turn radius at an rpm with the thrust vector fully to one side, m (simulated 60 s).
pub fn min_turn_radius_m(p: &VehicleParams, rpm: f64) -> f64 {
    let s = settle(p, rpm, THRUST_VECTOR_LIMIT_RAD);
    s.u_mps.hypot(s.v_mps) / s.r_radps.abs().max(1e-9)
}

fn settle(p: &VehicleParams, rpm: f64, yaw_rad: f64) -> VehicleState {
    const SETTLE_STEP_S: f64 = 0.01;
    let mut s = VehicleState::at_rest(0.0, 0.0, 10.0, 0.0, p.hull_radius_m);
    let sea = Surroundings {
        current_n_mps: 0.0,
        current_e_mps: 0.0,
        seabed_depth_m: 100.0,
        thrust_factor: 1.0,
    };
    let cmd = clamp_command(&ActuatorCommand {
        rpm,
        thrust_yaw_rad: yaw_rad,
        thrust_pitch_rad: 0.0,
        vbs_fraction: 0.5,
        sonar_on: false,
    });
    for _ in 0..6000 {
        s.step(&cmd, p, &sea, SETTLE_STEP_S);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.01;

    fn calm(seabed: f64) -> Surroundings {
        Surroundings {
            current_n_mps: 0.0,
            current_e_mps: 0.0,
            seabed_depth_m: seabed,
            thrust_factor: 1.0,
        }
    }

    fn run(state: &mut VehicleState, cmd: &ActuatorCommand, sea: &Surroundings, seconds: f64) {
        let p = VehicleParams::default();
        let cmd = clamp_command(cmd);
        for _ in 0..(seconds / DT).round() as usize {
            state.step(&cmd, &p, sea, DT);
        }
    }

    fn cruise(rpm: f64, yaw: f64) -> ActuatorCommand {
        ActuatorCommand {
            rpm,
            thrust_yaw_rad: yaw,
            thrust_pitch_rad: 0.0,
            vbs_fraction: 0.5,
            sonar_on: false,
        }
    }

    #[test]
    fn sam_reaches_2_5_mps_at_1525_rpm() {
        let mut s = VehicleState::at_rest(0.0, 0.0, 5.0, 0.0, 0.08);
        run(&mut s, &cruise(1525.0, 0.0), &calm(50.0), 60.0);
        assert!((s.u_mps - 2.5).abs() < 0.05, "{}", s.u_mps);
    }

    #[test]
    fn cruise_speed_is_realistic() {
        for (rpm, lo, hi) in [(400.0, 0.5, 0.8), (1000.0, 1.4, 1.8), (1200.0, 1.8, 2.1)] {
            let mut s = VehicleState::at_rest(0.0, 0.0, 5.0, 0.0, 0.08);
            run(&mut s, &cruise(rpm, 0.0), &calm(50.0), 60.0);
            assert!(s.u_mps > lo && s.u_mps < hi, "{rpm} rpm: {}", s.u_mps);
            assert!(
                (s.depth_m - 5.0).abs() < 0.05,
                "depth held at neutral buoyancy: {}",
                s.depth_m
            );
        }
    }

    fn turn_radius_m(rpm: f64, yaw: f64) -> f64 {
        let mut s = VehicleState::at_rest(0.0, 0.0, 5.0, 0.0, 0.08);
        run(&mut s, &cruise(rpm, yaw), &calm(50.0), 60.0);
        let speed = s.u_mps.hypot(s.v_mps);
        speed / s.r_radps.abs()
    }

    #[test]
    fn full_thrust_vector_turns_in_a_few_metres_to_starboard() {
        let mut s = VehicleState::at_rest(0.0, 0.0, 5.0, 0.0, 0.08);
        run(&mut s, &cruise(1000.0, 1.0), &calm(50.0), 20.0);
        assert!(s.r_radps > 0.0, "positive thrust_yaw turns to starboard");
        let radius = turn_radius_m(1000.0, THRUST_VECTOR_LIMIT_RAD);
        assert!(radius > 3.0 && radius < 10.0, "{radius}");
        // The turn radius hardly depends on speed (thrust and damping both scale with it).
        let slow = turn_radius_m(500.0, THRUST_VECTOR_LIMIT_RAD);
        assert!((slow / radius - 1.0).abs() < 0.3, "{slow} vs {radius}");
    }

    #[test]
    fn nose_down_thrust_vector_dives() {
        let mut s = VehicleState::at_rest(0.0, 0.0, 1.0, 0.0, 0.08);
        let cmd = ActuatorCommand {
            thrust_pitch_rad: 0.1,
            ..cruise(1000.0, 0.0)
        };
        run(&mut s, &cmd, &calm(50.0), 10.0);
        assert!(
            s.pitch_rad < -0.1 && s.depth_m > 3.0,
            "pitch {} depth {}",
            s.pitch_rad,
            s.depth_m
        );
    }

    #[test]
    fn buoyant_unpowered_vehicle_surfaces_from_20_m_within_30_s() {
        let mut s = VehicleState::at_rest(0.0, 0.0, 20.0, 0.0, 0.08);
        let sea = calm(40.0);
        let p = VehicleParams::default();
        let mut surfaced_at = None;
        for i in 0..6000 {
            s.step(&ActuatorCommand::SURFACE, &p, &sea, DT);
            if s.depth_m < 0.3 && surfaced_at.is_none() {
                surfaced_at = Some(i as f64 * DT);
            }
        }
        let t = surfaced_at.expect("never surfaced");
        assert!(t < 30.0, "surfaced after {t} s");
        assert!(s.depth_m < 0.3, "stays at the surface: {}", s.depth_m);
    }

    #[test]
    fn neutral_vehicle_holds_any_depth() {
        for depth in [0.5, 5.0, 18.0] {
            let mut s = VehicleState::at_rest(0.0, 0.0, depth, 0.0, 0.08);
            run(&mut s, &ActuatorCommand::IDLE, &calm(20.0), 120.0);
            assert!((s.depth_m - depth).abs() < 1e-6, "{depth}: {}", s.depth_m);
        }
    }

    #[test]
    fn heavy_vehicle_sinks_to_the_seabed_and_stops_there() {
        let mut s = VehicleState::at_rest(0.0, 0.0, 2.0, 0.0, 0.08);
        let cmd = ActuatorCommand {
            vbs_fraction: 1.0,
            ..ActuatorCommand::IDLE
        };
        run(&mut s, &cmd, &calm(10.0), 300.0);
        assert!(s.on_bottom && s.depth_m <= 10.0, "{}", s.depth_m);
    }

    #[test]
    fn commands_are_clamped_to_the_hardware_limits() {
        let c = clamp_command(&ActuatorCommand {
            rpm: 1e6,
            thrust_yaw_rad: -3.0,
            thrust_pitch_rad: f64::NAN,
            vbs_fraction: 7.0,
            sonar_on: true,
        });
        assert_eq!(c.rpm, RPM_LIMIT);
        assert_eq!(c.thrust_yaw_rad, -THRUST_VECTOR_LIMIT_RAD);
        assert_eq!(c.thrust_pitch_rad, 0.0);
        assert_eq!(c.vbs_fraction, 1.0);
    }

    #[test]
    fn current_advects_the_vehicle() {
        let mut s = VehicleState::at_rest(0.0, 0.0, 5.0, 0.3, 0.08);
        let sea = Surroundings {
            current_n_mps: 0.2,
            current_e_mps: -0.1,
            ..calm(30.0)
        };
        run(&mut s, &ActuatorCommand::IDLE, &sea, 100.0);
        assert!((s.north_m - 20.0).abs() < 1e-6 && (s.east_m + 10.0).abs() < 1e-6);
    }
}
