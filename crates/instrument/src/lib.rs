//! # nanopush-instrument
//!
//! What any AFM can be told and can report: the [`Instrument`] trait, the contract between
//! the pushing controllers (`nanopush-controller`) and a microscope — simulated
//! (`SimulatedAfm`, on the simulator) or real (a driver speaking, e.g., the Nanonis TCP
//! protocol). Decorators that are instruments themselves wrap any instrument:
//!
//! - [`SafetyLimits`]: maximum normal force (retracts and errors), stage range, stage speed
//!   (MODEL.md §8.3);
//! - [`Recorder`]: logs every command and reading of a session as JSON lines;
//! - [`Replay`]: plays a recorded [`Session`] back, for tests without an instrument.
//!
//! ## Conventions (MODEL.md §1.2–1.3, §5.1)
//! - SI units everywhere: m, s, N.
//! - Lab frame x, y, z; z points up along the substrate normal, so a larger stage z means the
//!   tip is farther from the sample. Stage coordinates (x, y) are the substrate point under the
//!   undeflected tip-sphere centre; z is the height of that centre in the stage's own
//!   (absolute, sensor) coordinate. The substrate height in that coordinate is unknown until
//!   the controller finds it (auto-parking, MODEL.md §5.4).
//! - The force signal F is the lever's measured normal force, N, positive when the tip is
//!   pushed away from the substrate (the deflection signal times the calibrated stiffness). It
//!   is *not* tared: the controller subtracts the offset it measures at a safe height.
//! - **Time advances only through the instrument** ([`Instrument::advance`] and
//!   [`Instrument::scan`]); a controller never reads a wall clock. A simulated instrument is
//!   therefore deterministic, and a real one reports its own clock.
//!
//! ## Mapping to a real instrument (a driver author's checklist)
//! For a Nanonis SPM controller (TCP programming interface) the natural mapping is:
//! - [`Instrument::capabilities`]: read once at connect time from the controller's calibration
//!   (piezo ranges and sensitivities, lever calibration, scan-frame limits) plus the driver's
//!   configuration; it must not change during a session.
//! - [`Instrument::set_stage_target`]: the closed-loop x–y–z set-point (`FolMe.XYPosSet` with
//!   the wait flag off for x–y, `ZCtrl.ZPosSet` with the z controller switched off for z).
//!   It must return at once and must not block on the move.
//! - [`Instrument::advance`]: wait `dt` of instrument time, then read the position sensors
//!   (`FolMe.XYPosGet`, `ZCtrl.ZPosGet`) and the deflection channel (`Signals.ValGet`,
//!   converted to N with the lever's calibration) at the end of the interval, and the
//!   controller clock for `t`. A driver that cannot hold its period returns
//!   [`InstrumentError::Hardware`] rather than silently stretching time.
//! - [`Instrument::scan`]: a tapping-mode frame (`Scan.FrameSet`, `Scan.Action`,
//!   `Scan.WaitEndOfScan`, `Scan.FrameDataGrab` of the Z channel, converted to m), engaging
//!   and disengaging amplitude feedback itself, and returning to the set-point it found.
//! - [`Instrument::now`]: the controller's clock, s, with an arbitrary origin.
//! - Communication failures, an interlock or a tripped hardware limit map to
//!   [`InstrumentError::Hardware`] with the message of the controller.

mod error;
mod record;
mod safety;
mod scan;

pub use error::{Axis, InstrumentError, Quantity};
pub use record::{Call, Recorder, Replay, Session, SessionError, Step};
pub use safety::{Limits, SafetyLimits};
pub use scan::{Scan, ScanRequest};

use serde::{Deserialize, Serialize};

/// A closed interval [min, max] of one quantity (its unit is the field's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Range {
    /// Lower end.
    pub min: f64,
    /// Upper end.
    pub max: f64,
}

impl Range {
    /// True when `value` is finite and in [min, max].
    pub fn contains(&self, value: f64) -> bool {
        value.is_finite() && value >= self.min && value <= self.max
    }
}

/// What an instrument can do, fixed for a session.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Capabilities {
    /// Closed-loop travel of each stage axis x, y, z, m (seed: 0–100 µm on every axis).
    pub stage_range: [Range; 3],
    /// Largest speed of each stage axis the hardware follows without losing its closed loop,
    /// m/s.
    pub max_speed: [f64; 3],
    /// Position-sensor resolution of each axis, m (seed: 10 nm): the step of a quantised
    /// reading, or the noise floor of an analogue (e.g. capacitive) sensor.
    pub stage_resolution: [f64; 3],
    /// Servo (position-loop) period of the stage, s: the shortest `dt` of
    /// [`Instrument::advance`] that means anything (MODEL.md §4.2: 0.1 ms).
    pub servo_period: f64,
    /// Range of the force signal, N: readings saturate outside it.
    pub force_range: Range,
    /// Resolution (one count) of the force signal, N.
    pub force_resolution: f64,
    /// Calibrated normal stiffness k of the lever, N/m: converts a force reading into the
    /// lever's deflection F/k, m (auto-parking corrects the contact height by it, §5.4).
    pub lever_stiffness: f64,
    /// Apex radius r of the tip, m (from the probe's data sheet or an SEM image).
    pub tip_radius: f64,
    /// Largest scan size S (side of the square frame), m.
    pub scan_max_size: f64,
    /// Largest number of pixels N per scan line (the frame is N×N).
    pub scan_max_pixels: usize,
}

/// One sample: what the instrument reports at the end of an [`Instrument::advance`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reading {
    /// Instrument time, s.
    pub t: f64,
    /// Measured stage position x, y, z, m (the sensor's, not the set-point).
    pub stage: [f64; 3],
    /// Measured normal force of the lever, N (positive pushes the tip away from the
    /// substrate; not tared).
    pub force: f64,
}

