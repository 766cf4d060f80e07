//! The signal map: a simulated drive through the simulator's DBC and map and back gives the
//! samples the car produced (within the DBC's resolution); bad maps name the field; stale,
//! short and out-of-range signals become invalid.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use std::path::Path;

use itpms_can::{Database, Frame, SampleBuilder, SignalMap, parse_candump, write_candump};
use itpms_core::{Signal, Wheel};
use itpms_sim::{Cycle, SimConfig, Simulator};

fn sim_builder() -> SampleBuilder {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("dbc");
    let db = Database::from_file(&dir.join("itpms_sim.dbc")).unwrap();
    let map = SignalMap::from_file(&dir.join("itpms_sim.toml")).unwrap();
    SampleBuilder::new(db, &map).unwrap()
}

fn close(a: Signal<f64>, b: Signal<f64>, tol: f64) -> bool {
    match (a, b) {
        (Signal::Valid(x), Signal::Valid(y)) => (x - y).abs() <= tol,
        (x, y) => x.is_present() == y.is_present() && x.is_valid() == y.is_valid(),
    }
}

#[test]
fn a_simulated_drive_survives_the_bus() {
    let mut encoder = sim_builder();
    let mut decoder = sim_builder();
    let mut sim = Simulator::new(SimConfig::new(Cycle::Urban, 120.0, 4)).unwrap();
    let mut frames = Vec::new();
    let (mut ticks, mut worst_wheel) = (0, 0.0f64);
    let mut line = Vec::new();
    let mut first = None;
    while let Some(tick) = sim.next_tick().unwrap() {
        let s = &tick.sample;
        encoder.encode(s, 1_700_000_000.0 + s.time_s, &mut frames);
        let mut out = None;
        for f in &frames {
            // Through the candump text too.
            line.clear();
            write_candump(&mut line, "can0", f).unwrap();
            let back: Frame = parse_candump(std::str::from_utf8(&line).unwrap())
                .unwrap()
                .unwrap();
            out = decoder.push(&back).or(out);
        }
        let got = out.unwrap();
        let t0 = *first.get_or_insert(s.time_s);
        assert!((got.time_s - (s.time_s - t0)).abs() < 1e-5);
        for w in Wheel::ALL {
            // 0.01 km/h at 0.31 m.
            assert!(close(
                got.wheel_speed_radps[w],
                s.wheel_speed_radps[w],
                0.0051 / 0.31 / 3.6 * 2.0
            ));
            if let (Some(a), Some(b)) =
                (got.wheel_speed_radps[w].get(), s.wheel_speed_radps[w].get())
            {
                worst_wheel = worst_wheel.max((a - b).abs());
            }
            assert!(close(
                got.chassis_accel_mps2[w],
                s.chassis_accel_mps2[w],
                0.0006
            ));
            assert!(close(
                got.suspension_deflection_m[w],
                s.suspension_deflection_m[w],
                6e-6
            ));
        }
        assert!(close(
            got.yaw_rate_radps,
            s.yaw_rate_radps,
            0.006 * std::f64::consts::PI / 180.0
        ));
        assert!(close(
            got.steering_wheel_angle_rad,
            s.steering_wheel_angle_rad,
            0.06f64.to_radians()
        ));
        assert!(close(got.accel_lat_mps2, s.accel_lat_mps2, 6e-4));
        assert!(close(
            got.vehicle_speed_mps,
            s.vehicle_speed_mps,
            0.0051 / 3.6
        ));
        assert!(close(
            got.ambient_temperature_k,
            s.ambient_temperature_k,
            0.26
        ));
        assert_eq!(got.brake_active, s.brake_active);
        assert_eq!(got.gear, s.gear);
        ticks += 1;
    }
    let stats = decoder.stats();
    println!(
        "{ticks} ticks through the bus; worst wheel-speed difference {worst_wheel:.2e} rad/s; {stats:?}"
    );
    assert_eq!(stats.samples, ticks);
    assert_eq!((stats.short, stats.ignored), (0, 0));
}

