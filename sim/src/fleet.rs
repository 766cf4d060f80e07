//! A fleet of vehicle variants that span the market, drawn with a seed from stated
//! distributions: every figure is measured on it, the detectors tuned on the even-numbered
//! variants (the tuning half) and reported on both halves.
//!
//! Variants come in twins, `2m` (the tuning half) and `2m + 1` (the test half), of the same
//! segment (`m mod 8`), sensor set (`(m + m / 8) mod 4`), tyre size (the `m / 8`-th of the
//! segment's) and construction, with their masses, geometry, placard and suspension drawn
//! independently and uniformly from the segment's ranges (DOMAIN.md 9), so each half spans
//! the same market:
//!
//! | segment | curb mass | drive | front share | tyres (sizes) | placard |
//! |---|---|---|---|---|---|
//! | small hatch | 900-1150 kg | front | 0.60-0.65 | 165/70 R14 .. 185/60 R15 | 220-250 kPa |
//! | compact | 1150-1400 kg | front | 0.58-0.63 | 195/65 R15 .. 225/45 R17 | 220-260 kPa |
//! | mid saloon | 1350-1650 kg | front | 0.57-0.62 | 215/55 R17 .. 235/45 R18 | 230-270 kPa |
//! | rear-drive saloon | 1450-1900 kg | rear | 0.48-0.53 | 225/50 R17 .. 245/40 R19 | 220-280 kPa |
//! | sports | 1300-1700 kg | rear | 0.48-0.52 | 225/40 R18 .. 255/35 R19 | 220-260 kPa |
//! | all-wheel-drive SUV | 1700-2300 kg | all | 0.52-0.57 | 235/65 R17 .. 255/55 R19 | 230-270 kPa |
//! | large SUV | 2200-2800 kg | all | 0.52-0.57 | 265/50 R20 .. 285/40 R22 | 240-300 kPa |
//! | van | 1800-2600 kg | front or rear | 0.55-0.60 | 215/65 R16 .. 235/65 R16 | 350-450 kPa |
//!
//! Tyre construction: low-profile for aspect ratios of 45 or less; run-flat on one twin in
//! three of the rear-drive saloons, sports cars and all-wheel-drive SUVs. Sensor sets: inside
//! the ESC ECU (tooth times and the 1 kHz wheel speed, GPS); CAN only with GPS; CAN only
//! without GPS; inside the ESC without GPS. Chassis accelerometers on two twins in three of
//! the mid saloons, rear-drive saloons, sports cars and SUVs; of those, the rear-drive
//! saloons, the sports cars and the large SUVs (adaptive dampers, air suspension) also
//! measure the ride height at each corner, the mid saloons and all-wheel-drive SUVs do not
//! (body accelerometers only). Suspension: a body mode of
//! 1.0-1.4 Hz at curb weight and damping ratio 0.22-0.35; the tyres' torsional mode
//! 38-52 Hz, 40-60 % of it carried by the air.

use itpms_core::{
    AxleDescription, DrivenAxle, SensorFit, TorsionDescription, TyreConstruction, TyreDescription,
    TyreSize, VehicleDescription,
};

use crate::rng::Stream;

/// How many variants [`Fleet::standard`] holds.
pub const FLEET_SIZE: usize = 48;

/// The seed of [`Fleet::standard`].
pub const FLEET_SEED: u64 = 2026;

/// Which half of the fleet a variant belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Half {
    /// Even-numbered variants: parameters are chosen on these only.
    Tuning,
    /// Odd-numbered variants: figures reported here were not tuned on.
    Test,
}

impl Half {
    /// The half of variant `n`.
    pub fn of(n: usize) -> Half {
        if n.is_multiple_of(2) {
            Half::Tuning
        } else {
            Half::Test
        }
    }
}

/// The sensors a variant's ECU sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorSet {
    /// Inside the ESC ECU: tooth times and the 1 kHz wheel speed, and GPS.
    Esc,
    /// The CAN wheel speeds only (every 12 ms), and GPS.
    CanGps,
    /// The CAN wheel speeds only, no GPS.
    Can,
    /// Inside the ESC ECU, no GPS.
    EscNoGps,
}

impl SensorSet {
    /// The sensor set of variant `n`.
    pub fn of(n: usize) -> SensorSet {
        let m = n / 2;
        match (m + m / SEGMENTS.len()) % 4 {
            0 => SensorSet::Esc,
            1 => SensorSet::CanGps,
            2 => SensorSet::Can,
            _ => SensorSet::EscNoGps,
        }
    }

