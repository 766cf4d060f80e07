//! Detector frames: the parts a family of detectors shares, so that a new detector of that
//! family writes only what is its own.
//!
//! - [`CornerFeed`]: each corner's road input and chassis acceleration, in blocks of valid
//!   driving ([`between_blocks`] and [`after_block`] give the evidence around a block);
//! - [`CornerMonitor`]: a corner's estimated physical ratios tested against what was
//!   learned after a reset;
//! - [`ModelDetector`]: a whole detector from one [`CornerModel`] estimator per corner, a
//!   feed and a monitor (the continuous-time and discrete-time RLS detectors);
//! - [`IndicatorDetector`]: a whole detector from one [`CornerIndicators`] per corner, each
//!   window's indicators learned and tested for a fall with a k-of-n vote (the
//!   chassis-acceleration detectors).

mod feed;
mod indicator_detector;
mod model_detector;
mod monitor;

pub use feed::{CornerData, CornerFeed, FeedParams, after_block, between_blocks};
pub use indicator_detector::{CornerIndicators, IndicatorDetector, IndicatorTests};
pub use model_detector::{CornerModel, ModelDetector};
pub use monitor::{CornerMonitor, MONITOR_PARTS, MONITORED, MonitorParams};