#[test]
fn bad_maps_name_the_field() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("dbc");
    let db = Database::from_file(&dir.join("itpms_sim.dbc")).unwrap();
    let cases = [
        ("tick = \"NOPE\"\n[fields]\n", "tick"),
        (
            "tick = \"WHEEL_SPEEDS\"\n[fields.wheel_speed_xx]\nmessage = \"WHEEL_SPEEDS\"\nsignal = \"WHEEL_SPEED_FL\"\n",
            "wheel_speed_xx",
        ),
        (
            "tick = \"WHEEL_SPEEDS\"\n[fields.wheel_speed_fl]\nmessage = \"WHEEL_SPEEDS\"\nsignal = \"NOPE\"\n",
            "NOPE",
        ),
        (
            "tick = \"WHEEL_SPEEDS\"\n[fields.wheel_speed_fl]\nmessage = \"WHEEL_SPEEDS\"\nsignal = \"WHEEL_SPEED_FL\"\n",
            "rolling_radius_m",
        ),
        (
            "tick = \"WHEEL_SPEEDS\"\n[fields.yaw_rate]\nmessage = \"DYNAMICS\"\nsignal = \"YAW_RATE\"\nunit = \"furlong\"\n",
            "furlong",
        ),
        ("tick = \"WHEEL_SPEEDS\"\nbogus = 1\n[fields]\n", "bogus"),
    ];
    for (text, needle) in cases {
        let e = SignalMap::parse(text)
            .and_then(|m| SampleBuilder::new(db.clone(), &m))
            .unwrap_err();
        assert!(e.to_string().contains(needle), "{needle}: {e}");
    }
}

#[test]
fn stale_short_and_out_of_range_signals_are_invalid() {
    let mut b = sim_builder();
    let frame = |t: f64, id: u32, data: &[u8]| {
        let mut f = Frame {
            time_s: t,
            id,
            len: data.len() as u8,
            ..Frame::default()
        };
        f.data[..data.len()].copy_from_slice(data);
        f
    };
    // Yaw rate 1.00 deg/s, then wheel speeds (the tick).
    b.push(&frame(0.0, 304, &[100, 0, 0, 0, 0, 0, 0, 0]));
    let wheels = [0x1A, 0x6F, 0x1A, 0x6F, 0x1A, 0x6F, 0x1A, 0x6F];
    let s = b.push(&frame(0.01, 170, &wheels)).unwrap();
    assert!((s.yaw_rate_radps.get().unwrap() - 1f64.to_radians()).abs() < 1e-12);
    assert!(s.wheel_speed_radps[Wheel::FL].is_valid());
    assert_eq!(s.gps_speed_mps, Signal::Absent);
    // 200 ms later the yaw rate (100 ms timeout) is stale.
    let s = b.push(&frame(0.21, 170, &wheels)).unwrap();
    assert_eq!(s.yaw_rate_radps, Signal::Invalid);
    // A wheel-speed frame of 4 bytes: the rear wheels are short.
    let s = b.push(&frame(0.22, 170, &wheels[..4])).unwrap();
    assert!(s.wheel_speed_radps[Wheel::FL].is_valid());
    assert_eq!(s.wheel_speed_radps[Wheel::RR], Signal::Invalid);
    // All ones: 587.68 km/h is outside [0, 250].
    let s = b.push(&frame(0.23, 170, &[0xFF; 8])).unwrap();
    assert_eq!(s.wheel_speed_radps[Wheel::FL], Signal::Invalid);
    // An unknown identifier is ignored.
    assert!(b.push(&frame(0.24, 0x7FF, &[0; 8])).is_none());
    let st = b.stats();
    assert_eq!((st.short, st.out_of_range, st.ignored), (2, 4, 1));
}

