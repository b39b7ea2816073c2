//! Telemetry out: EstimatedState (where the vehicle is), VehicleState (its operating mode),
//! PlanControlState (what plan and maneuver it runs, how far along, how long to go) and the
//! payloads' EntityState / EntityActivationState (the sidescan and camera, on while a leg of the
//! plan runs them) and FuelLevel (the battery), from the fleet registry's view of the vehicle and
//! the plan it runs.

use imc::{
    ActivationState, EntityActivationState, EntityState, EstimatedState, FuelLevel, HealthState,
    OpMode, PlanControlState, PlanOutcome, PlanState, VehicleState,
};
use kelpie_imc::{plan_control_state, plan_point_label};
use protocol::{MissionState, MissionStatus, PlanPoint, VehicleMode};

use super::super::actions::PAYLOADS;
use super::discovery::{due, Console};
use super::known_plans::running_plan;
use super::{
    Output, Peer, VehicleBridge, ENTITY_BRIDGE, ENTITY_CAMERA, ENTITY_NAVIGATION, ENTITY_PLAN,
    ENTITY_SIDESCAN, ESTIMATED_STATE_PERIOD_S, PLAN_STATE_PERIOD_S, VEHICLE_STATE_PERIOD_S,
};

/// A position known worse than this (one sigma) does not measure progress (the fleet registry
/// keeps such positions out of the track too).
const TRUSTED_POSITION_STD_M: f64 = 20.0;

impl VehicleBridge {
    /// The PlanControlState now, and whether every console is due one (it changed, or a period
    /// passed since the last).
    pub(super) fn plan_state_due(&mut self, t_s: f64) -> (PlanControlState, bool) {
        let plan_state = self.plan_control_state(t_s);
        let plan_state_due = match &self.last_plan_state {
            None => true,
            Some((last_t, last)) => {
                t_s - last_t >= PLAN_STATE_PERIOD_S
                    || (last.state, &last.plan_id, &last.man_id, last.last_outcome)
                        != (
                            plan_state.state,
                            &plan_state.plan_id,
                            &plan_state.man_id,
                            plan_state.last_outcome,
                        )
            }
        };
        if plan_state_due {
            self.last_plan_state = Some((t_s, plan_state.clone()));
        }
        (plan_state, plan_state_due)
    }

    /// Send one console the EstimatedState, VehicleState and PlanControlState that are due.
    pub(super) fn telemetry_if_due(
        &mut self,
        console: &mut Console,
        peer: Peer,
        t_s: f64,
        plan_state: &PlanControlState,
        plan_state_due: bool,
        out: &mut Vec<Output>,
    ) {
        if due(console.last_state_s, ESTIMATED_STATE_PERIOD_S, t_s) {
            if let Some(state) = self.estimated_state() {
                console.last_state_s = Some(t_s);
                self.send_to_peer(out, peer, ENTITY_NAVIGATION, t_s, state);
            }
        }
        if due(console.last_vehicle_state_s, VEHICLE_STATE_PERIOD_S, t_s) {
            console.last_vehicle_state_s = Some(t_s);
            let state = self.vehicle_state(t_s);
            self.send_to_peer(out, peer, ENTITY_BRIDGE, t_s, state);
            self.payload_states(peer, t_s, out);
            if let Some(fuel) = self.fuel_level() {
                self.send_to_peer(out, peer, ENTITY_BRIDGE, t_s, fuel);
            }
        }
        if plan_state_due || !console.had_plan_state {
            console.had_plan_state = true;
            self.send_to_peer(out, peer, ENTITY_PLAN, t_s, plan_state.clone());
        }
    }

    fn estimated_state(&self) -> Option<EstimatedState> {
        let v = self.view.as_ref()?;
        let (lat, lon) = (v.lat?, v.lon?);
        let heading = protocol::geo::wrap_angle(v.heading_deg.unwrap_or(0.0).to_radians());
        let speed = v.speed_mps.unwrap_or(0.0);
        Some(EstimatedState {
            lat: lat.to_radians(),
            lon: lon.to_radians(),
            // Neptus adds x, y and z to lat/lon/depth: absolute position, zero offsets (imc.md).
            x: 0.0,
            y: 0.0,
            z: 0.0,
            psi: heading as f32,
            u: speed as f32,
            vx: (speed * heading.cos()) as f32,
            vy: (speed * heading.sin()) as f32,
            depth: v.depth_m.unwrap_or(0.0) as f32,
            // IMC: negative altitude is "unknown".
            alt: v.altitude_m.map_or(-1.0, |a| a as f32),
            ..EstimatedState::default()
        })
    }

    /// The battery as Neptus's fuel gauge: the vehicle's own estimate of the energy left, in
    /// percent. The vehicle reports no uncertainty for it, so the confidence is given as full.
    fn fuel_level(&self) -> Option<FuelLevel> {
        let fraction = self.view.as_ref()?.battery_fraction?;
        fraction.is_finite().then(|| FuelLevel {
            value: (fraction.clamp(0.0, 1.0) * 100.0) as f32,
            confidence: 100.0,
            opmodes: String::new(),
        })
    }

    pub(super) fn emergency(&self) -> bool {
        self.view
            .as_ref()
            .is_some_and(|v| v.mode == VehicleMode::Emergency)
    }

