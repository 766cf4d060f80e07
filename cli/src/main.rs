//! `itpms`: the command line of the itpms indirect tyre-pressure monitoring library.
//!
//! Every error ends the program with a non-zero exit code and a one-line message on stderr.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod calibration;
mod can_cmd;
mod evaluate_cmd;
mod fleet_cmd;
mod fleet_eval;
mod fleet_full;
mod identify_cmd;
mod magnitude;
mod map_cmd;
mod model_cmd;
mod patterns;
mod regulation_cmd;
mod replay_cmd;
mod report;
mod simulate_cmd;
mod soak;
mod year;

/// Indirect tyre-pressure and suspension fault detection.
#[derive(Debug, Parser)]
#[command(name = "itpms", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print vehicle models (transfer functions, poles).
    #[command(subcommand)]
    Model(model_cmd::ModelCommand),
    /// Simulate a drive and write it as CSV, one row per CAN tick.
    Simulate(simulate_cmd::SimulateArgs),
    /// Run the simulated UN R141 and FMVSS 138 procedures with the fused diagnosis; exit 0
    /// only if every test passes.
    Regulation(regulation_cmd::RegulationArgs),
    /// Run the scenario matrix (tyre patterns, suspension faults, fault-free hours) and report
    /// detection, isolation and false alarms, fused and per detector.
    Evaluate(evaluate_cmd::EvaluateArgs),
    /// Identify a corner's transfer function from a recording of road input and chassis
    /// acceleration (batch least squares and instrumental variables), with the physical
    /// parameters it implies and the fit.
    Identify(identify_cmd::IdentifyArgs),
    /// Decode a CAN log (candump, Vector ASC or BLF, ASAM MDF4) with a DBC file: one line, or one JSON
    /// object, per frame of a message the DBC knows.
    Decode(can_cmd::DecodeArgs),
    /// Run the supervisor over a recorded drive (CAN logs with their DBC and signal map, or
    /// the CSV `itpms simulate` writes): one line per diagnosis change, one per lasting
    /// change of a detector's status (naming the signal it misses), and a summary with each
    /// detector's share of time available, learning, outside its zone or missing a signal.
    Replay(replay_cmd::ReplayArgs),
    /// Signal maps: `itpms map check LOG --dbc F --map F` reports what a map gives from a
    /// log, field by field, and what the detectors need that it does not give.
    Map(map_cmd::MapArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            // One line: clap's first line names the argument and the problem.
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("error: invalid command line");
            eprintln!("{first}");
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Model(cmd) => model_cmd::run(cmd),
        Command::Simulate(args) => simulate_cmd::run(args),
        Command::Regulation(args) => regulation_cmd::run(args),
        Command::Evaluate(args) => evaluate_cmd::run(args),
        Command::Identify(args) => identify_cmd::run(args),
        Command::Decode(args) => can_cmd::decode(args),
        Command::Replay(args) => replay_cmd::replay(args),
        Command::Map(args) => map_cmd::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
