//! The simulator: integrates the vehicle at 1 kHz and emits one [`Tick`] per CAN wheel-speed
//! message, with the ground truth beside it.

use std::f64::consts::PI;
use std::sync::Arc;

use itpms_core::model::{
    QuarterCarParams, RadiusLaw, STANDARD_GRAVITY_MPS2 as G, Tyre, WarmUpParams,
    gauge_pressure_at_temperature,
};
use itpms_core::{
    Axle, Block, Gear, PerWheel, RoadClass, Signal, ToothTimes, VehicleSample, Wheel, WheelSet,
};
use nalgebra::Vector4;

use crate::SimError;
use crate::corner::DiscreteCorner;
use crate::cycle::{Cycle, Driver, Route};
use crate::faults::{ClockMode, Fault, FaultKind, LoadPlace, SensorId, SensorMode};
use crate::rng::Stream;
use crate::road::Road;
use crate::tyre_wheel::WheelRotation;
use itpms_core::{BodyAccelerometers, DrivenAxle, VehicleDescription};

/// Integration step, s.
pub const STEP_S: f64 = 1e-3;
/// Air density, kg/m^3.
const AIR_DENSITY: f64 = 1.2;
/// Capacity of the per-tick block buffers (samples per wheel).
const BLOCK_CAPACITY: usize = 256;
/// Share of a trailer's mass resting on the hitch.
const TRAILER_HITCH_SHARE: f64 = 0.08;
/// Extra drag area of a trailer, m^2.
const TRAILER_DRAG_AREA_M2: f64 = 1.0;
/// Longitudinal relaxation length of the tyre, m.
const RELAXATION_LENGTH_M: f64 = 0.4;
/// How long a door stays open for a standstill event (loading, tyre work), s.
const DOORS_OPEN_S: f64 = 20.0;
/// The range of the standstill a drive begins with (ignition on, seat belt, gear), s.
const START_STANDSTILL_S: [f64; 2] = [2.0, 10.0];
/// The driver brakes for an urban stop within this distance of the segment's end, m, once
/// stopping at it takes [`STOP_DECEL_MPS2`].
const STOP_LINE_M: f64 = 40.0;
/// The deceleration at which the driver begins the last braking for a stop, m/s^2.
const STOP_DECEL_MPS2: f64 = 1.5;

/// What a run is: vehicle, cycle, seed, duration and faults.
#[derive(Clone, Debug)]
pub struct SimConfig {
    /// The vehicle.
    pub vehicle: VehicleDescription,
    /// The drive cycle.
    pub cycle: Cycle,
    /// Seed of every random thing in the run.
    pub seed: u64,
    /// Simulated time, s (ignition-off time included).
    pub duration_s: f64,
    /// Faults and events.
    pub faults: Vec<Fault>,
    /// One road class for the whole drive instead of the cycle's mix.
    pub road_class: Option<RoadClass>,
    /// The tyres as the drive finds them (months of wear and weather, the tyre shop's
    /// work); `None`: new tyres at placard, each with its manufacturing spread drawn from
    /// the seed.
    pub tyres: Option<TyreCondition>,
    /// The bus clock at the start of the run, s: 0, or where the car's clock stands when a
    /// drive of a longer life starts (every timestamp the run gives is this much later).
    pub clock_start_s: f64,
}

/// The tyres' condition when a drive starts: what months of driving, the weather and the
/// tyre shop left (see `itpms_sim::life`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TyreCondition {
    /// Each tyre's cold gauge pressure at the drive's ambient temperature, kPa.
    pub cold_pressure_kpa: PerWheel<f64>,
    /// Each tyre's own radius scale: its manufacturing spread (1 = nominal).
    pub radius_scale: PerWheel<f64>,
    /// Tread worn off each tyre since it was new, mm: the rolling radius is that much
    /// smaller, and the tyre stiffer (`TREAD_STIFFNESS_PER_MM`).
    pub tread_worn_mm: PerWheel<f64>,
    /// A change of each wheel's rolling radius that is not the tyre's wear or air, mm: snow
    /// chains (about +10), a compact spare (a few percent smaller).
    pub radius_offset_mm: PerWheel<f64>,
    /// Each tyre's air temperature above the ambient at the start, K: 0 after a night, a
    /// few kelvin when the car was parked for minutes after a drive.
    pub temperature_rise_k: PerWheel<f64>,
}

/// The spread of an axle's warm-up about the description's nominal one (sd of the factor on
/// the rise and on each time constant): the axles differ in load, drive and braking heat.
/// Drawn per axle and drive.
pub const WARM_UP_AXLE_SPREAD: f64 = 0.15;

/// The spread of one tyre's warm-up about its axle's (sd of the factor): the tyres of an
/// axle share its load and torque, and differ by construction, the sun and the road's
/// camber. Drawn per tyre and drive.
pub const WARM_UP_SPREAD: f64 = 0.08;

/// The rise of a tyre's vertical stiffness per mm of tread worn (a new tread of 8 mm is
/// about a tenth of the tyre's vertical compliance).
pub const TREAD_STIFFNESS_PER_MM: f64 = 0.012;

impl SimConfig {
    /// The default vehicle on `cycle` for `duration_s` with seed `seed` and no faults.
    pub fn new(cycle: Cycle, duration_s: f64, seed: u64) -> Self {
        SimConfig {
            vehicle: VehicleDescription::default(),
            cycle,
            seed,
            duration_s,
            faults: Vec::new(),
            road_class: None,
            tyres: None,
            clock_start_s: 0.0,
        }
    }

    /// This configuration with a fault added.
    pub fn with_fault(mut self, fault: Fault) -> Self {
        self.faults.push(fault);
        self
    }
}

/// Ground truth of one tick: what the detectors must find, never an input to them.
#[derive(Clone, Debug, PartialEq)]
pub struct Truth {
    /// Time, s.
    pub time_s: f64,
    /// Distance driven, m.
    pub distance_m: f64,
    /// Vehicle speed, m/s.
    pub speed_mps: f64,
    /// Tyre (warm) gauge pressures, kPa.
    pub pressure_kpa: PerWheel<f64>,
    /// Placard (cold) pressures, kPa.
    pub placard_kpa: PerWheel<f64>,
    /// Air loss since the last re-inflation, fraction (0.2 = 20 % less air).
    pub air_loss: PerWheel<f64>,
    /// Tyre vertical stiffness, N/m.
    pub tyre_stiffness_n_per_m: PerWheel<f64>,
    /// Spring stiffness, N/m.
    pub spring_n_per_m: PerWheel<f64>,
    /// Damper coefficient, N s/m.
    pub damper_ns_per_m: PerWheel<f64>,
    /// Each corner's quarter car as simulated (sprung and unsprung mass, spring, damper,
    /// tyre).
    pub corner: PerWheel<QuarterCarParams>,
    /// Effective rolling radius, m.
    pub rolling_radius_m: PerWheel<f64>,
    /// Torsional resonance, Hz.
    pub torsional_frequency_hz: PerWheel<f64>,
    /// Wheel loads, N.
    pub wheel_load_n: PerWheel<f64>,
    /// Road height under each wheel, m.
    pub road_height_m: PerWheel<f64>,
    /// Load added since the start, kg.
    pub added_load_kg: f64,
    /// Road class under the front axle.
    pub road_class: RoadClass,
    /// Tyre-road friction.
    pub friction: f64,
    /// Body heave (mean sprung-mass displacement), m.
    pub body_heave_m: f64,
    /// Body pitch (nose down positive), rad.
    pub body_pitch_rad: f64,
    /// Body roll (left side down positive), rad.
    pub body_roll_rad: f64,
    /// A reset (re-inflation, tyre change) was done since the previous tick.
    pub reset: bool,
    /// The ignition was switched off and on since the previous tick.
    pub ignition_restart: bool,
    /// Wheels whose tyre has lost at least 10 % of its air.
    pub deflated: WheelSet,
    /// Driving time (vehicle moving, ignition on) since the start, s.
    pub driving_time_s: f64,
}

