//! [`OperatingZone`]: where a detector can be trusted, with soft edges.

use serde::{Deserialize, Serialize};

use crate::context::{ContextQuantity, RoadClassSet, VehicleContext};
use crate::error::Error;
use crate::signal::SignalSet;

/// A soft-edged range: membership 0 below `zero_below`, rising linearly to 1 at `full_from`,
/// 1 up to `full_to`, falling linearly to 0 at `zero_above`. Open ends use infinities.
///
/// ```
/// use itpms_core::Trapezoid;
/// let speed = Trapezoid::new(8.0, 11.0, 36.0, 40.0)?;
/// assert_eq!(speed.membership(20.0), 1.0);
/// assert_eq!(speed.membership(9.5), 0.5);
/// assert_eq!(speed.membership(f64::NAN), 0.0);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trapezoid {
    zero_below: f64,
    full_from: f64,
    full_to: f64,
    zero_above: f64,
}

impl Trapezoid {
    /// A range with both edges; requires `zero_below <= full_from <= full_to <= zero_above`,
    /// none NaN (infinities are allowed for open ends).
    pub fn new(
        zero_below: f64,
        full_from: f64,
        full_to: f64,
        zero_above: f64,
    ) -> Result<Self, Error> {
        let points = [zero_below, full_from, full_to, zero_above];
        if points.iter().any(|p| p.is_nan()) {
            return Err(Error::InvalidParameter {
                name: "trapezoid",
                value: f64::NAN,
                reason: "corner points must not be NaN",
            });
        }
        if !(zero_below <= full_from && full_from <= full_to && full_to <= zero_above) {
            return Err(Error::InvalidParameter {
                name: "trapezoid",
                value: full_from,
                reason: "corner points must be ordered zero_below <= full_from <= full_to <= zero_above",
            });
        }
        Ok(Trapezoid {
            zero_below,
            full_from,
            full_to,
            zero_above,
        })
    }

    /// A range open above: 0 below `zero_below`, 1 from `full_from` on.
    pub fn at_least(zero_below: f64, full_from: f64) -> Result<Self, Error> {
        Trapezoid::new(zero_below, full_from, f64::INFINITY, f64::INFINITY)
    }

    /// A range open below: 1 up to `full_to`, 0 above `zero_above`.
    pub fn at_most(full_to: f64, zero_above: f64) -> Result<Self, Error> {
        Trapezoid::new(f64::NEG_INFINITY, f64::NEG_INFINITY, full_to, zero_above)
    }

    /// The four corner points `(zero_below, full_from, full_to, zero_above)`.
    pub fn corners(&self) -> (f64, f64, f64, f64) {
        (
            self.zero_below,
            self.full_from,
            self.full_to,
            self.zero_above,
        )
    }

    /// Membership of `x` in [0, 1]; 0 for NaN.
    pub fn membership(&self, x: f64) -> f64 {
        if x.is_nan() {
            return 0.0;
        }
        let m = if x < self.full_from {
            if x <= self.zero_below {
                0.0
            } else {
                (x - self.zero_below) / (self.full_from - self.zero_below)
            }
        } else if x > self.full_to {
            if x >= self.zero_above {
                0.0
            } else {
                (self.zero_above - x) / (self.zero_above - self.full_to)
            }
        } else {
            1.0
        };
        // Guards against an infinite x over an infinite edge (NaN) and rounding.
        if m.is_nan() { 0.0 } else { m.clamp(0.0, 1.0) }
    }
}

/// Where a detector can be trusted: soft ranges per context quantity, the road classes it
/// can use, the signals it needs, and how far braking or wheel slip spoils it.
///
/// The supervisor evaluates [`membership`](Self::membership) once per tick; the zone itself is
/// declared once when the detector is built (like `tracing`'s callsite interest).
///
/// ```
/// use itpms_core::{ContextQuantity, OperatingZone, SignalId, SignalSet, Trapezoid, VehicleContext};
/// let zone = OperatingZone::new()
///     .with_range(ContextQuantity::SpeedMps, Trapezoid::at_least(8.0, 11.0)?)
///     .requiring(SignalSet::of(&[SignalId::WheelSpeed]))
///     .with_braking_factor(0.0);
/// let ctx = VehicleContext {
///     speed_mps: 25.0,
///     available: SignalSet::of(&[SignalId::WheelSpeed]),
///     ..VehicleContext::default()
/// };
/// assert_eq!(zone.membership(&ctx), 1.0);
/// assert_eq!(zone.membership(&VehicleContext { braking: true, ..ctx }), 0.0);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OperatingZone {
    /// One optional range per [`ContextQuantity`], in its index order.
    pub ranges: [Option<Trapezoid>; ContextQuantity::COUNT],
    /// Road classes the detector can use.
    pub road_classes: RoadClassSet,
    /// Membership factor when the road class is unknown (only used when `road_classes` is
    /// not every class).
    pub unknown_road_factor: f64,
    /// Signals without which the detector cannot work at all.
    pub required_signals: SignalSet,
    /// Membership factor while braking (1 = unaffected, 0 = unusable).
    pub braking_factor: f64,
    /// Membership factor while wheels slip or slip control intervenes.
    pub slipping_factor: f64,
}