/// A VW-style message: checksum byte, 4-bit counter, a qualifier bit, a magnitude and its
/// sign bit; and a wheel-speed tick message.
const E2E_DBC: &str = r#"
BO_ 134 LWI_01: 8 XXX
 SG_ CHECKSUM : 0|8@1+ (1,0) [0|255] "" XXX
 SG_ COUNTER : 8|4@1+ (1,0) [0|15] "" XXX
 SG_ LWI_QBit_Lenkradwinkel : 15|1@1+ (1,0) [0|1] "" XXX
 SG_ LWI_Lenkradwinkel : 16|13@1+ (0.1,0) [0|800] "Unit_DegreOfArc" XXX
 SG_ LWI_VZ_Lenkradwinkel : 29|1@1+ (1,0) [0|1] "" XXX
 SG_ LWI_Status : 30|2@1+ (1,0) [0|3] "" XXX

BO_ 178 ESP_19: 8 XXX
 SG_ ESP_HL_Radgeschw_02 : 0|16@1+ (0.0075,0) [0|491.49] "Unit_KiloMeterPerHour" XXX
"#;

const E2E_MAP: &str = r#"
tick = "ESP_19"
rolling_radius_m = 0.3
[fields.steering_wheel_angle]
message = "LWI_01"
signal = "LWI_Lenkradwinkel"
sign = "LWI_VZ_Lenkradwinkel"
invalid_if = { signal = "LWI_QBit_Lenkradwinkel", value = 1 }
valid_if = { signal = "LWI_Status", value = 2 }
invalid_raw = [8191]
[fields.wheel_speed_rl]
message = "ESP_19"
signal = "ESP_HL_Radgeschw_02"
[messages.LWI_01]
counter = "COUNTER"
checksum = "CHECKSUM"
crc = { poly = 0x2F, init = 0xFF, xor_out = 0xFF, data_ids = [0x86] }
"#;

fn e2e_builder() -> SampleBuilder {
    let db = Database::parse(E2E_DBC).unwrap();
    SampleBuilder::new(db, &SignalMap::parse(E2E_MAP).unwrap()).unwrap()
}

fn lwi(t: f64, counter: u8, qbit: bool, magnitude_raw: u16, negative: bool, status: u8) -> Frame {
    let mut d = [0u8; 8];
    d[1] = counter & 0x0F | if qbit { 0x80 } else { 0 };
    let bits = u32::from(magnitude_raw & 0x1FFF)
        | if negative { 1 << 13 } else { 0 }
        | u32::from(status & 3) << 14;
    d[2] = bits as u8;
    d[3] = (bits >> 8) as u8;
    // CRC-8H2F over bytes 1..8, then the data identifier 0x86 (opendbc's
    // volkswagen_mqb_meb_checksum for LWI_01).
    let mut crc = 0xFFu8;
    for b in d[1..].iter().chain(std::iter::once(&0x86u8)) {
        crc ^= b;
        for _ in 0..8 {
            crc = if crc & 0x80 != 0 {
                (crc << 1) ^ 0x2F
            } else {
                crc << 1
            };
        }
    }
    d[0] = crc ^ 0xFF;
    let mut f = Frame {
        time_s: t,
        id: 134,
        len: 8,
        ..Frame::default()
    };
    f.data[..8].copy_from_slice(&d);
    f
}

fn tick(b: &mut SampleBuilder, t: f64) -> itpms_core::VehicleSample<'static> {
    let mut f = Frame {
        time_s: t,
        id: 178,
        len: 8,
        ..Frame::default()
    };
    f.data[..2].copy_from_slice(&[0x10, 0x27]);
    b.push(&f).unwrap()
}