/// One CAN tick: the bus data and the ground truth beside it.
#[derive(Debug)]
pub struct Tick<'a> {
    /// What a real car puts on its bus.
    pub sample: VehicleSample<'a>,
    /// What really happened.
    pub truth: &'a Truth,
}

#[derive(Clone, Copy, Debug)]
struct Corner {
    x: Vector4<f64>,
    model: DiscreteCorner,
    /// Parameters the model was discretised with.
    params: QuarterCarParams,
    accel: f64,
    road: f64,
}

#[derive(Clone, Copy, Debug, Default)]
struct SensorBias {
    steering: f64,
    yaw: f64,
    lat: f64,
    long: f64,
}

/// A point mass carried by the vehicle: kg, distance behind the front axle (m), to the left
/// of the centre line (m).
#[derive(Clone, Copy, Debug)]
struct Payload {
    mass_kg: f64,
    x_m: f64,
    y_m: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Halt {
    None,
    /// Braking to a stop; then dwell (s), ignition off if true; index of the fault (none
    /// for a stop of the route).
    Braking {
        dwell_s: f64,
        ignition_off: bool,
        fault: Option<usize>,
    },
    /// Standing still until the time.
    Dwell {
        until_s: f64,
    },
}

/// Simulator steps between two samples of a signal sampled at `rate_hz` (at least one).
fn steps_per_sample(rate_hz: f64) -> u64 {
    (1.0 / (STEP_S * rate_hz)).round().max(1.0) as u64
}

/// The simulator. Deterministic from its seed.
pub struct Simulator {
    cfg: SimConfig,
    veh: Arc<VehicleDescription>,
    tyres: [Tyre; 2],
    route: Route,
    road: Road,
    driver: Driver,
    noise: Stream,
    corners: PerWheel<Corner>,
    wheels: PerWheel<WheelRotation>,
    radius_scale: PerWheel<f64>,
    /// Tread worn off each tyre, m.
    tread_worn_m: PerWheel<f64>,
    /// Radius changes that are neither wear nor air (chains, a compact spare), m.
    radius_offset_m: PerWheel<f64>,
    tyre_rng: Stream,
    cold_pressure_pa: PerWheel<f64>,
    temp_rise_k: PerWheel<f64>,
    /// Each tyre's own warm-up this drive.
    warm_up: PerWheel<WarmUpParams>,
    payloads: Vec<Payload>,
    applied: Vec<bool>,
    /// Air-loss state: fraction of air left at the last re-inflation boundary per fault.
    reinflated_at_s: f64,
    bias: SensorBias,
    t: f64,
    s: f64,
    v: f64,
    a: f64,
    curvature: f64,
    a_lat_filtered: f64,
    a_long_filtered: f64,
    halt: Halt,
    stop_consumed_until_m: f64,
    brake_active: bool,
    /// Doors are open until then (load and tyre work at a standstill), s.
    doors_open_until_s: f64,
    slip_active: bool,
    abs_active: bool,
    next_tick_s: f64,
    last_tick_s: f64,
    step_count: u64,
    gps_next_fix_s: f64,
    gps_outage_until_s: f64,
    gps_next_outage_s: f64,
    gps_fix: Option<f64>,
    /// The timestamp a `clock:repeat` fault holds, s.
    clock_frozen_s: Option<f64>,
    stuck: Vec<Option<f64>>,
    truth: Truth,
    hr_wheel: PerWheel<Vec<f64>>,
    teeth: PerWheel<Vec<f64>>,
    hr_chassis: PerWheel<Vec<f64>>,
    hr_road: PerWheel<Vec<f64>>,
    /// High-rate suspension deflection (ride height).
    hr_deflection: PerWheel<Vec<f64>>,
    /// High-rate body acceleration at the rear centre (three body accelerometers).
    hr_rear_centre: Vec<f64>,
    /// Each ride-height sensor's offset (its linkage), m.
    deflection_offset_m: PerWheel<f64>,
    /// Noise of the ride-height sensors (its own stream: the other sensors' draws stay).
    deflection_noise: Stream,
    block_start_s: f64,
    chassis_start_s: f64,
    r_nominal_m: f64,
    wheel_load_n: PerWheel<f64>,
    static_deflection_m: PerWheel<f64>,
    curb_corner_mass_kg: PerWheel<f64>,
    slip: PerWheel<f64>,
    /// Steps between high-rate wheel-speed samples (none without them).
    high_rate_every: Option<u64>,
    /// Steps between chassis acceleration samples.
    chassis_every: u64,
    /// Each tyre's rolling-radius law at the pressure it was last computed for, Pa.
    radius_laws: PerWheel<(f64, Option<RadiusLaw>)>,
    time_offset_s: f64,
    trailer_kg: f64,
}

fn axle_of(w: Wheel) -> usize {
    match w.axle() {
        itpms_core::Axle::Front => 0,
        itpms_core::Axle::Rear => 1,
    }
}

impl Simulator {
    /// Builds a simulator; checks the vehicle and the faults.
    pub fn new(cfg: SimConfig) -> Result<Self, SimError> {
        cfg.vehicle
            .check()
            .map_err(|e| SimError::Vehicle(e.to_string()))?;
        if !(cfg.duration_s.is_finite() && cfg.duration_s > 0.0) {
            return Err(SimError::Spec(format!(
                "duration {} s must be a finite number greater than zero",
                cfg.duration_s
            )));
        }
        if !(cfg.clock_start_s.is_finite() && cfg.clock_start_s >= 0.0) {
            return Err(SimError::Spec(format!(
                "clock start {} s must be a finite number of zero or more",
                cfg.clock_start_s
            )));
        }
        let v = &cfg.vehicle;
        let seed = cfg.seed;
        let tyre_for = |axle: Axle| -> Result<Tyre, SimError> {
            v.tyre(axle)
                .check()
                .map_err(|e| SimError::Vehicle(format!("tyre.{e}")))
        };
        let tyres = [tyre_for(Axle::Front)?, tyre_for(Axle::Rear)?];
        let mut tyre_rng = Stream::new(seed, 10);
        let mut radius_scale =
            PerWheel::from_fn(|_| 1.0 + v.tyre_radius_spread * tyre_rng.normal());
        let mut wheel_rng = Stream::new(seed, 11);
        let wheels = PerWheel::from_fn(|_| {
            WheelRotation::new(
                v.torsion,
                v.sensors.encoder_teeth,
                v.sensors.tooth_edge_error_sd,
                STEP_S,
                &mut wheel_rng,
            )
        });
        let mut offset_rng = Stream::new(seed, 14);
        let deflection_offset_m = PerWheel::from_fn(|_| {
            v.sensors.suspension_deflection_offset_sd_m * offset_rng.normal()
        });
        let mut bias_rng = Stream::new(seed, 12);
        let s = &v.sensors;
        let bias = SensorBias {
            steering: s.steering_bias_sd_rad * bias_rng.normal(),
            yaw: s.yaw_rate_bias_sd_radps * bias_rng.normal(),
            lat: s.accel_bias_sd_mps2 * bias_rng.normal(),
            long: s.accel_bias_sd_mps2 * bias_rng.normal(),
        };
        let placard = PerWheel::from_fn(|w| {
            if axle_of(w) == 0 {
                v.front.placard_pressure_kpa * 1e3
            } else {
                v.rear.placard_pressure_kpa * 1e3
            }
        });
        let mut cold = placard;
        let (mut tread_worn_m, mut radius_offset_m) = (PerWheel::splat(0.0), PerWheel::splat(0.0));
        let mut temp_rise_k = PerWheel::splat(0.0);
        let nominal = WarmUpParams::of(v);
        let mut warm_rng = Stream::new(seed, 13);
        let mut factor = |sd: f64| 1.0 + sd * warm_rng.normal();
        let axles: [[f64; 3]; 2] =
            core::array::from_fn(|_| core::array::from_fn(|_| factor(WARM_UP_AXLE_SPREAD)));
        let warm_up = PerWheel::from_fn(|w| {
            let axle = axles.get(axle_of(w)).copied().unwrap_or([1.0; 3]);
            let [rise, warm, cool] = axle.map(|a| (a * factor(WARM_UP_SPREAD)).clamp(0.5, 1.6));
            WarmUpParams {
                rise_k: nominal.rise_k * rise,
                warm_time_constant_s: nominal.warm_time_constant_s * warm,
                cool_time_constant_s: nominal.cool_time_constant_s * cool,
            }
        });
        if let Some(c) = &cfg.tyres {
            for w in Wheel::ALL {
                // Comparisons are false for NaN: a NaN is refused too.
                let good = c.cold_pressure_kpa[w] > 0.0
                    && c.cold_pressure_kpa[w] < 1e4
                    && c.radius_scale[w] > 0.5
                    && c.radius_scale[w] < 2.0
                    && (0.0..=12.0).contains(&c.tread_worn_mm[w])
                    && c.radius_offset_mm[w].abs() <= 50.0
                    && (0.0..=60.0).contains(&c.temperature_rise_k[w]);
                if !good {
                    return Err(SimError::Spec(format!(
                        "tyre condition at {w}: pressure {} kPa, radius scale {}, tread worn {} mm, radius offset {} mm, temperature rise {} K (a pressure above 0, a scale above 0.5, 0-12 mm worn, offsets within 50 mm, a rise of 0-60 K)",
                        c.cold_pressure_kpa[w],
                        c.radius_scale[w],
                        c.tread_worn_mm[w],
                        c.radius_offset_mm[w],
                        c.temperature_rise_k[w]
                    )));
                }
            }
            cold = c.cold_pressure_kpa.map(|p| p * 1e3);
            radius_scale = c.radius_scale;
            tread_worn_m = c.tread_worn_mm.map(|mm| mm * 1e-3);
            radius_offset_m = c.radius_offset_mm.map(|mm| mm * 1e-3);
            temp_rise_k = c.temperature_rise_k;
        }
        // Placeholders: `refresh_models(true)` below builds every corner from the vehicle.
        let placeholder = QuarterCarParams::default();
        let default_model = DiscreteCorner::new(placeholder, STEP_S)?;
        let corners = PerWheel::splat(Corner {
            x: Vector4::zeros(),
            model: default_model,
            params: placeholder,
            accel: 0.0,
            road: 0.0,
        });
        let r_nominal_m = v.nominal_rolling_radius_m();
        let mut sim = Simulator {
            tyres,
            route: match cfg.road_class {
                Some(class) => Route::with_class(cfg.cycle, Stream::new(seed, 1), class),
                None => Route::new(cfg.cycle, Stream::new(seed, 1)),
            },
            road: Road::new(Stream::new(seed, 2), Stream::new(seed, 3)),
            driver: Driver::new(Stream::new(seed, 4), cfg.cycle),
            noise: Stream::new(seed, 5),
            corners,
            wheels,
            radius_scale,
            tread_worn_m,
            radius_offset_m,
            tyre_rng,
            cold_pressure_pa: cold,
            temp_rise_k,
            warm_up,
            payloads: vec![Payload {
                mass_kg: 75.0,
                x_m: 1.1,
                y_m: 0.35,
            }],
            applied: vec![false; cfg.faults.len()],
            reinflated_at_s: f64::NEG_INFINITY,
            bias,
            t: 0.0,
            s: 0.0,
            v: 0.0,
            a: 0.0,
            curvature: 0.0,
            a_lat_filtered: 0.0,
            a_long_filtered: 0.0,
            // A drive begins standing: the seconds between the ignition and driving off.
            halt: Halt::Dwell {
                until_s: Stream::new(seed, 16)
                    .uniform(START_STANDSTILL_S[0], START_STANDSTILL_S[1]),
            },
            stop_consumed_until_m: f64::NEG_INFINITY,
            brake_active: false,
            doors_open_until_s: f64::NEG_INFINITY,
            slip_active: false,
            abs_active: false,
            next_tick_s: 0.0,
            last_tick_s: 0.0,
            step_count: 0,
            gps_next_fix_s: 0.0,
            gps_outage_until_s: f64::NEG_INFINITY,
            gps_next_outage_s: 0.0,
            gps_fix: None,
            clock_frozen_s: None,
            stuck: vec![None; cfg.faults.len()],
            truth: Truth {
                time_s: 0.0,
                distance_m: 0.0,
                speed_mps: 0.0,
                pressure_kpa: cold.map(|p| p / 1e3),
                placard_kpa: placard.map(|p| p / 1e3),
                air_loss: PerWheel::splat(0.0),
                tyre_stiffness_n_per_m: PerWheel::splat(0.0),
                spring_n_per_m: PerWheel::splat(0.0),
                damper_ns_per_m: PerWheel::splat(0.0),
                corner: PerWheel::splat(QuarterCarParams::default()),
                rolling_radius_m: PerWheel::splat(0.0),
                torsional_frequency_hz: PerWheel::splat(0.0),
                wheel_load_n: PerWheel::splat(0.0),
                road_height_m: PerWheel::splat(0.0),
                added_load_kg: 0.0,
                road_class: RoadClass::B,
                friction: 1.0,
                body_heave_m: 0.0,
                body_pitch_rad: 0.0,
                body_roll_rad: 0.0,
                reset: false,
                ignition_restart: false,
                deflated: WheelSet::EMPTY,
                driving_time_s: 0.0,
            },
            hr_wheel: PerWheel::from_fn(|_| Vec::with_capacity(BLOCK_CAPACITY)),
            teeth: PerWheel::from_fn(|_| Vec::with_capacity(BLOCK_CAPACITY)),
            hr_chassis: PerWheel::from_fn(|_| Vec::with_capacity(BLOCK_CAPACITY)),
            hr_road: PerWheel::from_fn(|_| Vec::with_capacity(BLOCK_CAPACITY)),
            hr_deflection: PerWheel::from_fn(|_| Vec::with_capacity(BLOCK_CAPACITY)),
            hr_rear_centre: Vec::with_capacity(BLOCK_CAPACITY),
            deflection_offset_m,
            deflection_noise: Stream::new(seed, 15),
            block_start_s: 0.0,
            chassis_start_s: 0.0,
            r_nominal_m,
            wheel_load_n: PerWheel::splat(0.0),
            static_deflection_m: PerWheel::splat(0.0),
            curb_corner_mass_kg: PerWheel::splat(0.0),
            slip: PerWheel::splat(0.0),
            radius_laws: PerWheel::splat((f64::NAN, None)),
            high_rate_every: (cfg.vehicle.sensors.high_rate_wheel_speed_hz > 0.0)
                .then(|| steps_per_sample(cfg.vehicle.sensors.high_rate_wheel_speed_hz)),
            chassis_every: steps_per_sample(cfg.vehicle.sensors.chassis_accel_hz),
            time_offset_s: 0.0,
            trailer_kg: 0.0,
            veh: Arc::new(cfg.vehicle.clone()),
            cfg,
        };
        sim.curb_corner_mass_kg = sim.corner_sprung_masses();
        sim.gps_next_outage_s = sim
            .noise
            .exponential(sim.cfg.vehicle.sensors.gps_outage_interval_s);
        sim.next_tick_s = sim.draw_tick_interval();
        sim.refresh_models(true)?;
        Ok(sim)
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The rolling radius the ABS ECU assumes to put wheel speeds in km/h on the bus, m.
    pub fn nominal_radius_m(&self) -> f64 {
        self.r_nominal_m
    }

    /// Each tyre's air temperature above the ambient now, K (truth: for carrying a warm
    /// tyre into the next drive, never an input to a detector).
    pub fn tyre_temperature_rise_k(&self) -> PerWheel<f64> {
        self.temp_rise_k
    }

    /// The current ground truth.
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    fn draw_tick_interval(&mut self) -> f64 {
        let s = &self.cfg.vehicle.sensors;
        let (mean, sd, lo, hi) = (
            s.can_period_mean_ms,
            s.can_period_sd_ms,
            s.can_period_min_ms,
            s.can_period_max_ms,
        );
        for _ in 0..16 {
            let x = mean + sd * self.noise.normal();
            if (lo..=hi).contains(&x) {
                return x * 1e-3;
            }
        }
        mean * 1e-3
    }

    /// Mass the car itself carries, kg.
    fn total_mass_kg(&self) -> f64 {
        self.cfg.vehicle.curb_mass_kg + self.payloads.iter().map(|p| p.mass_kg).sum::<f64>()
    }

    /// Sprung mass over each corner, kg.
    /// The suspension deflection a ride-height sensor reads at corner `w` (body minus wheel
    /// position, with its offset), m, without its noise.
    fn deflection_m(&self, w: Wheel) -> f64 {
        let x = &self.corners[w].x;
        x.x - x.z + self.static_deflection_m[w] + self.deflection_offset_m[w]
    }

    fn corner_sprung_masses(&self) -> PerWheel<f64> {
        let v = &self.cfg.vehicle;
        let l = v.wheelbase_m;
        let sprung = v.sprung_mass_kg();
        let front = sprung * (l - v.cg_to_front_axle_m()) / l / 2.0;
        let rear = sprung * v.cg_to_front_axle_m() / l / 2.0;
        let mut m = PerWheel::from_fn(|w| if axle_of(w) == 0 { front } else { rear });
        for p in &self.payloads {
            let rear_share = p.x_m / l;
            for w in Wheel::ALL {
                let (axle_share, track) = if axle_of(w) == 0 {
                    (1.0 - rear_share, v.front.track_m)
                } else {
                    (rear_share, v.rear.track_m)
                };
                let left = (0.5 + p.y_m / track).clamp(0.0, 1.0);
                let side = if w.side() == itpms_core::Side::Left {
                    left
                } else {
                    1.0 - left
                };
                m[w] += p.mass_kg * axle_share * side;
            }
        }
        m.map(|x| x.max(30.0))
    }

    /// Re-discretises corners whose parameters moved by more than 0.2 %, and sets the
    /// torsional resonances from the pressures.
    fn refresh_models(&mut self, force: bool) -> Result<(), SimError> {
        let masses = self.corner_sprung_masses();
        let v = &self.cfg.vehicle;
        for w in Wheel::ALL {
            let axle = if axle_of(w) == 0 { &v.front } else { &v.rear };
            let p = self.pressure_pa(w);
            let tyre = self.tyres.get(axle_of(w)).copied();
            let kt = tyre.map_or(f64::NAN, |t| t.vertical_stiffness_n_per_m(p))
                * (1.0 + TREAD_STIFFNESS_PER_MM * self.tread_worn_m[w] * 1e3);
            let (ks_f, bs_f) = self.suspension_factors(w);
            let want = QuarterCarParams {
                ms_kg: masses[w],
                mus_kg: axle.unsprung_mass_kg,
                ks_n_per_m: axle.spring_n_per_m * ks_f,
                bs_ns_per_m: axle.damper_ns_per_m * bs_f,
                kt_n_per_m: kt.max(1.0),
            };
            let c = &mut self.corners[w];
            let moved = |a: f64, b: f64| {
                let r = (a / b - 1.0).abs();
                r.is_nan() || r > 2e-3
            };
            if force
                || moved(want.ms_kg, c.params.ms_kg)
                || moved(want.ks_n_per_m, c.params.ks_n_per_m)
                || moved(want.bs_ns_per_m, c.params.bs_ns_per_m)
                || moved(want.kt_n_per_m, c.params.kt_n_per_m)
            {
                c.model = DiscreteCorner::new(want, STEP_S)?;
                c.params = want;
            }
            let ref_p = axle.placard_pressure_kpa * 1e3;
            let share = v.torsion.pressure_share;
            let ratio = (1.0 - share + share * (p.max(0.0) / ref_p)).max(0.05);
            self.wheels[w].set_torsional_frequency(v.torsion.frequency_hz * ratio.sqrt());
        }
        Ok(())
    }

    /// Spring and damper factors of a corner at the current time.
    fn suspension_factors(&self, w: Wheel) -> (f64, f64) {
        let mut ks = 1.0;
        let mut bs = 1.0;
        for f in &self.cfg.faults {
            match f.kind {
                FaultKind::Spring(fw, loss) if fw == w => ks *= 1.0 - loss * f.progress(self.t),
                FaultKind::Damper(fw, loss) if fw == w => bs *= 1.0 - loss * f.progress(self.t),
                _ => {}
            }
        }
        (ks, bs)
    }

    /// Fraction of air left in a tyre (air-loss faults since the last re-inflation).
    fn air_left(&self, w: Wheel) -> f64 {
        let mut left = 1.0;
        for f in &self.cfg.faults {
            if let FaultKind::AirLoss {
                wheels, fraction, ..
            } = f.kind
                && wheels.contains(w)
                && f.at_s >= self.reinflated_at_s
            {
                left *= 1.0 - fraction * f.progress(self.t);
            }
        }
        left
    }

    fn ambient_k(&self) -> f64 {
        self.cfg.vehicle.ambient_temperature_c + 273.15
    }

    /// Warm gauge pressure of a tyre, Pa.
    fn pressure_pa(&self, w: Wheel) -> f64 {
        let amb = self.ambient_k();
        let cold = self.cold_pressure_pa[w] * self.air_left(w);
        gauge_pressure_at_temperature(cold, amb, amb + self.temp_rise_k[w])
    }

    /// Applies the one-shot events that take effect at a standstill.
    fn standstill_events(&mut self) -> Result<(), SimError> {
        let v = &self.cfg.vehicle;
        let mut changed = false;
        for (i, f) in self.cfg.faults.iter().enumerate() {
            if self.applied.get(i).copied().unwrap_or(true) || self.t < f.at_s {
                continue;
            }
            match f.kind {
                FaultKind::Load(mass, place) => {
                    let l = v.wheelbase_m;
                    let a = v.cg_to_front_axle_m();
                    let (x_m, y_m) = match place {
                        LoadPlace::Center => (a, 0.0),
                        LoadPlace::Front => (1.1, 0.0),
                        LoadPlace::Rear => (2.0, 0.0),
                        LoadPlace::Trunk => (l + 0.7, 0.0),
                        LoadPlace::Left => (a, 0.4),
                        LoadPlace::Right => (a, -0.4),
                        LoadPlace::Hitch => (l + 1.1, 0.0),
                        LoadPlace::Corner(w) => {
                            let axle = if axle_of(w) == 0 { &v.front } else { &v.rear };
                            let x = if axle_of(w) == 0 { 0.0 } else { l };
                            let y = if w.side() == itpms_core::Side::Left {
                                0.5
                            } else {
                                -0.5
                            };
                            (x, y * axle.track_m)
                        }
                    };
                    self.payloads.push(Payload {
                        mass_kg: mass,
                        x_m,
                        y_m,
                    });
                    self.truth.added_load_kg += mass;
                }
                FaultKind::Trailer(mass) => {
                    self.trailer_kg = (self.trailer_kg + mass).max(0.0);
                    let on_hitch = TRAILER_HITCH_SHARE * mass;
                    self.payloads.push(Payload {
                        mass_kg: on_hitch,
                        x_m: v.wheelbase_m + 1.1,
                        y_m: 0.0,
                    });
                    self.truth.added_load_kg += on_hitch;
                }
                FaultKind::Reset => {
                    self.cold_pressure_pa = self.truth.placard_kpa.map(|p| p * 1e3);
                    self.reinflated_at_s = self.t;
                    self.truth.reset = true;
                }
                FaultKind::TyreChange(wheels) => {
                    for w in wheels.iter() {
                        self.radius_scale[w] = 1.0 + v.tyre_radius_spread * self.tyre_rng.normal();
                        self.tread_worn_m[w] = 0.0;
                        self.cold_pressure_pa[w] = self.truth.placard_kpa[w] * 1e3;
                        self.radius_offset_m[w] = 0.0;
                        self.temp_rise_k[w] = 0.0;
                    }
                    self.reinflated_at_s = self.t;
                    self.truth.reset = true;
                }
                _ => continue,
            }
            if let Some(a) = self.applied.get_mut(i) {
                *a = true;
            }
            changed = true;
        }
        if changed {
            // People, luggage or the tyre fitter open a door or the tailgate.
            self.doors_open_until_s = self.t + DOORS_OPEN_S;
            self.refresh_models(false)?;
        }
        Ok(())
    }

    /// Starts a stop for faults whose time came.
    fn check_halts(&mut self) {
        if self.halt != Halt::None {
            return;
        }
        for (i, f) in self.cfg.faults.iter().enumerate() {
            if self.applied.get(i).copied().unwrap_or(true) || self.t < f.at_s {
                continue;
            }
            let (dwell_s, ignition_off) = match f.kind {
                FaultKind::Stop => (f.duration_s, false),
                FaultKind::IgnitionOff => (f.duration_s, true),
                // The driver pulls over for loading, re-inflation and tyre changes.
                FaultKind::Load(..)
                | FaultKind::Trailer(_)
                | FaultKind::Reset
                | FaultKind::TyreChange(_) => (60.0, false),
                _ => continue,
            };
            self.halt = Halt::Braking {
                dwell_s,
                ignition_off,
                fault: Some(i),
            };
            return;
        }
    }

    fn ignition_off(&mut self, duration_s: f64) {
        // Parked: tyres cool, the body settles; the bus is silent.
        for (w, r) in self.temp_rise_k.iter_mut() {
            *r = self.warm_up[w].step(*r, 0.0, duration_s);
        }
        for (_, w) in self.wheels.iter_mut() {
            w.settle();
        }
        self.time_offset_s += duration_s;
        self.t += duration_s;
        self.truth.ignition_restart = true;
        self.next_tick_s = self.t + self.draw_tick_interval();
        self.last_tick_s = self.t;
        for w in Wheel::ALL {
            self.hr_wheel[w].clear();
            self.teeth[w].clear();
            self.hr_chassis[w].clear();
            self.hr_road[w].clear();
            self.hr_deflection[w].clear();
        }
        self.hr_rear_centre.clear();
        self.block_start_s = self.t;
        self.chassis_start_s = self.t;
    }

    /// One integration step.
    fn step(&mut self) -> Result<(), SimError> {
        self.step_count += 1;
        // Time from the step count keeps the clock exact over long runs.
        self.t = self.time_offset_s + self.step_count as f64 * STEP_S;
        let dt = STEP_S;
        let veh = Arc::clone(&self.veh);
        // --- Longitudinal: driver, halts, slip.
        self.check_halts();
        self.route.ensure(self.s);
        let stop_in = match self.halt {
            Halt::Braking { .. } => Some(0.0),
            _ => None,
        };
        let seg = self.route.segment_at(self.s);
        let mut a_cmd = match self.halt {
            Halt::Dwell { .. } => 0.0,
            _ => self.driver.accel(
                &self.route,
                self.s,
                self.v,
                stop_in,
                dt,
                self.stop_consumed_until_m,
            ),
        };
        if let Halt::Braking { .. } = self.halt {
            a_cmd = a_cmd.min(-1.5);
        }
        // Urban stops at segment ends: the driver, slowing for the stop line, brakes to a
        // standstill there and waits.
        if self.halt == Halt::None
            && let Some(stop_s) = seg.stop_s
            && seg.start_m + seg.length_m - self.s < STOP_LINE_M
            && self.v * self.v >= 2.0 * STOP_DECEL_MPS2 * (seg.start_m + seg.length_m - self.s)
            && self.stop_consumed_until_m < seg.start_m + seg.length_m
        {
            self.stop_consumed_until_m = seg.start_m + seg.length_m;
            self.halt = Halt::Braking {
                dwell_s: stop_s,
                ignition_off: false,
                fault: None,
            };
            a_cmd = a_cmd.min(-1.5);
        }
        let mass = self.total_mass_kg();
        // A trailer's wheels carry what the hitch does not; it pulls with its inertia, rolling
        // resistance, grade and drag.
        let trailer = self.trailer_kg * (1.0 - TRAILER_HITCH_SHARE);
        let drag_area = veh.drag_area_m2
            + if self.trailer_kg > 0.0 {
                TRAILER_DRAG_AREA_M2
            } else {
                0.0
            };
        let drag = 0.5 * AIR_DENSITY * drag_area * self.v * self.v;
        let roll = if self.v > 0.1 {
            veh.rolling_resistance * (mass + trailer) * G
        } else {
            0.0
        };
        let grade_force = (mass + trailer) * G * seg.grade;
        // Traction limit.
        let mu = seg.friction;
        let driven_share = match veh.drive {
            DrivenAxle::Front => (veh.wheelbase_m - veh.cg_to_front_axle_m()) / veh.wheelbase_m,
            DrivenAxle::Rear => veh.cg_to_front_axle_m() / veh.wheelbase_m,
            DrivenAxle::All => 1.0,
        };
        let moved = mass + trailer;
        let a_max_traction =
            (0.85 * mu * G * driven_share * mass - (drag + roll + grade_force)) / moved;
        // A trailer has overrun brakes of its own.
        let a_max_brake = -0.85 * mu * G - (drag + roll + grade_force) / moved;
        let mut a = a_cmd;
        self.slip_active = false;
        if a > a_max_traction {
            a = a_max_traction.max(0.0);
            self.slip_active = true;
        }
        if a < a_max_brake {
            a = a_max_brake;
            self.slip_active = true;
        }
        // Smooth the actual acceleration (powertrain and brake lag).
        self.a += (a - self.a) * (dt / 0.3).min(1.0);
        if matches!(self.halt, Halt::Dwell { .. }) || (self.v <= 0.0 && self.a < 0.0) {
            self.a = self.a.max(0.0);
            if matches!(self.halt, Halt::Dwell { .. }) {
                self.a = 0.0;
            }
        }
        self.v = (self.v + self.a * dt).max(0.0);
        self.s += self.v * dt;
        // Halt transitions.
        match self.halt {
            Halt::Braking {
                dwell_s,
                ignition_off,
                fault,
            } if self.v <= 0.0 => {
                self.v = 0.0;
                self.a = 0.0;
                if let Some(i) = fault
                    && let Some(a) = self.applied.get_mut(i)
                    && matches!(
                        self.cfg.faults.get(i).map(|f| f.kind),
                        Some(FaultKind::Stop | FaultKind::IgnitionOff)
                    )
                {
                    *a = true;
                }
                if ignition_off {
                    self.ignition_off(dwell_s);
                    self.halt = Halt::None;
                } else {
                    self.halt = Halt::Dwell {
                        until_s: self.t + dwell_s,
                    };
                }
            }
            Halt::Dwell { until_s } => {
                self.standstill_events()?;
                if self.t >= until_s {
                    self.halt = Halt::None;
                }
            }
            _ => {}
        }
        // Forces at the wheels: traction on the driven axle, brakes by distribution.
        let f_total = (mass + trailer) * self.a + drag + roll + grade_force;
        let engine_brake_limit = -0.03 * mass * G;
        self.brake_active = f_total < engine_brake_limit || matches!(self.halt, Halt::Dwell { .. });
        self.abs_active = self.slip_active && f_total < 0.0;
        // --- Lateral.
        let weave = self.driver.weave(self.v, dt);
        self.curvature = self.route.curvature_at(self.s) + weave;
        let yaw = self.v * self.curvature;
        let a_lat = self.v * self.v * self.curvature;
        let k = (dt / 0.15).min(1.0);
        self.a_lat_filtered += (a_lat - self.a_lat_filtered) * k;
        self.a_long_filtered += (self.a - self.a_long_filtered) * k;
        // --- Loads.
        let masses = self.corner_sprung_masses();
        let h = veh.cg_height_m;
        let l = veh.wheelbase_m;
        let long_transfer = -mass * self.a_long_filtered * h / (2.0 * l);
        let lat_total = mass * self.a_lat_filtered * h;
        let lat_front = lat_total * veh.roll_stiffness_front_share / veh.front.track_m;
        let lat_rear = lat_total * (1.0 - veh.roll_stiffness_front_share) / veh.rear.track_m;
        // --- Road, corners, tyres, wheels.
        self.road.extend_to(self.s, &self.route);
        self.route.prune(self.s - l);
        for w in Wheel::ALL {
            let front = axle_of(w) == 0;
            let track_index = usize::from(w.side() != itpms_core::Side::Left);
            let s_w = if front { self.s } else { self.s - l };
            let (xr, slope) = self.road.height_and_slope(s_w, track_index);
            let p = self.pressure_pa(w);
            let c = &mut self.corners[w];
            // The road is continuous: joined linearly from the previous step's height.
            c.model.step_linear(&mut c.x, c.road, xr);
            c.accel = c.model.chassis_accel(&c.x);
            c.road = xr;
            let mus = c.params.mus_kg;
            let ks = c.params.ks_n_per_m;
            let static_load = (masses[w] + mus) * G;
            let left = w.side() == itpms_core::Side::Left;
            let lat = if front { lat_front } else { lat_rear };
            // Left turn (a_y > 0): the right (outer) wheels carry more.
            let transfer = (if front { long_transfer } else { -long_transfer })
                + if left { -lat / 2.0 } else { lat / 2.0 };
            let dynamic = c.model.dynamic_tyre_force(&c.x, xr);
            let load = (static_load + transfer + dynamic).max(0.0);
            self.wheel_load_n[w] = load;
            self.static_deflection_m[w] =
                -((masses[w] - self.curb_corner_mass_kg[w]) * G + transfer) / ks;
            // Kinematics about the rear-axle centre (no lateral velocity there).
            let track = if front {
                veh.front.track_m
            } else {
                veh.rear.track_m
            };
            let y = if left { track / 2.0 } else { -track / 2.0 };
            let x = if front { l } else { 0.0 };
            let vx = self.v - yaw * y;
            let vy = yaw * x;
            let ground = (vx * vx + vy * vy).sqrt();
            // Longitudinal force and slip.
            let share = match (veh.drive, front) {
                (DrivenAxle::Front, true) | (DrivenAxle::Rear, false) => 0.5,
                (DrivenAxle::Front, false) | (DrivenAxle::Rear, true) => 0.0,
                (DrivenAxle::All, true) => 0.3,
                (DrivenAxle::All, false) => 0.2,
            };
            // Drive and engine braking act on the driven wheels, the brakes on all four.
            let fx = if f_total >= engine_brake_limit {
                f_total * share
            } else {
                let bf = if front {
                    veh.brake_front_share
                } else {
                    1.0 - veh.brake_front_share
                };
                f_total * bf / 2.0
            };
            let tyre = self.tyres.get(axle_of(w));
            let r0 = tyre.map_or(f64::NAN, |t| t.params().unloaded_radius_m);
            let spread =
                r0 * (self.radius_scale[w] - 1.0) - self.tread_worn_m[w] + self.radius_offset_m[w];
            let runout = veh.tyre_runout_m / r0;
            // The pressure changes only now and then: its terms of the radius are kept.
            let (law_p, law) = &mut self.radius_laws[w];
            if *law_p != p || law.is_none() {
                *law_p = p;
                *law = tyre.map(|t| t.radius_law(p));
            }
            let re = law.map_or(f64::NAN, |l| l.radius_m(load)) + spread;
            // Slip builds up over the tyre's relaxation length, so it follows the load
            // through a first-order lag; a (nearly) lifted wheel keeps a third of its
            // static grip through the wheel's inertia.
            let grip_load = load.max(0.3 * static_load);
            let stiffness = veh.slip_stiffness_per_load * (0.4 + 0.6 * mu.min(1.0)) * grip_load;
            let ratio = (fx.abs() / (mu * grip_load)).min(0.9);
            let slip_target = fx / stiffness / (1.0 - 0.9 * ratio);
            let tau = (RELAXATION_LENGTH_M / ground.max(1.0)).max(0.01);
            self.slip[w] += (slip_target - self.slip[w]) * (dt / tau).min(1.0);
            let slip = self.slip[w];
            let wheel = &mut self.wheels[w];
            let omega_kin = ground * (1.0 + slip) / (re * wheel.runout_factor(runout));
            // Road texture pushes the contact patch: torque = r Fz dz/ds.
            let torque = if ground > 0.5 { re * load * slope } else { 0.0 };
            let teeth = &mut self.teeth[w];
            wheel.step(self.t + self.cfg.clock_start_s, omega_kin, torque, teeth);
            self.truth.rolling_radius_m[w] = re;
            self.truth.pressure_kpa[w] = p / 1e3;
        }
        // High-rate wheel speed.
        if let Some(every) = self.high_rate_every
            && self.step_count.is_multiple_of(every)
        {
            for w in Wheel::ALL {
                let v = self.wheels[w].tooth_speed(self.t);
                let buf = &mut self.hr_wheel[w];
                if buf.is_empty() {
                    self.block_start_s = self.t;
                }
                if buf.len() < buf.capacity() {
                    buf.push(v);
                }
            }
        }
        // Chassis acceleration at its rate.
        if veh.sensors.chassis_sensors && self.step_count.is_multiple_of(self.chassis_every) {
            let sd = veh.sensors.chassis_accel_noise_mps2;
            let three =
                veh.sensors.body_accelerometers == BodyAccelerometers::FrontCornersRearCentre;
            let rear_centre = 0.5 * (self.corners.rl.accel + self.corners.rr.accel);
            if self.hr_chassis.fl.is_empty() {
                self.chassis_start_s = self.t;
            }
            for w in Wheel::ALL {
                // The same draws with either placement: the rear centre takes the left's.
                let noise = sd * self.noise.normal();
                if three && w.axle() == itpms_core::Axle::Rear {
                    let buf = &mut self.hr_rear_centre;
                    if w == Wheel::RL && buf.len() < buf.capacity() {
                        buf.push(rear_centre + noise);
                    }
                } else {
                    let buf = &mut self.hr_chassis[w];
                    if buf.len() < buf.capacity() {
                        buf.push(self.corners[w].accel + noise);
                    }
                }
                if veh.sensors.ride_height {
                    let d = self.deflection_m(w)
                        + veh.sensors.suspension_deflection_noise_m
                            * self.deflection_noise.normal();
                    let buf = &mut self.hr_deflection[w];
                    if buf.len() < buf.capacity() {
                        buf.push(d);
                    }
                }
                if veh.sensors.road_preview {
                    let h = self.corners[w].road
                        + veh.sensors.road_preview_noise_m * self.noise.normal();
                    let buf = &mut self.hr_road[w];
                    if buf.len() < buf.capacity() {
                        buf.push(h);
                    }
                }
            }
        }
        // Tyre temperatures, 10 times a second; models follow the pressures.
        if self.step_count.is_multiple_of(100) {
            let step = 100.0 * dt;
            for (w, r) in self.temp_rise_k.iter_mut() {
                *r = self.warm_up[w].step(*r, self.v, step);
            }
            self.refresh_models(false)?;
        }
        if self.v > 0.1 {
            self.truth.driving_time_s += dt;
        }
        Ok(())
    }

    fn sensor_faults(&self) -> impl Iterator<Item = (usize, SensorId, SensorMode)> + '_ {
        self.cfg
            .faults
            .iter()
            .enumerate()
            .filter_map(|(i, f)| match f.kind {
                FaultKind::Sensor(id, mode) if f.active(self.t) => Some((i, id, mode)),
                _ => None,
            })
    }

