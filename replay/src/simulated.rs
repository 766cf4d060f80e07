//! Driving a supervisor through a simulated run as an ECU application does.

use itpms_detectors::Config;
use itpms_sim::{SimConfig, Simulator, Tick};
use itpms_supervisor::Supervisor;

use crate::{Ecu, ReplayError};

/// Runs the simulated drive `run` through a supervisor built from `config`, calling `each`
/// after every tick. At every ignition restart the supervisor is stored as a snapshot and a
/// new one is restored from it; when the driver presses reset, the supervisor is reset. The
/// supervisor sees only the bus data, never the truth. A restore that fails is an error.
pub fn drive(
    config: &Config,
    run: SimConfig,
    each: impl FnMut(&Tick<'_>, &Supervisor),
) -> Result<Supervisor, String> {
    let mut ecu = Ecu::new(config.clone());
    let end = ecu.drive(run, false, each).map_err(|e| e.to_string())?;
    if ecu.restore_failures() > 0 {
        return Err("restoring the snapshot at an ignition restart failed".into());
    }
    Ok(end.supervisor)
}

/// The candump time of a simulated drive's start, s since the epoch (2026-01-01 00:00 UTC).
pub const CANDUMP_EPOCH_S: f64 = 1_767_225_600.0;

/// Writes a simulated drive as a log, one tick at a time: the simulator's CSV (header and
/// rows, with the ground truth) without an `encoder`, or a candump log of the bus through
/// the `encoder` (the signal map's sample builder), timed as candump times it (seconds
/// since the epoch, from [`CANDUMP_EPOCH_S`]). `each` sees every tick after it is written.
/// Returns the ticks written; an error of writing is a [`ReplayError::Log`].
pub fn write_log(
    sim: &mut Simulator,
    out: &mut impl std::io::Write,
    mut encoder: Option<&mut itpms_can::SampleBuilder>,
    mut each: impl FnMut(&Tick<'_>) -> std::io::Result<()>,
) -> Result<u64, ReplayError> {
    let io = |e: std::io::Error| ReplayError::Log(e.to_string());
    if encoder.is_none() {
        itpms_sim::csv::write_header(out).map_err(io)?;
    }
    let mut frames = Vec::new();
    let mut rows = 0u64;
    while let Some(tick) = sim
        .next_tick()
        .map_err(|e| ReplayError::Simulation(e.to_string()))?
    {
        match encoder.as_deref_mut() {
            None => itpms_sim::csv::write_row(out, &tick).map_err(io)?,
            Some(enc) => {
                enc.encode(
                    &tick.sample,
                    CANDUMP_EPOCH_S + tick.sample.time_s,
                    &mut frames,
                );
                for f in &frames {
                    itpms_can::write_candump(out, "can0", f).map_err(io)?;
                }
            }
        }
        each(&tick).map_err(io)?;
        rows += 1;
    }
    out.flush().map_err(io)?;
    Ok(rows)
}