#[test]
fn sign_qualifier_sentinel_counter_and_checksum() {
    let mut b = e2e_builder();
    let deg = std::f64::consts::PI / 180.0;
    // 12.3 deg, negative: -12.3 deg (to the right).
    b.push(&lwi(0.0, 0, false, 123, true, 2));
    let s = tick(&mut b, 0.005);
    assert!((s.steering_wheel_angle_rad.get().unwrap() + 12.3 * deg).abs() < 1e-9);
    assert!(
        (s.wheel_speed_radps[Wheel::RL].get().unwrap() - 0x2710 as f64 * 0.0075 / 3.6 / 0.3).abs()
            < 1e-9
    );
    // Positive.
    b.push(&lwi(0.01, 1, false, 123, false, 2));
    let s = tick(&mut b, 0.015);
    assert!((s.steering_wheel_angle_rad.get().unwrap() - 12.3 * deg).abs() < 1e-9);
    // The qualifier bit set: invalid.
    b.push(&lwi(0.02, 2, true, 123, false, 2));
    assert_eq!(
        tick(&mut b, 0.025).steering_wheel_angle_rad,
        Signal::Invalid
    );
    // The validity flag not 2: invalid.
    b.push(&lwi(0.03, 3, false, 123, false, 1));
    assert_eq!(
        tick(&mut b, 0.035).steering_wheel_angle_rad,
        Signal::Invalid
    );
    // The sentinel raw value: invalid.
    b.push(&lwi(0.04, 4, false, 8191, false, 2));
    assert_eq!(
        tick(&mut b, 0.045).steering_wheel_angle_rad,
        Signal::Invalid
    );
    // A good frame, then the same counter again (stuck): dropped, the old value stays.
    b.push(&lwi(0.05, 5, false, 100, false, 2));
    b.push(&lwi(0.055, 5, false, 200, false, 2));
    let s = tick(&mut b, 0.06);
    assert!((s.steering_wheel_angle_rad.get().unwrap() - 10.0 * deg).abs() < 1e-9);
    // A corrupted checksum: dropped.
    let mut bad = lwi(0.07, 6, false, 300, false, 2);
    bad.data[0] ^= 0x01;
    b.push(&bad);
    let s = tick(&mut b, 0.075);
    assert!((s.steering_wheel_angle_rad.get().unwrap() - 10.0 * deg).abs() < 1e-9);
    // A counter jump (frames lost) is accepted; the wrap from 15 to 0 too.
    b.push(&lwi(0.08, 15, false, 400, false, 2));
    b.push(&lwi(0.09, 0, false, 450, false, 2));
    let s = tick(&mut b, 0.095);
    assert!((s.steering_wheel_angle_rad.get().unwrap() - 45.0 * deg).abs() < 1e-9);
    let st = b.stats();
    assert_eq!(
        (st.counter_stuck, st.checksum_failed, st.qualified_invalid),
        (1, 1, 3)
    );
}

#[test]
fn encoded_frames_carry_sign_qualifier_counter_and_checksum() {
    let mut enc = e2e_builder();
    let mut dec = e2e_builder();
    let mut frames = Vec::new();
    for k in 0..40 {
        let angle = (k as f64 - 20.0) * 0.05;
        let sample = itpms_core::VehicleSample {
            time_s: k as f64 * 0.01,
            steering_wheel_angle_rad: if k == 7 {
                Signal::Invalid
            } else {
                Signal::Valid(angle)
            },
            wheel_speed_radps: itpms_core::PerWheel::splat(Signal::Valid(20.0)),
            ..Default::default()
        };
        enc.encode(&sample, sample.time_s, &mut frames);
        assert_eq!(frames.len(), 2);
        // The counter advances modulo 16 and the checksum is opendbc's.
        let lwi_frame = frames[0];
        assert_eq!(u64::from(lwi_frame.data[1] & 0x0F), k % 16);
        let mut out = None;
        for f in &frames {
            out = dec.push(f).or(out);
        }
        let got = out.expect("a sample per tick").steering_wheel_angle_rad;
        if k == 7 {
            assert_eq!(got, Signal::Invalid);
        } else {
            let v = got.get().unwrap_or_else(|| panic!("{k}: {got:?}"));
            assert!(
                (v - angle).abs() < 0.051f64.to_radians(),
                "{k}: {got:?} vs {angle}"
            );
        }
    }
    let st = dec.stats();
    assert_eq!((st.counter_stuck, st.checksum_failed), (0, 0));
}