    /// `value` as sensor `id` reports it, with any active sensor fault applied.
    fn faulted(&mut self, id: SensorId, value: f64, scale: f64) -> Signal<f64> {
        let Some((i, _, mode)) = self.sensor_faults().find(|f| f.1 == id) else {
            return Signal::Valid(value);
        };
        match mode {
            SensorMode::Dropout => Signal::Invalid,
            SensorMode::Stuck => {
                let held = self.stuck.get(i).copied().flatten().unwrap_or(value);
                if let Some(slot) = self.stuck.get_mut(i) {
                    *slot = Some(held);
                }
                Signal::Valid(held)
            }
            SensorMode::Noise => Signal::Valid(value + 0.2 * scale * self.noise.normal()),
            SensorMode::Spikes => Signal::Valid(self.spiked(value, scale)),
            SensorMode::Nan => Signal::Valid(f64::NAN),
            SensorMode::Inf => Signal::Valid(f64::INFINITY),
            SensorMode::Bias => Signal::Valid(value + 0.05 * scale),
        }
    }

    fn spiked(&mut self, value: f64, scale: f64) -> f64 {
        if self.noise.chance(0.02) {
            value + 10.0 * scale
        } else {
            value
        }
    }

    /// A wheel-speed sensor fault on the high-rate signal of the same sensor: `can` is what
    /// the CAN signal reports this tick.
    fn fault_high_rate(&mut self, w: Wheel, can: Signal<f64>) {
        let Some((_, _, mode)) = self
            .sensor_faults()
            .find(|f| f.1 == SensorId::WheelSpeed(w))
        else {
            return;
        };
        let scale = 80.0;
        let mut values = core::mem::take(&mut self.hr_wheel[w]);
        match mode {
            SensorMode::Dropout => values.clear(),
            SensorMode::Stuck => {
                let held = can.get().unwrap_or(0.0);
                values.iter_mut().for_each(|v| *v = held);
            }
            SensorMode::Noise => values
                .iter_mut()
                .for_each(|v| *v += 0.2 * scale * self.noise.normal()),
            SensorMode::Spikes => {
                for v in &mut values {
                    *v = self.spiked(*v, scale);
                }
            }
            SensorMode::Nan => values.iter_mut().for_each(|v| *v = f64::NAN),
            SensorMode::Inf => values.iter_mut().for_each(|v| *v = f64::INFINITY),
            SensorMode::Bias => values.iter_mut().for_each(|v| *v += 0.05 * scale),
        }
        self.hr_wheel[w] = values;
    }

