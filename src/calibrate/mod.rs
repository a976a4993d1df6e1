//! Live calibration for `teamtree calibrate`: the [`rig`] (the in-process twin or a lab's
//! robot and cameras), the calibrations that collect their own observations on it ([`live`])
//! and the check of a calibration against a live frame ([`check`]).

pub mod check;
pub mod error;
pub mod live;
pub mod rig;

pub use error::CalibrateError;
pub use rig::Rig;

/// Seconds since the Unix epoch now (0 if the clock is before it).
pub fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}