    /// Whether something references all four tyres at once: GPS (their absolute radius) or
    /// the high-rate wheel speed (their torsional resonance).
    pub fn sees_all_four(self) -> bool {
        self != SensorSet::Can
    }

    /// A short name: `esc`, `can+gps`, `can`, `esc-no-gps`.
    pub fn name(self) -> &'static str {
        match self {
            SensorSet::Esc => "esc",
            SensorSet::CanGps => "can+gps",
            SensorSet::Can => "can",
            SensorSet::EscNoGps => "esc-no-gps",
        }
    }
}

/// One segment of the market: the ranges its variants are drawn from.
struct Segment {
    name: &'static str,
    mass_kg: (f64, f64),
    drive: &'static [DrivenAxle],
    front_share: (f64, f64),
    sizes: &'static [&'static str],
    placard_kpa: (f64, f64),
    wheelbase_m: (f64, f64),
    track_m: (f64, f64),
    cg_height_m: (f64, f64),
    unsprung_kg: (f64, f64),
    drag_area_m2: (f64, f64),
    /// Whether the twins of the segment's second round are on run-flat tyres.
    run_flat: bool,
    /// Whether the segment's twins have chassis accelerometers (but for the second round).
    chassis: bool,
    /// Whether those with chassis accelerometers also measure the ride height at each corner
    /// (adaptive dampers, air suspension).
    ride_height: bool,
}

const SEGMENTS: [Segment; 8] = [
    Segment {
        name: "small hatch",
        mass_kg: (900.0, 1150.0),
        drive: &[DrivenAxle::Front],
        front_share: (0.60, 0.65),
        sizes: &["165/70 R14", "175/65 R14", "185/60 R15", "175/65 R15"],
        placard_kpa: (220.0, 250.0),
        wheelbase_m: (2.40, 2.55),
        track_m: (1.40, 1.48),
        cg_height_m: (0.50, 0.56),
        unsprung_kg: (30.0, 36.0),
        drag_area_m2: (0.58, 0.66),
        run_flat: false,
        chassis: false,
        ride_height: false,
    },
    Segment {
        name: "compact",
        mass_kg: (1150.0, 1400.0),
        drive: &[DrivenAxle::Front],
        front_share: (0.58, 0.63),
        sizes: &["195/65 R15", "205/55 R16", "205/60 R16", "225/45 R17"],
        placard_kpa: (220.0, 260.0),
        wheelbase_m: (2.55, 2.70),
        track_m: (1.50, 1.58),
        cg_height_m: (0.52, 0.57),
        unsprung_kg: (35.0, 42.0),
        drag_area_m2: (0.62, 0.70),
        run_flat: false,
        chassis: false,
        ride_height: false,
    },
    Segment {
        name: "mid saloon",
        mass_kg: (1350.0, 1650.0),
        drive: &[DrivenAxle::Front],
        front_share: (0.57, 0.62),
        sizes: &["215/55 R17", "225/50 R17", "235/45 R18"],
        placard_kpa: (230.0, 270.0),
        wheelbase_m: (2.70, 2.85),
        track_m: (1.55, 1.62),
        cg_height_m: (0.52, 0.57),
        unsprung_kg: (40.0, 46.0),
        drag_area_m2: (0.60, 0.68),
        run_flat: false,
        chassis: true,
        ride_height: false,
    },
    Segment {
        name: "rear-drive saloon",
        mass_kg: (1450.0, 1900.0),
        drive: &[DrivenAxle::Rear],
        front_share: (0.48, 0.53),
        sizes: &["225/50 R17", "225/45 R18", "245/40 R19"],
        placard_kpa: (220.0, 280.0),
        wheelbase_m: (2.80, 2.95),
        track_m: (1.56, 1.64),
        cg_height_m: (0.50, 0.55),
        unsprung_kg: (42.0, 48.0),
        drag_area_m2: (0.58, 0.66),
        run_flat: true,
        chassis: true,
        ride_height: true,
    },
    Segment {
        name: "sports",
        mass_kg: (1300.0, 1700.0),
        drive: &[DrivenAxle::Rear],
        front_share: (0.48, 0.52),
        sizes: &["225/40 R18", "235/35 R19", "255/35 R19"],
        placard_kpa: (220.0, 260.0),
        wheelbase_m: (2.45, 2.70),
        track_m: (1.58, 1.66),
        cg_height_m: (0.45, 0.50),
        unsprung_kg: (38.0, 44.0),
        drag_area_m2: (0.55, 0.62),
        run_flat: true,
        chassis: true,
        ride_height: true,
    },
    Segment {
        name: "all-wheel-drive SUV",
        mass_kg: (1700.0, 2300.0),
        drive: &[DrivenAxle::All],
        front_share: (0.52, 0.57),
        sizes: &["235/65 R17", "235/60 R18", "255/55 R19"],
        placard_kpa: (230.0, 270.0),
        wheelbase_m: (2.70, 2.90),
        track_m: (1.58, 1.66),
        cg_height_m: (0.62, 0.70),
        unsprung_kg: (50.0, 58.0),
        drag_area_m2: (0.80, 0.92),
        run_flat: true,
        chassis: true,
        ride_height: false,
    },
    Segment {
        name: "large SUV",
        mass_kg: (2200.0, 2800.0),
        drive: &[DrivenAxle::All],
        front_share: (0.52, 0.57),
        sizes: &["265/50 R20", "275/45 R21", "285/40 R22"],
        placard_kpa: (240.0, 300.0),
        wheelbase_m: (2.95, 3.10),
        track_m: (1.64, 1.72),
        cg_height_m: (0.66, 0.74),
        unsprung_kg: (58.0, 68.0),
        drag_area_m2: (0.92, 1.05),
        run_flat: false,
        chassis: true,
        ride_height: true,
    },
    Segment {
        name: "van",
        mass_kg: (1800.0, 2600.0),
        drive: &[DrivenAxle::Front, DrivenAxle::Rear],
        front_share: (0.55, 0.60),
        sizes: &["215/65 R16", "225/65 R16", "235/65 R16"],
        placard_kpa: (350.0, 450.0),
        wheelbase_m: (3.00, 3.40),
        track_m: (1.62, 1.72),
        cg_height_m: (0.70, 0.80),
        unsprung_kg: (48.0, 56.0),
        drag_area_m2: (1.00, 1.20),
        run_flat: false,
        chassis: false,
        ride_height: false,
    },
];

