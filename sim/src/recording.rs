//! A simulated drive recorded in memory, bus data only (with owned copies of the high-rate
//! blocks and tooth times), to feed detectors and the supervisor again and again without
//! simulating: for benchmarks and allocation tests.

use itpms_core::{Block, PerWheel, ToothTimes, VehicleSample, Wheel};

use crate::SimError;
use crate::sim::{SimConfig, Simulator};

#[derive(Clone, Debug, Default)]
struct OwnedBlock {
    start_time_s: f64,
    sample_period_s: f64,
    values: Vec<f64>,
}

#[derive(Clone, Debug)]
struct Recorded {
    sample: VehicleSample<'static>,
    wheel: PerWheel<Option<OwnedBlock>>,
    chassis: PerWheel<Option<OwnedBlock>>,
    road: PerWheel<Option<OwnedBlock>>,
    deflection: PerWheel<Option<OwnedBlock>>,
    rear_centre: Option<OwnedBlock>,
    teeth: PerWheel<Option<(u16, Vec<f64>)>>,
}

fn own(b: &Option<Block<'_>>) -> Option<OwnedBlock> {
    b.map(|b| OwnedBlock {
        start_time_s: b.start_time_s,
        sample_period_s: b.sample_period_s,
        values: b.values.to_vec(),
    })
}

fn borrow(b: &Option<OwnedBlock>) -> Option<Block<'_>> {
    b.as_ref().map(|b| Block {
        start_time_s: b.start_time_s,
        sample_period_s: b.sample_period_s,
        values: &b.values,
    })
}

/// The bus data of a simulated drive, tick by tick.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    ticks: Vec<Recorded>,
}

impl Recording {
    /// Simulates `cfg` and records every tick's bus data.
    pub fn of(cfg: SimConfig) -> Result<Self, SimError> {
        let mut sim = Simulator::new(cfg)?;
        let mut ticks = Vec::new();
        while let Some(tick) = sim.next_tick()? {
            let s = &tick.sample;
            let mut sample = VehicleSample {
                wheel_speed_high_rate: PerWheel::splat(None),
                tooth_times: PerWheel::splat(None),
                chassis_accel_high_rate: PerWheel::splat(None),
                road_input_high_rate: PerWheel::splat(None),
                suspension_deflection_high_rate: PerWheel::splat(None),
                chassis_accel_rear_centre_high_rate: None,
                ..VehicleSample::default()
            };
            sample.time_s = s.time_s;
            sample.wheel_speed_radps = s.wheel_speed_radps;
            sample.steering_wheel_angle_rad = s.steering_wheel_angle_rad;
            sample.yaw_rate_radps = s.yaw_rate_radps;
            sample.accel_lat_mps2 = s.accel_lat_mps2;
            sample.accel_long_mps2 = s.accel_long_mps2;
            sample.vehicle_speed_mps = s.vehicle_speed_mps;
            sample.brake_active = s.brake_active;
            sample.abs_active = s.abs_active;
            sample.esc_active = s.esc_active;
            sample.gear = s.gear;
            sample.door_open = s.door_open;
            sample.gps_speed_mps = s.gps_speed_mps;
            sample.ambient_temperature_k = s.ambient_temperature_k;
            sample.chassis_accel_mps2 = s.chassis_accel_mps2;
            sample.suspension_deflection_m = s.suspension_deflection_m;
            sample.road_input_m = s.road_input_m;
            ticks.push(Recorded {
                sample,
                wheel: PerWheel::from_fn(|w| own(&s.wheel_speed_high_rate[w])),
                chassis: PerWheel::from_fn(|w| own(&s.chassis_accel_high_rate[w])),
                road: PerWheel::from_fn(|w| own(&s.road_input_high_rate[w])),
                deflection: PerWheel::from_fn(|w| own(&s.suspension_deflection_high_rate[w])),
                rear_centre: own(&s.chassis_accel_rear_centre_high_rate),
                teeth: PerWheel::from_fn(|w| {
                    s.tooth_times[w].map(|t| (t.teeth_per_revolution, t.edge_times_s.to_vec()))
                }),
            });
        }
        Ok(Recording { ticks })
    }

    /// Number of ticks.
    pub fn len(&self) -> usize {
        self.ticks.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.ticks.is_empty()
    }

    /// Simulated time covered, s.
    pub fn duration_s(&self) -> f64 {
        match (self.ticks.first(), self.ticks.last()) {
            (Some(a), Some(b)) => b.sample.time_s - a.sample.time_s,
            _ => 0.0,
        }
    }

    /// Tick `i`'s sample, borrowing the recorded blocks.
    pub fn sample(&self, i: usize) -> Option<VehicleSample<'_>> {
        let r = self.ticks.get(i)?;
        let mut s = r.sample;
        for w in Wheel::ALL {
            s.wheel_speed_high_rate[w] = borrow(&r.wheel[w]);
            s.chassis_accel_high_rate[w] = borrow(&r.chassis[w]);
            s.road_input_high_rate[w] = borrow(&r.road[w]);
            s.suspension_deflection_high_rate[w] = borrow(&r.deflection[w]);
            s.tooth_times[w] = r.teeth[w].as_ref().map(|(n, e)| ToothTimes {
                teeth_per_revolution: *n,
                edge_times_s: e,
            });
        }
        s.chassis_accel_rear_centre_high_rate = borrow(&r.rear_centre);
        Some(s)
    }

    /// Every sample in order, with its time shifted by `offset_s` (to replay the drive
    /// again after itself).
    pub fn samples(&self, offset_s: f64) -> impl Iterator<Item = VehicleSample<'_>> {
        (0..self.ticks.len()).filter_map(move |i| {
            self.sample(i).map(|mut s| {
                s.time_s += offset_s;
                s
            })
        })
    }
}