#[test]
fn wheel_pulse_counters_unwrap_and_mark_a_gap_too_long_to_unwrap() {
    let db = Database::parse(
        r#"
BO_ 278 ESP_10: 8 XXX
 SG_ ESP_Wegimpuls_VL : 16|10@1+ (1,0) [0|1000] "" XXX
BO_ 178 ESP_19: 8 XXX
 SG_ ESP_HL_Radgeschw_02 : 0|16@1+ (0.0075,0) [0|491.49] "km/h" XXX
"#,
    )
    .unwrap();
    let map = SignalMap::parse(
        r#"
tick = "ESP_19"
rolling_radius_m = 0.3
[fields.wheel_pulses_fl]
message = "ESP_10"
signal = "ESP_Wegimpuls_VL"
teeth = 48
modulus = 1001
[fields.wheel_speed_rl]
message = "ESP_19"
signal = "ESP_HL_Radgeschw_02"
"#,
    )
    .unwrap();
    let mut b = SampleBuilder::new(db, &map).unwrap();
    let pulses = |t: f64, count: u16| {
        let mut f = Frame {
            time_s: t,
            id: 278,
            len: 8,
            ..Frame::default()
        };
        f.data[2] = count as u8;
        f.data[3] = (count >> 8) as u8 & 0x03;
        f
    };
    let tooth = 2.0 * std::f64::consts::PI / 48.0;
    let angle = |b: &mut SampleBuilder, t: f64| tick(b, t).wheel_angle_rad[Wheel::FL];
    // 990, then 30 teeth on (wrapping at 1001), then a lost frame and 30 more.
    b.push(&pulses(0.0, 990));
    assert_eq!(angle(&mut b, 0.001), Signal::Valid(0.0));
    b.push(&pulses(0.02, 19));
    let a = angle(&mut b, 0.021).get().unwrap();
    assert!((a - 30.0 * tooth).abs() < 1e-9, "{a}");
    b.push(&pulses(0.06, 49));
    let a = angle(&mut b, 0.061).get().unwrap();
    assert!((a - 60.0 * tooth).abs() < 1e-9, "{a}");
    // 2 s without a frame (longer than the 100 ms timeout): the tick after is invalid, the
    // count goes on from the new value.
    b.push(&pulses(2.06, 500));
    assert_eq!(angle(&mut b, 2.061), Signal::Invalid);
    b.push(&pulses(2.08, 510));
    let a = angle(&mut b, 2.081).get().unwrap();
    assert!((a - 70.0 * tooth).abs() < 1e-9, "{a}");
    // A map without the teeth is refused, naming the field.
    let e = SignalMap::parse(
        "tick = \"ESP_19\"\n[fields.wheel_pulses_fl]\nmessage = \"ESP_10\"\nsignal = \"ESP_Wegimpuls_VL\"\n",
    )
    .and_then(|m| SampleBuilder::new(b.database().clone(), &m))
    .unwrap_err();
    assert!(
        e.to_string().contains("wheel_pulses_fl") && e.to_string().contains("teeth"),
        "{e}"
    );
}

#[test]
fn the_fuzz_seed_with_every_new_rule_compiles_against_the_simulators_dbc() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let db = Database::from_file(&dir.join("dbc/itpms_sim.dbc")).unwrap();
    let text =
        std::fs::read_to_string(dir.join("../fuzz/corpus/signal_map/e2e_rules.toml")).unwrap();
    SampleBuilder::new(db, &SignalMap::parse(&text).unwrap()).unwrap();
}