/// One variant of the fleet.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// Its number in the fleet.
    pub number: usize,
    /// Its half.
    pub half: Half,
    /// Its market segment.
    pub segment: &'static str,
    /// The sensors its ECU sees.
    pub sensors: SensorSet,
    /// The vehicle.
    pub vehicle: VehicleDescription,
}

/// A fleet of variants drawn from a seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Fleet {
    seed: u64,
    size: usize,
}

impl Fleet {
    /// The fleet every figure is measured on: [`FLEET_SIZE`] variants from [`FLEET_SEED`].
    pub fn standard() -> Fleet {
        Fleet::new(FLEET_SEED, FLEET_SIZE)
    }

    /// `size` variants drawn from `seed`.
    pub fn new(seed: u64, size: usize) -> Fleet {
        Fleet { seed, size }
    }

    /// How many variants it holds.
    pub fn len(&self) -> usize {
        self.size
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.size == 0
    }

    /// Variant `n` (`None` past the end).
    pub fn variant(&self, n: usize) -> Option<Variant> {
        if n < self.size {
            draw(self.seed, n)
        } else {
            None
        }
    }

    /// Every variant, in order.
    pub fn variants(&self) -> Vec<Variant> {
        (0..self.size).filter_map(|n| draw(self.seed, n)).collect()
    }
}

