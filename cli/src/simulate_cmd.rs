//! `itpms simulate`: write a simulated drive as CSV.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use clap::Args;
use itpms_core::{RoadClass, VehicleSample, Wheel};
use itpms_sim::{Cycle, Fault, SimConfig, Simulator, VehicleDescription};

/// Arguments of `itpms simulate`.
#[derive(Debug, Args)]
#[command(after_long_help = SIMULATE_HELP)]
pub struct SimulateArgs {
    /// Drive cycle: urban, rural, motorway, mountain, winter, rough, mixed, regulation,
    /// fmvss138.
    #[arg(
        long,
        value_name = "NAME",
        required_unless_present_any = ["vehicle_template", "fleet_vehicle"]
    )]
    pub cycle: Option<String>,
    /// Simulated time, s.
    #[arg(
        long = "duration-s",
        value_name = "S",
        required_unless_present_any = ["vehicle_template", "fleet_vehicle"],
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
        required_unless_present_any = ["vehicle_template", "fleet_vehicle"]
    )]
    pub out: Option<PathBuf>,
    /// One ISO 8608 road class (A-H) for the whole drive instead of the cycle's mix.
    #[arg(long, value_name = "CLASS")]
    pub road_class: Option<String>,
    /// Fit the car with a road-input signal (a road-preview sensor, or a test rig: the
    /// vehicle file's `sensors.road_preview_noise_m` sets its noise).
    #[arg(long)]
    pub road_input: bool,
    /// Also write the high-rate signals (500 Hz by default) to this CSV: `time_s`,
    /// `road_input_{w}_m` (with --road-input), `chassis_accel_{w}_mps2`.
    #[arg(long, value_name = "FILE.csv")]
    pub high_rate: Option<PathBuf>,
    /// Print the default vehicle file (every parameter) and exit.
    #[arg(long)]
    pub vehicle_template: bool,
    /// Print variant N of the fleet (`itpms_sim::fleet`, 48 variants) as a vehicle file and
    /// exit.
    #[arg(long, value_name = "N")]
    pub fleet_vehicle: Option<usize>,
    /// Output format: the simulator's CSV, or a candump log of the bus through --dbc and
    /// --map.
    #[arg(long, value_name = "csv|candump", default_value = "csv")]
    pub format: String,
    /// The DBC file of the candump log.
    #[arg(long, value_name = "FILE.dbc")]
    pub dbc: Option<PathBuf>,
    /// The signal map of the candump log (which message and signal carries each field).
    #[arg(long, value_name = "FILE.toml")]
    pub map: Option<PathBuf>,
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
        print!("{}", itpms_sim::vehicle::default_toml());
        return Ok(());
    }
    if let Some(n) = args.fleet_vehicle {
        let fleet = itpms_sim::fleet::Fleet::standard();
        let v = fleet.variant(n).ok_or_else(|| {
            format!(
                "--fleet-vehicle {n}: the fleet has variants 0 to {}",
                fleet.len() - 1
            )
        })?;
        println!(
            "# Fleet variant {n} ({:?} half): {}, sensors {:?}",
            v.half, v.segment, v.sensors
        );
        print!("{}", itpms_sim::vehicle::to_toml(&v.vehicle));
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
        Some(path) => itpms_sim::vehicle::from_file(path).map_err(|e| e.to_string())?,
        None => VehicleDescription::default(),
    };
    let faults = args
        .faults
        .iter()
        .map(|f| f.parse::<Fault>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let road_class = match &args.road_class {
        Some(c) => Some(
            c.parse::<RoadClass>()
                .map_err(|e| format!("--road-class {c}: {e}"))?,
        ),
        None => None,
    };
    let out_path = args.out.ok_or("--out is required")?;
    let mut vehicle = vehicle;
    vehicle.sensors.road_preview |= args.road_input;
    let mut high_rate = match &args.high_rate {
        Some(path) => {
            let file =
                File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
            let mut w = BufWriter::new(file);
            high_rate_header(&mut w, vehicle.sensors.road_preview)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            Some((w, path.clone()))
        }
        None => None,
    };
    let mut sim = Simulator::new(SimConfig {
        vehicle,
        cycle,
        seed: args.seed,
        duration_s,
        faults,
        road_class,
        tyres: None,
        clock_start_s: 0.0,
    })
    .map_err(|e| e.to_string())?;
    let mut encoder = match args.format.as_str() {
        "csv" => None,
        "candump" => {
            let (Some(dbc), Some(map)) = (&args.dbc, &args.map) else {
                return Err("--format candump needs --dbc FILE.dbc and --map FILE.toml".into());
            };
            Some(itpms_replay::sample_builder(dbc, map).map_err(|e| e.to_string())?)
        }
        other => return Err(format!("--format {other}: not csv or candump")),
    };
    let file = File::create(&out_path)
        .map_err(|e| format!("cannot create {}: {e}", out_path.display()))?;
    let mut out = BufWriter::new(file);
    let rows =
        itpms_replay::write_log(
            &mut sim,
            &mut out,
            encoder.as_mut(),
            |tick| match &mut high_rate {
                Some((w, _)) => high_rate_rows(w, &tick.sample),
                None => Ok(()),
            },
        )
        .map_err(|e| match e {
            itpms_replay::ReplayError::Log(m) => {
                format!("cannot write {}: {m}", out_path.display())
            }
            e => e.to_string(),
        })?;
    if let Some((mut w, path)) = high_rate {
        w.flush()
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        eprintln!("wrote the high-rate signals to {}", path.display());
    }
    eprintln!(
        "wrote {rows} ticks ({duration_s} s of {cycle}, seed {}) to {}",
        args.seed,
        out_path.display()
    );
    Ok(())
}

fn high_rate_header(out: &mut impl Write, road_input: bool) -> std::io::Result<()> {
    let mut cols = vec!["time_s".to_string()];
    if road_input {
        cols.extend(Wheel::ALL.iter().map(|w| format!("road_input_{w}_m")));
    }
    cols.extend(Wheel::ALL.iter().map(|w| format!("chassis_accel_{w}_mps2")));
    writeln!(out, "{}", cols.join(","))
}

/// One row per high-rate sample of the tick's blocks (chassis acceleration, and road input
/// when the car has it); blocks that do not line up are left out.
fn high_rate_rows(out: &mut impl Write, s: &VehicleSample<'_>) -> std::io::Result<()> {
    let chassis = Wheel::ALL.map(|w| s.chassis_accel_high_rate[w]);
    let road = Wheel::ALL.map(|w| s.road_input_high_rate[w]);
    let Some(Some(first)) = chassis.first().copied() else {
        return Ok(());
    };
    let n = first.values.len();
    let lined_up = |b: &Option<itpms_core::Block<'_>>| {
        b.is_some_and(|b| b.values.len() == n && b.sample_period_s == first.sample_period_s)
    };
    if !chassis.iter().all(lined_up) {
        return Ok(());
    }
    let with_road = road.iter().all(lined_up);
    for k in 0..n {
        write!(
            out,
            "{}",
            first.start_time_s + k as f64 * first.sample_period_s
        )?;
        if with_road {
            for b in road.iter().flatten() {
                write!(out, ",{}", b.values.get(k).copied().unwrap_or(f64::NAN))?;
            }
        }
        for b in chassis.iter().flatten() {
            write!(out, ",{}", b.values.get(k).copied().unwrap_or(f64::NAN))?;
        }
        writeln!(out)?;
    }
    Ok(())
}
