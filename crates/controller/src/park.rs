//! Auto-parking (MODEL.md §5.4, the seed's Fig. 7).

use nanopush_instrument::{Instrument, InstrumentError};
use serde::{Deserialize, Serialize};

use crate::probe::{Phase, Probe};
use crate::signal::mean_std;

/// Settings of one auto-park.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParkSettings {
    /// Contact threshold F_th on the tared force, N.
    pub threshold: f64,
    /// Lowering step δz_p per control interval, m.
    pub step: f64,
    /// Longest lowering travel, m.
    pub search: f64,
    /// Park offset above the contact, m.
    pub offset: f64,
    /// Samples averaged for the tare.
    pub tare_samples: usize,
    /// Lever stiffness k, N/m (deflection correction F/k).
    pub lever_stiffness: f64,
    /// Tip radius r, m.
    pub tip_radius: f64,
    /// Retraction speed, m/s.
    pub retract_speed: f64,
    /// Arrival tolerance of the retraction, m.
    pub tolerance: f64,
}

impl ParkSettings {
    /// The task's park settings: `controller.contact_threshold`, `park_step`, `park_search`,
    /// `park_offset`, `tare_samples`, `travel_speed` (retraction), `settle_tolerance`, with
    /// the instrument's lever stiffness and tip radius.
    pub fn from_params(
        p: &nanopush_physics::params::ControllerParams,
        caps: &nanopush_instrument::Capabilities,
    ) -> Self {
        Self {
            threshold: p.contact_threshold,
            step: p.park_step,
            search: p.park_search,
            offset: p.park_offset,
            tare_samples: p.tare_samples as usize,
            lever_stiffness: caps.lever_stiffness,
            tip_radius: caps.tip_radius,
            retract_speed: p.travel_speed,
            tolerance: p.settle_tolerance,
        }
    }
}

/// Where the substrate is, as auto-parking found it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Park {
    /// Stage x, y where the park was made, m.
    pub at_m: [f64; 2],
    /// Force offset F₀ tared at the safe height, N.
    pub force_offset_n: f64,
    /// Force noise σ_F measured during the tare, N.
    pub force_noise_n: f64,
    /// z reading at the first sample with F > F_th, m.
    pub contact_reading_z_m: f64,
    /// Tared force of that sample, N.
    pub contact_force_n: f64,
    /// z_contact = reading + F/k: the stage z of the tip centre at apex contact, m.
    pub contact_z_m: f64,
    /// Substrate level in stage z: z_contact − r, m. A tip-centre height z_b above the
    /// substrate is the stage z substrate_z + z_b.
    pub substrate_z_m: f64,
    /// Park height z_park = z_contact + offset, m.
    pub park_z_m: f64,
}

/// Why parking failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParkError {
    /// No force above the threshold within the search travel.
    #[error(
        "auto-park: no substrate contact (tared force > {threshold:e} N) within {search:e} m of z travel"
    )]
    NoSurface {
        /// Threshold F_th, N.
        threshold: f64,
        /// Search travel, m.
        search: f64,
    },
    /// The instrument failed.
    #[error(transparent)]
    Instrument(#[from] InstrumentError),
}

/// Auto-park at the current x–y (MODEL.md §5.4): tare F at the current (safe) height over
/// `tare_samples` ticks, lower z by δz_p per tick until the tared force exceeds F_th, record
/// z_contact = z + F/k, then retract to z_park = z_contact + offset (overcoming the pull-off).
/// Sets the probe's force offset.
pub fn auto_park<I: Instrument>(
    probe: &mut Probe<'_, I>,
    s: &ParkSettings,
) -> Result<Park, ParkError> {
    probe.offset = 0.0;
    let raw = probe.hold(s.tare_samples, Phase::Tare)?;
    let (offset, noise) = mean_std(&raw);
    probe.offset = offset;
    let start = probe.setpoint;
    let steps = (s.search / s.step).ceil() as usize;
    for k in 1..=steps {
        let z = start[2] - k as f64 * s.step;
        let sample = probe.tick([start[0], start[1], z], Phase::Approach)?;
        if sample.force_n > s.threshold {
            let contact_z = sample.stage_m[2] + sample.force_n / s.lever_stiffness;
            let park_z = contact_z + s.offset;
            probe.move_to(
                [start[0], start[1], park_z],
                s.retract_speed,
                s.tolerance,
                1.0,
                Phase::Travel,
            )?;
            return Ok(Park {
                at_m: [start[0], start[1]],
                force_offset_n: offset,
                force_noise_n: noise,
                contact_reading_z_m: sample.stage_m[2],
                contact_force_n: sample.force_n,
                contact_z_m: contact_z,
                substrate_z_m: contact_z - s.tip_radius,
                park_z_m: park_z,
            });
        }
    }
    Err(ParkError::NoSurface {
        threshold: s.threshold,
        search: s.search,
    })
}
