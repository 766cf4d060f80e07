//! The [`Detector`] trait every detection method implements.

use alloc::vec::Vec;

use crate::context::VehicleContext;
use crate::error::Error;
use crate::evidence::Evidence;
use crate::sample::VehicleSample;
use crate::wheel::WheelSet;
use crate::zone::OperatingZone;

/// One detection method, as the supervisor sees it.
///
/// The trait is object-safe (the supervisor holds `Box<dyn Detector>`, users add detectors
/// from their own crates) and `typetag`-compatible: no associated types or consts, no
/// generic methods. Typed machinery belongs in the building blocks underneath.
///
/// Contract:
/// - [`zone`](Self::zone) is declared once; the supervisor may cache it.
/// - [`update`](Self::update) is called every tick with irregular timing and must not panic
///   or allocate. NaN, missing or stale inputs and timestamps that do not increase give
///   [`Evidence::unavailable`] with a reason, never fault evidence.
/// - [`reset`](Self::reset) forgets what was learned (the driver re-inflated and pressed
///   reset); [`snapshot`](Self::snapshot) and [`restore`](Self::restore) keep it across
///   ignition cycles, so a restored detector continues exactly as the original would.
///
/// A complete detector, which compares each wheel's speed with the mean of the four against
/// a reference learned after reset:
///
/// ```
/// use itpms_core::{
///     ContextQuantity, Detector, Error, Evidence, Hypothesis, Magnitude, OperatingZone,
///     PerWheel, SignalId, SignalSet, StateReader, StateWriter, Trapezoid, Unavailable,
///     VehicleContext, VehicleSample, Wheel,
/// };
///
/// /// Speed ratio of each wheel to the mean of the four, against a learned reference.
/// pub struct SpeedRatio {
///     zone: OperatingZone,
///     reference: PerWheel<f64>,
///     ticks_learned: u64,
///     last_time_s: f64,
/// }
///
/// impl SpeedRatio {
///     /// Ticks averaged into the reference after a reset.
///     const LEARN_TICKS: u64 = 1000;
///     /// Ratio change that a -20 % tyre typically causes.
///     const SENSITIVITY: f64 = 0.005;
///     /// Standard deviation of the per-tick ratio noise.
///     const NOISE_SD: f64 = 0.01;
///
///     pub fn new() -> Result<Self, Error> {
///         let zone = OperatingZone::new()
///             .with_range(ContextQuantity::SpeedMps, Trapezoid::at_least(8.0, 11.0)?)
///             .with_range(ContextQuantity::AccelLatMps2, Trapezoid::at_most(1.0, 2.0)?)
///             .requiring(SignalSet::of(&[SignalId::WheelSpeed]))
///             .with_braking_factor(0.0);
///         Ok(SpeedRatio {
///             zone,
///             reference: PerWheel::splat(0.0),
///             ticks_learned: 0,
///             last_time_s: f64::NEG_INFINITY,
///         })
///     }
/// }
///
/// impl Detector for SpeedRatio {
///     fn name(&self) -> &str {
///         "speed-ratio"
///     }
///     fn version(&self) -> u32 {
///         1
///     }
///     fn zone(&self) -> &OperatingZone {
///         &self.zone
///     }
///     fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
///         if !(sample.time_s > self.last_time_s) {
///             return Evidence::unavailable(Unavailable::TimeNotIncreasing);
///         }
///         self.last_time_s = sample.time_s;
///         let mut w = PerWheel::splat(0.0);
///         for wheel in Wheel::ALL {
///             match sample.wheel_speed_radps[wheel].finite() {
///                 Some(v) if v > 1.0 => w[wheel] = v,
///                 Some(_) => return Evidence::unavailable(Unavailable::OutsideConditions),
///                 None => return Evidence::unavailable(Unavailable::InvalidSignal(SignalId::WheelSpeed)),
///             }
///         }
///         let mean = w.mean();
///         let ratio = w.map(|v| v / mean - 1.0);
///         if self.ticks_learned < Self::LEARN_TICKS {
///             self.ticks_learned += 1;
///             let n = self.ticks_learned as f64;
///             for wheel in Wheel::ALL {
///                 self.reference[wheel] += (ratio[wheel] - self.reference[wheel]) / n;
///             }
///             return Evidence::unavailable(Unavailable::Learning);
///         }
///         // Gaussian mean-shift log-likelihood ratio: nominal 0 against +SENSITIVITY.
///         let mut evidence = Evidence::available(1.0);
///         let var = Self::NOISE_SD * Self::NOISE_SD;
///         for wheel in Wheel::ALL {
///             let x = ratio[wheel] - self.reference[wheel];
///             let s = Self::SENSITIVITY;
///             evidence.add(wheel, Hypothesis::Deflation, (s * x - s * s / 2.0) / var);
///             evidence.set_magnitude(
///                 wheel,
///                 Hypothesis::Deflation,
///                 Magnitude { relative_change: -0.2 * x / s, sd: 0.2 * Self::NOISE_SD / s },
///             );
///         }
///         evidence
///     }
///     fn reset(&mut self) {
///         self.reference = PerWheel::splat(0.0);
///         self.ticks_learned = 0;
///     }
///     fn snapshot(&self, out: &mut Vec<u8>) {
///         let mut w = StateWriter::new(out);
///         w.f64s(&self.reference.into_array()).u64(self.ticks_learned);
///     }
///     fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
///         let mut r = StateReader::new(self.name(), state);
///         let mut reference = [0.0; 4];
///         r.f64s(&mut reference)?;
///         let ticks = r.u64()?;
///         r.finish()?;
///         self.reference = PerWheel::from_array(reference);
///         self.ticks_learned = ticks;
///         Ok(())
///     }
/// }
///
/// // Used as the supervisor uses it: through the trait object.
/// let mut detector: Box<dyn Detector> = Box::new(SpeedRatio::new()?);
/// let context = VehicleContext::default();
/// let mut t = 0.0;
/// let mut tick = |d: &mut Box<dyn Detector>, fl: f64| {
///     t += 0.01;
///     let sample = VehicleSample {
///         time_s: t,
///         wheel_speed_radps: PerWheel::new(fl, 70.0, 70.0, 70.0).map(itpms_core::Signal::Valid),
///         ..VehicleSample::default()
///     };
///     d.update(&sample, &context)
/// };
/// for _ in 0..1000 {
///     assert!(!tick(&mut detector, 70.0).is_available()); // learning
/// }
/// let e = tick(&mut detector, 70.35); // front left rolls 0.5 % faster: smaller radius
/// assert!(e.llr(Wheel::FL, Hypothesis::Deflation) > 0.0);
/// assert!(e.llr(Wheel::FR, Hypothesis::Deflation) < 0.0);
///
/// let mut saved = Vec::new();
/// detector.snapshot(&mut saved);
/// let mut restored = SpeedRatio::new()?;
/// restored.restore(&saved)?;
/// assert!(restored.restore(&saved[..5]).is_err());
/// # Ok::<(), Error>(())
/// ```
pub trait Detector: Send {
    /// Stable name, used as the configuration tag and in snapshots (`"beta-comparator"`).
    fn name(&self) -> &str;

