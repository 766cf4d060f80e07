//! `itpms simulate`: write a simulated drive as CSV.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use clap::Args;
use itpms_sim::{Cycle, Fault, SimConfig, Simulator, VehicleParams};

/// Arguments of `itpms simulate`.
#[derive(Debug, Args)]
#[command(after_long_help = SIMULATE_HELP)]
pub struct SimulateArgs {
    /// Drive cycle: urban, rural, motorway, mountain, winter, rough, mixed, regulation,
    /// fmvss138.
    #[arg(
        long,
        value_name = "NAME",
        required_unless_present = "vehicle_template"
    )]
    pub cycle: Option<String>,
    /// Simulated time, s.
    #[arg(
        long = "duration-s",
        value_name = "S",
        required_unless_present = "vehicle_template",
        allow_negative_numbers = true
    )]
    pub duration_s: Option<f64>,
    /// Seed of every random thing in the run.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// A fault or event (repeatable), e.g. `puncture:fl:-20%@600s/60s`; see below.
    #[arg(long = "fault", value_name = "SPEC")]
    pub faults: Vec<String>,
    /// Vehicle file (TOML); every field optional, defaults from the default vehicle.
    #[arg(long, value_name = "FILE.toml")]
    pub vehicle: Option<PathBuf>,
    /// Output CSV file.
    #[arg(
        long,
        value_name = "FILE.csv",
        required_unless_present = "vehicle_template"
    )]
    pub out: Option<PathBuf>,
    /// Print the default vehicle file (every parameter) and exit.
    #[arg(long)]
    pub vehicle_template: bool,
}

const SIMULATE_HELP: &str = "\
Cycles (NAME):
  urban       city up to 50 km/h, stops, junction turns, roads B-D, cobbles
  rural       country roads 60-100 km/h, curves, villages, roads A-C
  motorway    100-130 km/h, expansion joints, roads A-B
  mountain    tight curves, hairpins, grades up to 8 %, roads B-C
  winter      snow and ice (friction 0.15-0.45), 30-80 km/h, roads C-D
  rough       class D (some E) roads, 30-60 km/h, frequent potholes
  mixed       urban, rural and motorway blocks
  regulation  rural and motorway at 40-130 km/h without stops (UN R141 test drive)
  fmvss138    driving held within 50-100 km/h (FMVSS 138 test drive)

Faults and events (SPEC; times in s, min or h; `/D` is a ramp or a duration):
  puncture:WHEELS:-P%@T/RAMP   air loss on wheels fl, fr, rl, rr, fl+rr, all
  diffusion:-P%@T/RAMP         slow air loss on all four
  spring:WHEEL:-P%@T/RAMP      weaker spring at a corner
  damper:WHEEL:-P%@T/RAMP      weaker damper at a corner
  load:+KGkg[:WHERE]@T         load added at a stop from T; WHERE center, front, rear,
                               trunk, left, right, hitch or a wheel
  trailer:+KGkg@T              a trailer hitched at a stop from T (8 % on the hitch)
  reset@T                      re-inflation to placard and reset (at a stop)
  tyre-change:WHEELS@T         new tyres at placard, then reset
  stop@T/D                     a stop of D
  ignition-off@T/D             a stop with the ignition off for D
  sensor:SIGNAL:MODE@T/D       SIGNAL wheel_speed_fl.., steering, yaw_rate, accel_lat,
                               accel_long, gps, chassis_accel_fl..; MODE dropout, stuck,
                               noise, nan, bias
Example: itpms simulate --cycle mixed --duration-s 1800 --seed 3 \\
           --fault puncture:fl:-20%@600s/60s --out drive.csv";

/// Runs `itpms simulate`.
pub fn run(args: SimulateArgs) -> Result<(), String> {
    if args.vehicle_template {
        print!("{}", VehicleParams::default_toml());
        return Ok(());
    }
    let cycle: Cycle = args
        .cycle
        .as_deref()
        .unwrap_or_default()
        .parse()
        .map_err(|e: itpms_sim::SimError| e.to_string())?;
    let duration_s = args.duration_s.unwrap_or_default();
    let vehicle = match &args.vehicle {
        Some(path) => VehicleParams::from_file(path).map_err(|e| e.to_string())?,
        None => VehicleParams::default(),
    };
    let faults = args
        .faults
        .iter()
        .map(|f| f.parse::<Fault>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let out_path = args.out.ok_or("--out is required")?;
    let mut sim = Simulator::new(SimConfig {
        vehicle,
        cycle,
        seed: args.seed,
        duration_s,
        faults,
    })
    .map_err(|e| e.to_string())?;
    let file = File::create(&out_path)
        .map_err(|e| format!("cannot create {}: {e}", out_path.display()))?;
    let mut out = BufWriter::new(file);
    let io = |e: std::io::Error| format!("cannot write {}: {e}", out_path.display());
    itpms_sim::csv::write_header(&mut out).map_err(io)?;
    let mut rows = 0u64;
    while let Some(tick) = sim.next_tick().map_err(|e| e.to_string())? {
        itpms_sim::csv::write_row(&mut out, &tick).map_err(io)?;
        rows += 1;
    }
    out.flush().map_err(io)?;
    eprintln!(
        "wrote {rows} ticks ({duration_s} s of {cycle}, seed {}) to {}",
        args.seed,
        out_path.display()
    );
    Ok(())
}
