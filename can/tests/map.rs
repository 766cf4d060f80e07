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
    let encoder = sim_builder();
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