fn draw(seed: u64, n: usize) -> Option<Variant> {
    let (m, round) = (n / 2, n / 2 / SEGMENTS.len());
    let segment = SEGMENTS.get(m % SEGMENTS.len())?;
    let sensors = SensorSet::of(n);
    let mut rng = Stream::new(seed, 1000 + n as u64);
    let mut within = |(lo, hi): (f64, f64)| rng.uniform(lo, hi);
    let mass = within(segment.mass_kg).round();
    let front_share = within(segment.front_share);
    let placard = within(segment.placard_kpa).round();
    let wheelbase = within(segment.wheelbase_m);
    let track = within(segment.track_m);
    let cg_height = within(segment.cg_height_m);
    let unsprung = within(segment.unsprung_kg);
    let drag_area = within(segment.drag_area_m2);
    let body_hz = within((1.0, 1.4));
    let damping = within((0.22, 0.35));
    let torsion_hz = within((38.0, 52.0));
    let air_share = within((0.4, 0.6));
    let steering = within((13.0, 17.0));
    let understeer = within((0.0015, 0.004));
    let roll_front = within((0.5, 0.65));
    let rolling = within((0.010, 0.013));
    let slip = within((14.0, 20.0));
    let run_flat = segment.run_flat && round == 1;
    let chassis = segment.chassis && round != 1;
    let size_text = segment.sizes.get(round % segment.sizes.len())?;
    let size: TyreSize = size_text.parse().ok()?;
    let construction = if run_flat {
        TyreConstruction::RunFlat
    } else if size.aspect_percent <= 45.0 {
        TyreConstruction::LowProfile
    } else {
        TyreConstruction::Standard
    };
    let drive = *segment.drive.get(round % segment.drive.len())?;
    // Springs for the body mode at curb weight, dampers for the damping ratio.
    let sprung_corner = |share: f64| (share * mass - 2.0 * unsprung) / 2.0;
    let axle = |share: f64, placard_kpa: f64| {
        let ms = sprung_corner(share);
        let ks = ms * (std::f64::consts::TAU * body_hz).powi(2);
        AxleDescription {
            track_m: track,
            unsprung_mass_kg: unsprung,
            spring_n_per_m: ks,
            damper_ns_per_m: 2.0 * damping * (ks * ms).sqrt(),
            placard_pressure_kpa: placard_kpa,
            tyre: None,
        }
    };
    // A van's rear tyres are inflated for the payload.
    let rear_placard = if segment.name == "van" {
        (placard + 50.0).min(450.0)
    } else {
        placard
    };
    let defaults = VehicleDescription::default();
    let vehicle = VehicleDescription {
        name: format!(
            "fleet-{n:02} {} {:.0} kg {:.0} % front {:?} {size_text} {construction:?} {}",
            segment.name,
            mass,
            100.0 * front_share,
            drive,
            sensors.name()
        ),
        curb_mass_kg: mass,
        wheelbase_m: wheelbase,
        cg_to_front_axle_m: None,
        front_weight_share: Some(front_share),
        cg_height_m: cg_height,
        drive,
        steering_ratio: steering,
        understeer_gradient_rad_per_mps2: understeer,
        roll_stiffness_front_share: roll_front,
        drag_area_m2: drag_area,
        rolling_resistance: rolling,
        slip_stiffness_per_load: slip,
        front: axle(front_share, placard),
        rear: axle(1.0 - front_share, rear_placard),
        tyre: TyreDescription {
            size: Some(size),
            construction: Some(construction),
            ..TyreDescription::default()
        },
        torsion: TorsionDescription {
            frequency_hz: torsion_hz,
            pressure_share: air_share,
            ..TorsionDescription::default()
        },
        sensors: sensor_fit(sensors, chassis, segment.ride_height),
        ..defaults
    };
    Some(Variant {
        number: n,
        half: Half::of(n),
        segment: segment.name,
        sensors,
        vehicle,
    })
}

fn sensor_fit(set: SensorSet, chassis: bool, ride_height: bool) -> SensorFit {
    let esc = matches!(set, SensorSet::Esc | SensorSet::EscNoGps);
    SensorFit {
        high_rate_wheel_speed_hz: if esc { 1000.0 } else { 0.0 },
        tooth_times: esc,
        gps: matches!(set, SensorSet::Esc | SensorSet::CanGps),
        chassis_sensors: chassis,
        ride_height: chassis && ride_height,
        ..SensorFit::default()
    }
}

/// Parses `A..B` (inclusive-exclusive, like a Rust range), `A..`, `..B` or `N` into the
/// variant numbers it names of a fleet of `size`.
pub fn parse_range(text: &str, size: usize) -> Result<std::ops::Range<usize>, String> {
    let bad = || format!("`{text}` is not a range of variants (e.g. 0..8, 5, 40..)");
    let number = |s: &str| s.trim().parse::<usize>().map_err(|_| bad());
    let range = match text.split_once("..") {
        Some((a, b)) => {
            let lo = if a.trim().is_empty() { 0 } else { number(a)? };
            let hi = if b.trim().is_empty() {
                size
            } else {
                number(b)?
            };
            lo..hi
        }
        None => {
            let n = number(text)?;
            n..n + 1
        }
    };
    if range.start >= range.end || range.end > size {
        return Err(format!(
            "`{text}`: the fleet has variants 0..{size}, and the range must not be empty"
        ));
    }
    Ok(range)
}

#[cfg(test)]
mod tests {
    use super::*;
    use itpms_core::Axle;