    /// How far the bus timestamps are off the true time this tick, s.
    fn clock_shift_s(&mut self, now: f64) -> f64 {
        let mode = self.cfg.faults.iter().find_map(|f| match f.kind {
            FaultKind::Clock(m) if f.active(now) => Some(m),
            _ => None,
        });
        match mode {
            Some(ClockMode::Repeat) => *self.clock_frozen_s.get_or_insert(now) - now,
            Some(ClockMode::Jump) => 600.0,
            Some(ClockMode::Backwards) => -60.0,
            None => {
                self.clock_frozen_s = None;
                0.0
            }
        }
    }

    /// Runs to the next CAN tick; `None` when the run is over.
    pub fn next_tick(&mut self) -> Result<Option<Tick<'_>>, SimError> {
        if self.t >= self.cfg.duration_s {
            return Ok(None);
        }
        for w in Wheel::ALL {
            self.hr_wheel[w].clear();
            self.teeth[w].clear();
            self.hr_chassis[w].clear();
            self.hr_road[w].clear();
            self.hr_deflection[w].clear();
        }
        self.hr_rear_centre.clear();
        self.truth.reset = false;
        self.truth.ignition_restart = false;
        while self.t + 0.5 * STEP_S < self.next_tick_s {
            self.step()?;
            if self.t >= self.cfg.duration_s {
                break;
            }
        }
        self.last_tick_s = self.t;
        self.next_tick_s = self.t + self.draw_tick_interval();
        Ok(Some(self.assemble()))
    }