    /// The Kelpie sensors the current leg runs (none unless a known plan is executing).
    fn sensors_now(&self) -> Vec<String> {
        let Some(v) = self.view.as_ref() else {
            return Vec::new();
        };
        if v.mode != VehicleMode::Executing {
            return Vec::new();
        }
        match (
            v.mission.as_ref().and_then(|m| m.current.as_ref()),
            self.running(),
        ) {
            (Some(PlanPoint::Waypoint { leg, .. }), Some(plan)) => {
                plan.sensors_of_leg(*leg).to_vec()
            }
            _ => Vec::new(),
        }
    }

    /// Each payload's EntityState and EntityActivationState, from its own entity.
    fn payload_states(&mut self, peer: Peer, t_s: f64, out: &mut Vec<Output>) {
        let on = self.sensors_now();
        for ((_, sensor), entity) in PAYLOADS.iter().zip([ENTITY_SIDESCAN, ENTITY_CAMERA]) {
            let active = on.iter().any(|s| s == sensor);
            let health = EntityState {
                state: HealthState::NORMAL,
                flags: 0,
                description: if active { "active" } else { "idle" }.into(),
            };
            self.send_to_peer(out, peer, entity, t_s, health);
            let activation = EntityActivationState {
                state: if active {
                    ActivationState::ACTIVE
                } else {
                    ActivationState::INACTIVE
                },
                error: String::new(),
            };
            self.send_to_peer(out, peer, entity, t_s, activation);
        }
    }

    /// PlanControlState from the vehicle's mode and mission: EXECUTING while any plan or line
    /// following runs (or is paused), BLOCKED in an emergency (and only then), READY otherwise
    /// (FAILURE after an aborted plan); maneuver ids are
    /// Neptus's own when the plan came from Neptus; progress and ETAs measured by the bridge
    /// when it knows the plan (`progress`), else the vehicle's.
    pub(super) fn plan_control_state(&mut self, t_s: f64) -> PlanControlState {
        let status = self
            .view
            .as_ref()
            .and_then(|v| v.mission.clone())
            .unwrap_or(MissionStatus {
                vehicle_id: self.config.vehicle_id.clone(),
                time_unix_s: 0.0,
                plan_id: None,
                revision: 0,
                hash: None,
                state: MissionState::None,
                progress: 0.0,
                current: None,
                paused_at: None,
            });
        let mut state = plan_control_state(&status, self.last_outcome);
        let mode = self.view.as_ref().map(|v| v.mode).unwrap_or_default();
        if matches!(mode, VehicleMode::Executing | VehicleMode::Paused) {
            state.state = PlanState::EXECUTING;
            if state.plan_progress < 0.0 {
                state.plan_progress = (status.progress * 100.0) as f32;
            }
        }
        if self.emergency() {
            state.state = PlanState::BLOCKED;
            state.last_outcome = PlanOutcome::FAILURE;
        } else if state.state == PlanState::BLOCKED {
            // An aborted plan whose emergency was cleared: the vehicle takes plans again.
            state.state = PlanState::READY;
        }
        let plan = running_plan(&self.started, &self.plans, &self.known, &status);
        // Only a position the vehicle trusts (before its first fix it guesses the farm origin).
        let position = self
            .view
            .as_ref()
            .filter(|v| {
                v.position_std_m
                    .is_some_and(|s| s <= TRUSTED_POSITION_STD_M)
            })
            .and_then(|v| Some((v.lat?, v.lon?)));
        let progress = self.progress.update(plan, &status, position, t_s);
        if state.state == PlanState::EXECUTING {
            if let Some(p) = progress {
                state.plan_progress = p.plan_percent;
                state.plan_eta = p.plan_eta_s;
                state.man_eta = p.maneuver_eta_s;
            }
            let point = status.current.as_ref().or(status.paused_at.as_ref());
            match (point, plan) {
                (Some(PlanPoint::Waypoint { leg, .. }), Some(plan)) => {
                    if let Some((id, kind)) = plan.maneuver_of_leg(*leg) {
                        state.man_id = id.clone();
                        state.man_type = *kind;
                    }
                }
                (Some(point), _) => state.man_id = plan_point_label(point),
                (None, _) => {}
            }
        }
        self.last_outcome = state.last_outcome;
        state
    }

    fn vehicle_state(&mut self, t_s: f64) -> VehicleState {
        let plan = self.plan_control_state(t_s);
        let emergency = self.emergency();
        let op_mode = if emergency {
            OpMode::ERROR
        } else if plan.state == PlanState::EXECUTING {
            OpMode::MANEUVER
        } else {
            OpMode::SERVICE
        };
        VehicleState {
            op_mode,
            error_count: u8::from(emergency),
            error_ents: if emergency {
                "Kelpie Bridge".into()
            } else {
                String::new()
            },
            maneuver_type: if op_mode == OpMode::MANEUVER {
                plan.man_type
            } else {
                0xFFFF
            },
            maneuver_stime: if op_mode == OpMode::MANEUVER {
                t_s
            } else {
                -1.0
            },
            maneuver_eta: match u16::try_from(plan.man_eta) {
                Ok(eta) if op_mode == OpMode::MANEUVER && eta < VehicleState::ETA_UNKNOWN => eta,
                _ => VehicleState::ETA_UNKNOWN,
            },
            control_loops: 0,
            flags: 0,
            last_error: if emergency {
                "emergency: the vehicle surfaced and holds until cleared".into()
            } else {
                String::new()
            },
            last_error_time: if emergency { t_s } else { -1.0 },
        }
    }
}