    #[test]
    fn every_variant_is_a_valid_car_within_its_stated_ranges() {
        let fleet = Fleet::standard();
        assert_eq!(fleet.len(), FLEET_SIZE);
        for v in fleet.variants() {
            let car = &v.vehicle;
            car.check().unwrap_or_else(|e| panic!("{}: {e}", car.name));
            let segment = &SEGMENTS[v.number / 2 % SEGMENTS.len()];
            assert!((segment.mass_kg.0..=segment.mass_kg.1).contains(&car.curb_mass_kg));
            let share = car.front_weight_share();
            assert!(
                (segment.front_share.0 - 1e-9..=segment.front_share.1 + 1e-9).contains(&share),
                "{}: {share}",
                car.name
            );
            // The body mode at curb weight lies in 1.0-1.4 Hz (springs alone: the tyre in
            // series lowers it a little).
            let c = car.corner(Axle::Front);
            let body_hz = (c.ks_n_per_m / c.ms_kg).sqrt() / std::f64::consts::TAU;
            assert!((0.99..=1.41).contains(&body_hz), "{}: {body_hz}", car.name);
        }
    }

    #[test]
    fn the_fleet_spans_the_market_in_both_halves() {
        let variants = Fleet::standard().variants();
        for half in [Half::Tuning, Half::Test] {
            let in_half: Vec<_> = variants.iter().filter(|v| v.half == half).collect();
            let masses: Vec<f64> = in_half.iter().map(|v| v.vehicle.curb_mass_kg).collect();
            let lightest = masses.iter().copied().fold(f64::INFINITY, f64::min);
            let heaviest = masses.iter().copied().fold(0.0, f64::max);
            assert!(
                lightest < 1150.0 && heaviest > 2200.0,
                "{lightest} {heaviest}"
            );
            for drive in [DrivenAxle::Front, DrivenAxle::Rear, DrivenAxle::All] {
                assert!(
                    in_half.iter().any(|v| v.vehicle.drive == drive),
                    "{drive:?}"
                );
            }
            for set in [
                SensorSet::Esc,
                SensorSet::CanGps,
                SensorSet::Can,
                SensorSet::EscNoGps,
            ] {
                assert!(in_half.iter().any(|v| v.sensors == set), "{set:?}");
            }
            for c in [
                TyreConstruction::Standard,
                TyreConstruction::LowProfile,
                TyreConstruction::RunFlat,
            ] {
                assert!(
                    in_half
                        .iter()
                        .any(|v| v.vehicle.tyre.construction == Some(c)),
                    "{half:?} {c:?}"
                );
            }
            let rims: Vec<f64> = in_half
                .iter()
                .filter_map(|v| v.vehicle.tyre.size.map(|s| s.rim_in))
                .collect();
            assert!(rims.iter().any(|r| *r <= 14.0) && rims.iter().any(|r| *r >= 21.0));
            assert!(
                in_half
                    .iter()
                    .any(|v| v.vehicle.rear.placard_pressure_kpa >= 350.0)
            );
            // Suspension sensors: ride height and body accelerometers, body accelerometers
            // only, neither.
            let fit = |v: &&Variant| {
                let s = v.vehicle.sensors;
                (s.chassis_sensors, s.ride_height && s.chassis_sensors)
            };
            for kind in [(true, true), (true, false), (false, false)] {
                let with: Vec<usize> = in_half
                    .iter()
                    .filter(|v| fit(v) == kind)
                    .map(|v| v.number)
                    .collect();
                println!("{half:?}, body accelerometers and ride height {kind:?}: {with:?}");
                assert!(!with.is_empty(), "{half:?} {kind:?}");
            }
        }
    }

    #[test]
    fn variants_are_reproducible_and_halves_alternate() {
        let a = Fleet::standard();
        assert_eq!(a.variant(7), Fleet::standard().variant(7));
        assert_eq!(a.variant(FLEET_SIZE), None);
        assert_eq!(Half::of(4), Half::Tuning);
        assert_eq!(Half::of(5), Half::Test);
        assert_ne!(a.variant(3), Fleet::new(1, FLEET_SIZE).variant(3));
    }

    #[test]
    fn ranges_read_as_written() {
        assert_eq!(parse_range("0..8", 48), Ok(0..8));
        assert_eq!(parse_range("40..", 48), Ok(40..48));
        assert_eq!(parse_range("..3", 48), Ok(0..3));
        assert_eq!(parse_range("5", 48), Ok(5..6));
        for bad in ["8..2", "0..49", "x", "3..3"] {
            assert!(parse_range(bad, 48).is_err(), "{bad}");
        }
    }
}