    fn assemble(&mut self) -> Tick<'_> {
        let veh = Arc::clone(&self.veh);
        let s = &veh.sensors;
        let now = self.t;
        // Wheel speeds as the ABS ECU puts them on the bus.
        let res_mps = s.wheel_speed_resolution_kph / 3.6;
        let r_nom = self.r_nominal_m;
        let mut wheel_speed = PerWheel::splat(Signal::Absent);
        for w in Wheel::ALL {
            let omega = self.wheels[w].abs_speed(now, s.wheel_speed_window_ms * 1e-3);
            let quantised = (omega * r_nom / res_mps).round() * res_mps / r_nom;
            wheel_speed[w] = self.faulted(SensorId::WheelSpeed(w), quantised, 80.0);
            self.fault_high_rate(w, wheel_speed[w]);
        }
        let shift = self.clock_shift_s(now) + self.cfg.clock_start_s;
        // Vehicle reference speed from the non-driven wheels.
        let reference = match veh.drive {
            DrivenAxle::Front => [Wheel::RL, Wheel::RR],
            DrivenAxle::Rear => [Wheel::FL, Wheel::FR],
            DrivenAxle::All => [Wheel::RL, Wheel::RR],
        };
        let ref_speed = reference
            .iter()
            .map(|&w| self.wheels[w].abs_speed(now, s.wheel_speed_window_ms * 1e-3))
            .sum::<f64>()
            / 2.0
            * r_nom;
        let yaw = self.v * self.curvature;
        let a_lat = self.v * self.v * self.curvature;
        let road_angle = (veh.wheelbase_m * self.curvature).atan();
        let seg = self.route.segment_at(self.s);
        let steer_true =
            veh.steering_ratio * (road_angle + veh.understeer_gradient_rad_per_mps2 * a_lat);
        let steer = steer_true + self.bias.steering + s.steering_noise_rad * self.noise.normal();
        let steer = (steer / (0.1 * PI / 180.0)).round() * (0.1 * PI / 180.0);
        let yaw_m = yaw + self.bias.yaw + s.yaw_rate_noise_radps * self.noise.normal();
        let lat_m = a_lat + self.bias.lat + s.accel_noise_mps2 * self.noise.normal();
        let long_m =
            self.a + G * seg.grade + self.bias.long + s.accel_noise_mps2 * self.noise.normal();
        let steering_wheel_angle_rad = self.faulted(SensorId::Steering, steer, 0.5);
        let yaw_rate_radps = self.faulted(SensorId::YawRate, yaw_m, 0.3);
        let accel_lat_mps2 = self.faulted(SensorId::AccelLat, lat_m, 3.0);
        let accel_long_mps2 = self.faulted(SensorId::AccelLong, long_m, 3.0);
        // GPS: fixes at its rate, outages now and then; a tick carries a fix only when a new
        // one arrived, and is invalid during an outage.
        let mut gps = Signal::Absent;
        if s.gps {
            if now >= self.gps_next_outage_s && now >= self.gps_outage_until_s {
                self.gps_outage_until_s = now + self.noise.exponential(s.gps_outage_mean_s);
                self.gps_next_outage_s =
                    self.gps_outage_until_s + self.noise.exponential(s.gps_outage_interval_s);
            }
            if now < self.gps_outage_until_s {
                gps = Signal::Invalid;
            } else if now >= self.gps_next_fix_s {
                self.gps_next_fix_s = now + 1.0 / s.gps_rate_hz;
                let fix = (self.v + s.gps_noise_mps * self.noise.normal()).max(0.0);
                self.gps_fix = Some(fix);
                gps = self.faulted(SensorId::Gps, fix, 5.0);
            }
        }
        let chassis = PerWheel::from_fn(|w| self.hr_chassis[w].last().copied());
        let three = s.body_accelerometers == BodyAccelerometers::FrontCornersRearCentre;
        let mut chassis_accel = PerWheel::splat(Signal::Absent);
        let mut deflection = PerWheel::splat(Signal::Absent);
        if s.chassis_sensors {
            for w in Wheel::ALL {
                chassis_accel[w] = match chassis[w] {
                    _ if three && w.axle() == itpms_core::Axle::Rear => Signal::Absent,
                    Some(v) => self.faulted(SensorId::ChassisAccel(w), v, 3.0),
                    None => Signal::Invalid,
                };
                // The draw is taken without ride height too: the other signals' noise stays.
                let d =
                    self.deflection_m(w) + s.suspension_deflection_noise_m * self.noise.normal();
                if s.ride_height {
                    deflection[w] = Signal::Valid(d);
                }
            }
        }
        let road = PerWheel::from_fn(|w| self.corners[w].road);
        let preview = if s.road_preview {
            road.map(|h| Signal::Valid(h + s.road_preview_noise_m * self.noise.normal()))
        } else {
            PerWheel::splat(Signal::Absent)
        };
        let kph = self.v * 3.6;
        let gear = if self.v < 0.1 {
            Gear::Neutral
        } else {
            Gear::Forward(
                [15.0, 30.0, 50.0, 70.0, 90.0]
                    .iter()
                    .filter(|&&b| kph > b)
                    .count() as u8
                    + 1,
            )
        };
        // Ground truth.
        let air_loss = PerWheel::from_fn(|w| 1.0 - self.air_left(w));
        let xs = PerWheel::from_fn(|w| self.corners[w].x.x);
        let params = PerWheel::from_fn(|w| self.corners[w].params);
        let torsion = PerWheel::from_fn(|w| self.wheels[w].torsional_frequency_hz());
        let wheel_load = self.wheel_load_n;
        let t = &mut self.truth;
        t.time_s = now;
        t.distance_m = self.s;
        t.speed_mps = self.v;
        t.air_loss = air_loss;
        t.deflated = Wheel::ALL
            .into_iter()
            .filter(|&w| air_loss[w] >= 0.1)
            .fold(WheelSet::EMPTY, WheelSet::with);
        t.tyre_stiffness_n_per_m = params.map(|p| p.kt_n_per_m);
        t.spring_n_per_m = params.map(|p| p.ks_n_per_m);
        t.damper_ns_per_m = params.map(|p| p.bs_ns_per_m);
        t.corner = params;
        t.torsional_frequency_hz = torsion;
        t.wheel_load_n = wheel_load;
        t.road_height_m = road;
        t.road_class = seg.class;
        t.friction = seg.friction;
        t.body_heave_m = xs.mean();
        t.body_pitch_rad = ((xs.rl + xs.rr) - (xs.fl + xs.fr)) / (2.0 * veh.wheelbase_m);
        t.body_roll_rad =
            ((xs.fr + xs.rr) - (xs.fl + xs.rl)) / (veh.front.track_m + veh.rear.track_m);
        let sample = VehicleSample {
            time_s: now + shift,
            wheel_speed_radps: wheel_speed,
            // The simulated bus carries no pulse counters.
            wheel_angle_rad: PerWheel::splat(Signal::Absent),
            steering_wheel_angle_rad,
            yaw_rate_radps,
            accel_lat_mps2,
            accel_long_mps2,
            vehicle_speed_mps: Signal::Valid(ref_speed),
            brake_active: Signal::Valid(self.brake_active),
            abs_active: Signal::Valid(self.abs_active),
            esc_active: Signal::Valid(self.slip_active && !self.abs_active),
            gear: Signal::Valid(gear),
            door_open: Signal::Valid(now < self.doors_open_until_s),
            gps_speed_mps: gps,
            ambient_temperature_k: Signal::Valid((self.ambient_k() * 2.0).round() / 2.0),
            chassis_accel_mps2: chassis_accel,
            suspension_deflection_m: deflection,
            road_input_m: preview,
            wheel_speed_high_rate: PerWheel::from_fn(|w| {
                let values = self.hr_wheel[w].as_slice();
                (!values.is_empty()).then_some(Block {
                    start_time_s: self.block_start_s + shift,
                    sample_period_s: 1.0 / hr_or_one(veh.sensors.high_rate_wheel_speed_hz),
                    values,
                })
            }),
            tooth_times: PerWheel::from_fn(|w| {
                veh.sensors.tooth_times.then_some(ToothTimes {
                    teeth_per_revolution: veh.sensors.encoder_teeth,
                    edge_times_s: self.teeth[w].as_slice(),
                })
            }),
            chassis_accel_high_rate: PerWheel::from_fn(|w| {
                let values = self.hr_chassis[w].as_slice();
                (!values.is_empty()).then_some(Block {
                    start_time_s: self.chassis_start_s + shift,
                    sample_period_s: 1.0 / veh.sensors.chassis_accel_hz,
                    values,
                })
            }),
            road_input_high_rate: PerWheel::from_fn(|w| {
                let values = self.hr_road[w].as_slice();
                (!values.is_empty()).then_some(Block {
                    start_time_s: self.chassis_start_s + shift,
                    sample_period_s: 1.0 / veh.sensors.chassis_accel_hz,
                    values,
                })
            }),
            suspension_deflection_high_rate: PerWheel::from_fn(|w| {
                let values = self.hr_deflection[w].as_slice();
                (!values.is_empty()).then_some(Block {
                    start_time_s: self.chassis_start_s + shift,
                    sample_period_s: 1.0 / veh.sensors.chassis_accel_hz,
                    values,
                })
            }),
            chassis_accel_rear_centre_high_rate: {
                let values = self.hr_rear_centre.as_slice();
                (!values.is_empty()).then_some(Block {
                    start_time_s: self.chassis_start_s + shift,
                    sample_period_s: 1.0 / veh.sensors.chassis_accel_hz,
                    values,
                })
            },
        };
        Tick {
            sample,
            truth: &self.truth,
        }
    }
}

fn hr_or_one(hz: f64) -> f64 {
    if hz > 0.0 { hz } else { 1.0 }
}