    /// Version of the detector's state layout; a snapshot of another version is refused.
    fn version(&self) -> u32;

    /// Where the detector can be trusted.
    fn zone(&self) -> &OperatingZone;

    /// How far this detector's deflation evidence was measured to go on tyres without a
    /// fault while added load could explain a deflation, as a share of
    /// [`DECISION_LEVEL`](crate::DECISION_LEVEL): its reliability in that context, which
    /// the supervisor's load rule uses (a detector with one decides a tyre alone there once
    /// its evidence is a margin above it). `None`, the default, when it was not measured or
    /// when added mass moves the evidence without bound (as it moves the rolling radii):
    /// then, while a load change is possible, it decides a tyre only together with a second
    /// detector.
    fn load_excursion(&self) -> Option<f64> {
        None
    }

    /// The wheels whose deflation evidence a load change could explain now, as this
    /// detector measures it (a detector that sees when its evidence arose: added mass steps
    /// the rolling radii at the stop where it goes in, a leak shrinks them over days), which
    /// the supervisor's load rule uses: a wheel left out is not suspect of a load, and the
    /// detector decides it alone. A wheel without a deflation may be in the set or not.
    /// `None`, the default, when the detector cannot tell: then all its evidence that began
    /// while a load change was possible is suspect.
    fn load_explained(&self) -> Option<WheelSet> {
        None
    }

    /// Processes one tick and reports evidence. Must not panic or allocate.
    fn update(&mut self, sample: &VehicleSample<'_>, context: &VehicleContext) -> Evidence;

    /// Forgets everything learned since construction (after re-inflation and reset).
    fn reset(&mut self);

    /// Appends the learned state to `out`: everything that survives a gap in the data (an
    /// ignition-off), such as learned references, decision statistics, a window in
    /// progress and the time of the last accepted tick, so that a restored detector gives
    /// exactly the outputs the original gives after the same gap.
    fn snapshot(&self, out: &mut Vec<u8>);

    /// Replaces the learned state with one written by [`snapshot`](Self::snapshot); on error
    /// the detector is left as it was.
    fn restore(&mut self, state: &[u8]) -> Result<(), Error>;
}