impl Default for OperatingZone {
    fn default() -> Self {
        OperatingZone::new()
    }
}

impl OperatingZone {
    /// A zone that accepts every context and needs no signal.
    pub const fn new() -> Self {
        OperatingZone {
            ranges: [None; ContextQuantity::COUNT],
            road_classes: RoadClassSet::ALL,
            unknown_road_factor: 1.0,
            required_signals: SignalSet::EMPTY,
            braking_factor: 1.0,
            slipping_factor: 1.0,
        }
    }

    /// This zone with a range on `quantity`.
    pub fn with_range(mut self, quantity: ContextQuantity, range: Trapezoid) -> Self {
        if let Some(slot) = self.ranges.get_mut(quantity as usize) {
            *slot = Some(range);
        }
        self
    }

    /// The range on `quantity`, if any.
    pub fn range(&self, quantity: ContextQuantity) -> Option<Trapezoid> {
        self.ranges.get(quantity as usize).copied().flatten()
    }

    /// This zone restricted to `classes`, with `unknown_factor` when the class is unknown.
    pub fn with_road_classes(mut self, classes: RoadClassSet, unknown_factor: f64) -> Self {
        self.road_classes = classes;
        self.unknown_road_factor = unknown_factor;
        self
    }

    /// This zone requiring `signals`.
    pub fn requiring(mut self, signals: SignalSet) -> Self {
        self.required_signals = signals;
        self
    }

    /// This zone with a membership factor while braking.
    pub fn with_braking_factor(mut self, factor: f64) -> Self {
        self.braking_factor = factor;
        self
    }

    /// This zone with a membership factor while slipping.
    pub fn with_slipping_factor(mut self, factor: f64) -> Self {
        self.slipping_factor = factor;
        self
    }

    /// Membership of `context` in the zone, in [0, 1]: the minimum (fuzzy AND) of every
    /// constrained quantity's membership, the road-class factor and the braking and slipping
    /// factors; 0 if a required signal is missing. Never NaN.
    pub fn membership(&self, context: &VehicleContext) -> f64 {
        if !context.available.contains_all(self.required_signals) {
            return 0.0;
        }
        let mut m: f64 = 1.0;
        for (q, range) in ContextQuantity::ALL.into_iter().zip(self.ranges.iter()) {
            if let Some(range) = range {
                m = m.min(range.membership(context.quantity(q)));
            }
        }
        if self.road_classes != RoadClassSet::ALL {
            let road = match context.road_class {
                Some(class) if self.road_classes.contains(class) => 1.0,
                Some(_) => 0.0,
                None => unit(self.unknown_road_factor),
            };
            m = m.min(road);
        }
        if context.braking {
            m = m.min(unit(self.braking_factor));
        }
        if context.slipping {
            m = m.min(unit(self.slipping_factor));
        }
        unit(m)
    }
}

/// Clamps to [0, 1], mapping NaN to 0.
fn unit(x: f64) -> f64 {
    if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::context::RoadClass;
    use crate::signal::SignalId;

    #[test]
    fn trapezoid_rejects_bad_corners() {
        assert!(Trapezoid::new(2.0, 1.0, 3.0, 4.0).is_err());
        assert!(Trapezoid::new(f64::NAN, 1.0, 3.0, 4.0).is_err());
        let t = Trapezoid::new(0.0, 1.0, 3.0, 5.0).unwrap();
        assert_eq!(t.membership(4.0), 0.5);
        assert_eq!(t.membership(6.0), 0.0);
        assert_eq!(t.membership(f64::INFINITY), 0.0);
        let open = Trapezoid::at_least(0.0, 1.0).unwrap();
        assert_eq!(open.membership(f64::INFINITY), 1.0);
        let step = Trapezoid::new(1.0, 1.0, 2.0, 2.0).unwrap();
        assert_eq!(step.membership(1.0), 1.0);
        assert_eq!(step.membership(0.999), 0.0);
    }

    #[test]
    fn road_class_and_signals() {
        let zone = OperatingZone::new()
            .with_road_classes(RoadClassSet::range(RoadClass::B, RoadClass::D), 0.5)
            .requiring(SignalSet::of(&[SignalId::ChassisAccel]));
        let mut ctx = VehicleContext {
            available: SignalSet::of(&[SignalId::ChassisAccel]),
            ..VehicleContext::default()
        };
        assert_eq!(zone.membership(&ctx), 0.5);
        ctx.road_class = Some(RoadClass::C);
        assert_eq!(zone.membership(&ctx), 1.0);
        ctx.road_class = Some(RoadClass::A);
        assert_eq!(zone.membership(&ctx), 0.0);
        ctx.road_class = Some(RoadClass::C);
        ctx.available = SignalSet::EMPTY;
        assert_eq!(zone.membership(&ctx), 0.0);
    }
}
