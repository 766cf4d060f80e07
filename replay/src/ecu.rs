//! A car's ECU over many drives: the supervisor built at every ignition on, restored from its
//! snapshot slots, stored at every ignition off.

use itpms_core::PerWheel;
use itpms_detectors::{Config, Registry};
use itpms_sim::{SimConfig, Simulator, Tick};
use itpms_supervisor::snapshot::SlotStorage;
use itpms_supervisor::{SnapshotSlots, Stored, Supervisor};

use crate::ReplayError;

/// Two snapshot slots in memory: an ECU's two NVM blocks.
#[derive(Clone, Debug, Default)]
pub struct MemorySlots([Vec<u8>; 2]);

impl SlotStorage for MemorySlots {
    type Error = std::convert::Infallible;

    fn read_slot(&mut self, index: usize, out: &mut Vec<u8>) -> Result<(), Self::Error> {
        out.clear();
        if let Some(s) = self.0.get(index) {
            out.extend_from_slice(s);
        }
        Ok(())
    }

    fn write_slot(&mut self, index: usize, bytes: &[u8]) -> Result<(), Self::Error> {
        if let Some(s) = self.0.get_mut(index) {
            *s = bytes.to_vec();
        }
        Ok(())
    }
}

/// How a drive ended.
pub struct DriveEnd {
    /// The supervisor at ignition off (its state is stored in the slots).
    pub supervisor: Supervisor,
    /// Driving time, s.
    pub driving_s: f64,
    /// Distance driven, m.
    pub distance_m: f64,
    /// Each tyre's air temperature above the ambient at ignition off (the simulator's
    /// truth: for starting the next drive from it, never shown to the supervisor), K.
    pub temperature_rise_k: PerWheel<f64>,
}

/// A car's ECU: at every ignition on a supervisor is built from the configuration and
/// restored from the snapshot slots (a restore that fails is counted, and the supervisor
/// starts afresh, as an ECU's would); at every ignition off, also within a simulated drive,
/// its state is stored. The supervisor sees only the bus data, never the truth.
///
/// ```
/// use itpms_detectors::Config;
/// use itpms_replay::Ecu;
/// use itpms_sim::{Cycle, SimConfig};
///
/// let mut ecu = Ecu::new(Config::default_set()?);
/// for seed in 1..=2 {
///     let end = ecu.drive(SimConfig::new(Cycle::Urban, 60.0, seed), seed == 1, |_, _| {})?;
///     assert!(!end.supervisor.diagnosis().tell_tale);
/// }
/// assert_eq!(ecu.restore_failures(), 0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Ecu {
    config: Config,
    registry: Registry,
    slots: SnapshotSlots<MemorySlots>,
    restore_failures: usize,
}

impl Ecu {
    /// An ECU with empty slots running the detector set of `config`.
    pub fn new(config: Config) -> Self {
        Ecu {
            config,
            registry: Registry::builtin(),
            slots: SnapshotSlots::new(MemorySlots::default()),
            restore_failures: 0,
        }
    }

    /// Restores of the stored state that failed so far (a damaged pair of slots, or a state
    /// the supervisor refused).
    pub fn restore_failures(&self) -> usize {
        self.restore_failures
    }

    fn ignition_on(&mut self) -> Result<Supervisor, ReplayError> {
        let mut supervisor = self
            .config
            .build(&self.registry)
            .map_err(|e| ReplayError::Setup(e.to_string()))?;
        match self.slots.load() {
            Ok(Stored::Snapshot(bytes)) => {
                if supervisor.restore(&bytes).is_err() {
                    self.restore_failures += 1;
                }
            }
            Ok(Stored::Empty) => {}
            Ok(Stored::Damaged) | Err(_) => self.restore_failures += 1,
        }
        Ok(supervisor)
    }

    fn ignition_off(&mut self, supervisor: &Supervisor) -> Result<(), ReplayError> {
        self.slots
            .store(&supervisor.snapshot())
            .map_err(|e| ReplayError::State(e.to_string()))
    }

    /// One drive: ignition on, reset pressed first if `reset`, the simulated `run` tick by
    /// tick (`each` after every tick; a restart within the run stores and restores, a reset
    /// within it resets), ignition off.
    pub fn drive(
        &mut self,
        run: SimConfig,
        reset: bool,
        mut each: impl FnMut(&Tick<'_>, &Supervisor),
    ) -> Result<DriveEnd, ReplayError> {
        let mut supervisor = self.ignition_on()?;
        if reset {
            supervisor.reset();
        }
        let simulation = |e: itpms_sim::SimError| ReplayError::Simulation(e.to_string());
        let mut sim = Simulator::new(run).map_err(simulation)?;
        let (mut driving_s, mut distance_m) = (0.0, 0.0);
        while let Some(tick) = sim.next_tick().map_err(simulation)? {
            if tick.truth.ignition_restart {
                self.ignition_off(&supervisor)?;
                supervisor = self.ignition_on()?;
            }
            if tick.truth.reset {
                supervisor.reset();
            }
            supervisor.update(&tick.sample);
            driving_s = tick.truth.driving_time_s;
            distance_m = tick.truth.distance_m;
            each(&tick, &supervisor);
        }
        self.ignition_off(&supervisor)?;
        Ok(DriveEnd {
            supervisor,
            driving_s,
            distance_m,
            temperature_rise_k: sim.tyre_temperature_rise_k(),
        })
    }
}