/// An AFM as the controllers see it. Implement this for a new instrument; see the crate
/// documentation for the mapping to a real controller.
///
/// Contract for every implementation:
/// - methods never panic on bad input: they return an [`InstrumentError`] naming the value
///   and the limit, and an error leaves the instrument in a safe, consistent state;
/// - time is monotone and changes only in [`advance`](Instrument::advance) and
///   [`scan`](Instrument::scan);
/// - [`set_stage_target`](Instrument::set_stage_target) does not move time; the stage starts
///   toward the new set-point with its own servo dynamics during the next `advance`.
pub trait Instrument {
    /// The fixed capabilities of this instrument (no communication after connect).
    fn capabilities(&self) -> Capabilities;

    /// The instrument clock, s (arbitrary origin). Equal to the `t` of the latest reading or
    /// the end of the latest scan.
    fn now(&self) -> f64;

    /// Sets the absolute closed-loop set-point of the stage, lab frame x, y, z, m (z up: a
    /// larger z is farther from the sample). Refused with
    /// [`InstrumentError::OutOfRange`] when an axis leaves [`Capabilities::stage_range`] and
    /// [`InstrumentError::NonFinite`] for NaN or infinite values; the previous set-point then
    /// stays.
    fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError>;

    /// Lets `dt` s of instrument time pass (the stage servo follows its set-point meanwhile)
    /// and returns the sample at the end of the interval. `dt` must be finite and > 0
    /// ([`InstrumentError::InvalidDuration`]).
    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError>;

    /// Records a tapping-mode image ([`ScanRequest`]). Takes instrument time (about
    /// 2·N_x·N_y·pixel_time). The instrument engages and disengages its amplitude feedback itself;
    /// afterwards the stage set-point is the request's centre in x–y and the z it had before
    /// the scan, so call it from a safe height (the park height). The image carries no
    /// ground truth.
    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError>;
}

impl<I: Instrument + ?Sized> Instrument for &mut I {
    fn capabilities(&self) -> Capabilities {
        (**self).capabilities()
    }
    fn now(&self) -> f64 {
        (**self).now()
    }
    fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError> {
        (**self).set_stage_target(target)
    }
    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
        (**self).advance(dt)
    }
    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
        (**self).scan(request)
    }
}

/// Checks a set-point against the stage range: the first axis outside it, as an error.
pub fn check_target(caps: &Capabilities, target: [f64; 3]) -> Result<(), InstrumentError> {
    for (i, (&v, range)) in target.iter().zip(caps.stage_range.iter()).enumerate() {
        let axis = Axis::ALL[i];
        if !v.is_finite() {
            return Err(InstrumentError::NonFinite {
                what: axis.setpoint_name(),
                value: v,
            });
        }
        if !range.contains(v) {
            return Err(InstrumentError::OutOfRange {
                axis,
                value: v,
                min: range.min,
                max: range.max,
            });
        }
    }
    Ok(())
}

/// Checks a duration for [`Instrument::advance`]: finite and > 0.
pub fn check_duration(dt: f64) -> Result<(), InstrumentError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(InstrumentError::InvalidDuration { dt })
    }
}

#[cfg(test)]
mod test_double {
    //! A minimal instrument for this crate's tests: an ideal stage (the reading is the
    //! set-point) over a linear-spring surface at `surface_z`, F = k_c·max(0, surface_z − z).
    use super::*;

    /// The test limits: 0–100 µm, F_max = 300 nN, 1 µm retraction, 1 ms checks, 1 s timeout.
    pub fn limits(inst: &Spring) -> crate::Limits {
        crate::Limits::within(
            &inst.capabilities(),
            Range {
                min: 0.0,
                max: 100e-6,
            },
            300e-9,
            1e-6,
            1e-3,
            1.0,
        )
    }

    #[derive(Debug, Clone)]
    pub struct Spring {
        surface_z: f64,
        stiffness: f64,
        target: [f64; 3],
        t: f64,
    }

    impl Spring {
        pub fn new(surface_z: f64, stiffness: f64) -> Self {
            Self {
                surface_z,
                stiffness,
                target: [10e-6, 10e-6, surface_z + 2e-6],
                t: 0.0,
            }
        }
    }

    impl Instrument for Spring {
        fn capabilities(&self) -> Capabilities {
            Capabilities {
                stage_range: [Range {
                    min: 0.0,
                    max: 100e-6,
                }; 3],
                max_speed: [10e-6; 3],
                stage_resolution: [1e-10; 3],
                servo_period: 1e-4,
                force_range: Range {
                    min: -1e-6,
                    max: 1e-6,
                },
                force_resolution: 1e-12,
                lever_stiffness: 16.9,
                tip_radius: 20e-9,
                scan_max_size: 10e-6,
                scan_max_pixels: 512,
            }
        }
        fn now(&self) -> f64 {
            self.t
        }
        fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError> {
            check_target(&self.capabilities(), target)?;
            self.target = target;
            Ok(())
        }
        fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
            check_duration(dt)?;
            self.t += dt;
            Ok(Reading {
                t: self.t,
                stage: self.target,
                force: self.stiffness * (self.surface_z - self.target[2]).max(0.0),
            })
        }
        fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
            request.check(&self.capabilities())?;
            let t_start = self.t;
            self.t += request.duration();
            let map = request.blank_map(0.0);
            self.target = [request.centre[0], request.centre[1], self.target[2]];
            Ok(Scan {
                request: *request,
                t_start,
                t_end: self.t,
                map,
            })
        }
    }
}
