//! # nanopush-dataset
//!
//! A labelled benchmark set of simulated noisy force traces of every motion behaviour
//! (MODEL.md §11.2 "Tests"), with the simulator's ground-truth landmarks: what
//! `nanopush dataset` writes and `nanopush analyze --evaluate` scores.
//!
//! - [`generate`]: trace `index` of a set, aimed at behaviour [`class_of`]`(index, rotation)`
//!   (index mod 6 over [`classes`]; mod 5 without rotation), its scenario variation drawn
//!   from a Pcg64 seeded with the trace's seed ([`variation`]), simulated, labelled
//!   ([`label`]) and returned as a [`Record`] and a [`PushTrace`] (the `trace.csv` columns).
//!   The caller derives the trace seed from the set's seed and the index (the CLI uses the
//!   sweep's SplitMix64 split `point_seed(seed, index)`), so a set does not depend on the
//!   order or the thread count in which its traces are made.
//! - [`label`]: what the simulator did → behaviour and landmarks B, E, D. Spinning samples
//!   and a final contact loss → rotation; a contact-loss event → contact-lost; ≥ 3 dynamic
//!   slips in the second half of the push, each dropping the force by ≥ 5 % → stick-slip;
//!   rolling in ≥ 30 % of the samples → rolling; a shearing event → sliding; else no-motion.
//!   A contact loss counts only when the tip never touches the particle again (the simulator
//!   can lose and regain contact at first touch). B is the last touch before the particle
//!   first moves (the first touch when it never moves), E the first shearing or roll-start
//!   event before the loss, D the final loss; each index is the first sample at or after the
//!   event time.
//! - [`push_trace`]: a [`SimResult`] as the plain-data [`PushTrace`] of `nanopush-io` (the one
//!   place the simulator's samples meet the file schema).
//! - [`DatasetSpec`]: the set's identity (format version, seed, n, rotation), kept beside the
//!   traces as `dataset.json`; [`DatasetSpec::resume`] decides whether a folder holding one set
//!   may be extended by another request.
//!
//! - [`signatures`]: a second generator, independent of the simulator, that draws traces from
//!   the seed's descriptions of each behaviour (its own code path; [`Generator::Signatures`]).
//! - [`folder`]: a set's folder (`dataset.json`, the records and traces), read through
//!   `nanopush-io` and scored by the analysis ([`folder::evaluate`]).
//!
//! The force noise of a trace is the simulator's own (`stage.force_noise`, 0.1–0.5 nN).
//! Rotation is aimed at through the spatial model (`simulation.model = "spatial"` with a
//! lateral offset of 0.25–0.45 R and 800 nm of travel). No terminal or clock; files only
//! through `nanopush-io`, in [`folder`].

pub mod folder;
pub mod signatures;

use nanopush_analysis::{Behaviour, TruthEvents};
use nanopush_io::PushTrace;
use nanopush_scenario::{ScenarioBuilder, ScenarioError};
use nanopush_sim::{EventKind, Mode, SimError, SimResult};
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The JSON record beside each trace (`trace_NNNNN.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The trace file, relative to the set's folder (`trace_NNNNN.csv`).
    pub trace: String,
    /// Ground-truth behaviour label ([`Behaviour::as_str`]).
    pub label: String,
    /// The behaviour the variation aimed at.
    pub aimed: String,
    /// Ground-truth landmark indices (0-based samples).
    pub events: TruthEvents,
    /// Force noise σ_F, N.
    pub force_noise_n: f64,
    /// Particle radius R, m.
    pub particle_radius_m: f64,
    /// The scenario overrides (`--set` form) over the defaults.
    pub sets: Vec<String>,
}

/// The classes generated, in turn: sliding, rolling, stick-slip, no-motion, contact-lost, and
/// rotation when `rotation` is set.
pub fn classes(rotation: bool) -> Vec<Behaviour> {
    let mut c = vec![
        Behaviour::Sliding,
        Behaviour::Rolling,
        Behaviour::StickSlip,
        Behaviour::NoMotion,
        Behaviour::ContactLost,
    ];
    if rotation {
        c.push(Behaviour::Rotation);
    }
    c
}

/// The class trace `index` aims at: `classes(rotation)[index mod len]`.
pub fn class_of(index: usize, rotation: bool) -> Behaviour {
    let c = classes(rotation);
    c[index % c.len()]
}

/// The scenario variation of one trace aimed at `class`, drawn from a Pcg64 seeded with
/// `trace_seed`: the `--set` overrides over the defaults, the force noise σ_F (N, uniform in
/// 0.1–0.5 nN) and the particle radius R (m, uniform in 200–300 nm). The simulator's own
/// noise seed is `trace_seed >> 1`.
pub fn variation(class: Behaviour, trace_seed: u64) -> (Vec<String>, f64, f64) {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(trace_seed);
    let noise = rng.random_range(0.1e-9..0.5e-9);
    let radius = rng.random_range(200e-9..300e-9);
    let mut sets = vec![
        format!("stage.force_noise={noise:e}"),
        format!("particle.radius={radius:e}"),
        format!(
            "environment.relative_humidity={}",
            rng.random_range(0.3..0.6)
        ),
        format!("simulation.seed={}", trace_seed >> 1),
        "simulation.distance=400e-9".to_owned(),
    ];
    // the stage resolution: continuous, or the seed's 10 nm steps (or half of that)
    let resolution: f64 = [0.0, 5e-9, 10e-9][rng.random_range(0..3usize)];
    match class {
        Behaviour::Sliding => {
            let s: f64 = rng.random_range(0.35..0.5);
            sets.push(format!("friction.particle_substrate_static={s}"));
            sets.push(format!(
                "friction.particle_substrate_kinetic={}",
                s - rng.random_range(0.05..0.1)
            ));
            sets.push(format!(
                "push.contact_angle_deg={}",
                rng.random_range(20.0..35.0)
            ));
            sets.push(format!("stage.resolution={resolution:e}"));
        }
        Behaviour::Rolling => {
            // the re-stick dips of rolling appear once per stage step: a stepping stage
            sets.push("push.rolling=on".to_owned());
            // (with 5 nm steps or finer the particle rolls through them and no dip shows)
            sets.push("stage.resolution=10e-9".to_owned());
            sets.push(format!(
                "friction.particle_substrate_static={}",
                rng.random_range(0.6..0.9)
            ));
            sets.push(format!(
                "friction.rolling_arm={:e}",
                rng.random_range(0.5e-9..2e-9)
            ));
        }
        Behaviour::StickSlip => {
            sets.push("friction.transition=step".to_owned());
            sets.push(format!(
                "friction.particle_substrate_static={}",
                rng.random_range(0.45..0.6)
            ));
            // an intrinsic slip period of a few nm: a stepping stage would mask it
            sets.push("stage.resolution=0".to_owned());
            sets.push("stage.hysteresis_ratio=0".to_owned());
        }
        Behaviour::NoMotion => {
            sets.push(format!(
                "friction.particle_substrate_static={}",
                rng.random_range(3.0..5.0)
            ));
            sets.push(format!(
                "simulation.distance={:e}",
                rng.random_range(150e-9..300e-9)
            ));
            sets.push(format!("stage.resolution={resolution:e}"));
        }
        Behaviour::ContactLost => {
            sets.push(format!(
                "push.contact_angle_deg={}",
                rng.random_range(55.0..65.0)
            ));
            sets.push(format!("stage.resolution={resolution:e}"));
            sets.push("simulation.distance=600e-9".to_owned());
        }
        Behaviour::Rotation => {
            sets.push("simulation.model=\"spatial\"".to_owned());
            sets.push(format!(
                "simulation.lateral_offset={:e}",
                rng.random_range(0.25..0.45) * radius
            ));
            sets.push("simulation.distance=800e-9".to_owned());
            sets.push(format!("stage.resolution={resolution:e}"));
        }
    }
    (sets, noise, radius)
}

/// The first sample at or after time `t`.
fn index_at(r: &SimResult, t: f64) -> Option<usize> {
    let k = r.samples.partition_point(|s| s.t < t);
    (k < r.samples.len()).then_some(k)
}

/// Ground-truth label and landmarks of a simulated push: what the simulator did (the rules of
/// the crate documentation), with B, E and D as the first sample at or after each event.
pub fn label(r: &SimResult) -> (Behaviour, TruthEvents) {
    let at = |e: &nanopush_sim::Event| index_at(r, e.t);
    let first = |kind: EventKind| r.events.iter().find(|e| e.kind == kind);
    let moved = r
        .events
        .iter()
        .find(|e| matches!(e.kind, EventKind::Shearing | EventKind::RollStart));
    // the contact that the push goes on from: the last touch before the particle moves
    let contact = r
        .events
        .iter()
        .rev()
        .find(|e| e.kind == EventKind::Contact && moved.is_none_or(|m| e.t <= m.t))
        .or_else(|| first(EventKind::Contact));
    // a loss counts when the tip never touches again (a transient loss and re-touch does not)
    let final_loss = r
        .events
        .iter()
        .rev()
        .find(|e| matches!(e.kind, EventKind::ContactLoss | EventKind::Contact));
    let loss = final_loss.filter(|e| e.kind == EventKind::ContactLoss);
    let events = TruthEvents {
        contact: contact.and_then(at),
        shearing: moved
            .filter(|m| loss.is_none_or(|l| m.t < l.t))
            .and_then(at),
        contact_loss: loss.and_then(at),
    };
    let fraction = |m: Mode| {
        r.summary
            .mode_fractions
            .iter()
            .find(|(x, _)| *x == m)
            .map_or(0.0, |(_, f)| *f)
    };
    // sustained stick–slip: ≥ 3 dynamic slips in the second half of the push after the first
    // move, each dropping the measured force by ≥ 5 % before the re-stick (a few slips at the
    // start that settle into sliding, or micro-slips, are sliding)
    let end = r.samples.last().map_or(0.0, |s| s.t);
    let half = moved.map_or(end, |m| 0.5 * (m.t + end));
    let slips = r
        .events
        .iter()
        .enumerate()
        .filter(|(i, e)| {
            e.kind == EventKind::SlipStart
                && e.t >= half
                && r.events[i + 1..]
                    .iter()
                    .find(|x| x.kind == EventKind::Restick)
                    .is_some_and(|x| x.force_measured < 0.95 * e.force_measured)
        })
        .count();
    // rotation: a spin that ends in contact loss (a particle still spinning in contact at the
    // end of the push shows a sliding force and is labelled by it)
    let label = if fraction(Mode::Spinning) > 0.0 && events.contact_loss.is_some() {
        Behaviour::Rotation
    } else if events.contact_loss.is_some() {
        Behaviour::ContactLost
    } else if slips >= 3 {
        Behaviour::StickSlip
    } else if fraction(Mode::Rolling) >= 0.3 {
        Behaviour::Rolling
    } else if events.shearing.is_some() {
        Behaviour::Sliding
    } else {
        Behaviour::NoMotion
    };
    (label, events)
}

/// File stem of trace `index`: `trace_NNNNN` (its files are `<stem>.csv` and `<stem>.json`).
pub fn stem(index: usize) -> String {
    format!("trace_{index:05}")
}

/// A simulated push as the plain-data trace of the file schema ([`nanopush_io::trace`]): one
/// row per sample, the mode as its code ([`Mode::code`], the index in [`Mode::ALL`], whose
/// labels are [`nanopush_io::trace::MODE_LABELS`]).
pub fn push_trace(r: &SimResult) -> PushTrace {
    let col = |f: &dyn Fn(&nanopush_sim::Sample) -> f64| r.samples.iter().map(f).collect();
    PushTrace {
        t_s: col(&|s| s.t),
        stage_x_m: col(&|s| s.stage[0]),
        stage_y_m: col(&|s| s.stage[1]),
        stage_z_m: col(&|s| s.stage[2]),
        tip_x_m: col(&|s| s.tip[0]),
        tip_y_m: col(&|s| s.tip[1]),
        tip_z_m: col(&|s| s.tip[2]),
        particle_x_m: col(&|s| s.particle[0]),
        particle_y_m: col(&|s| s.particle[1]),
        particle_spin_rad_s: col(&|s| s.particle_spin),
        particle_yaw_rad: col(&|s| s.particle_yaw),
        force_measured_n: col(&|s| s.force_measured),
        normal_force_tp_n: col(&|s| s.normal_force_tp),
        friction_ps_n: col(&|s| s.friction_ps),
        mode: r.samples.iter().map(|s| s.mode.code()).collect(),
    }
}

/// Why a trace could not be generated.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// The variation's overrides were refused by the scenario layer.
    #[error("trace {index}: {source}")]
    Scenario {
        /// The trace.
        index: usize,
        /// The scenario error (names the key and value).
        source: ScenarioError,
    },
    /// The simulator could not run the variation.
    #[error("trace {index}: {source}")]
    Simulation {
        /// The trace.
        index: usize,
        /// The simulator's error.
        source: SimError,
    },
}

/// The stage and friction models the set's variations are drawn over (before each variation's
/// own overrides): the quantised stage with backlash and instant healing, on which the
/// classifier's rules were tuned and scored. On the default noise-floor stage the sliding
/// force wanders by ~3.6 nN rms with the stage's position jitter, and smooth sliding is then
/// classified right in only 78 % of the set's sliding traces (MODEL.md §11.2): that stage is
/// not yet part of this benchmark.
pub const BASE_OVERRIDES: [&str; 3] = [
    "stage.resolution_model=quantised",
    "stage.hysteresis_model=play",
    "friction.healing=instant",
];

/// Trace `index` of a set: the variation aimed at [`class_of`]`(index, rotation)` drawn with
/// `trace_seed`, simulated and labelled. Returns the record (its `trace` is
/// `<`[`stem`]`(index)>.csv`) and the trace to write there. The same arguments give the same
/// bits.
pub fn generate(
    trace_seed: u64,
    index: usize,
    rotation: bool,
) -> Result<(Record, PushTrace), DatasetError> {
    let class = class_of(index, rotation);
    let (own, noise, radius) = variation(class, trace_seed);
    let sets: Vec<String> = BASE_OVERRIDES
        .iter()
        .map(|s| s.to_string())
        .chain(own)
        .collect();
    let mut b = ScenarioBuilder::new();
    for s in &sets {
        b = b
            .set(s)
            .map_err(|source| DatasetError::Scenario { index, source })?;
    }
    let setup = b
        .build()
        .map_err(|source| DatasetError::Scenario { index, source })?;
    let result = nanopush_sim::simulate(&setup)
        .map_err(|source| DatasetError::Simulation { index, source })?;
    let (label, events) = label(&result);
    let record = Record {
        trace: format!("{}.csv", stem(index)),
        label: label.as_str().to_owned(),
        aimed: class.as_str().to_owned(),
        events,
        force_noise_n: noise,
        particle_radius_m: radius,
        sets,
    };
    Ok((record, push_trace(&result)))
}

/// The version of the set layout this crate writes and reads (`dataset.json`, the per-trace
/// record and trace files).
pub const FORMAT_VERSION: u32 = 1;

/// What a set is: traces `0..n` generated from `seed`, with or without the rotation class.
/// Kept beside the traces as `dataset.json`; the traces of the set are exactly [`Self::stems`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetSpec {
    /// [`FORMAT_VERSION`] of the writer.
    pub format_version: u32,
    /// The set's seed (each trace's seed is split from it).
    pub seed: u64,
    /// Number of traces.
    pub n: usize,
    /// Whether the rotation class is generated.
    pub rotation: bool,
    /// Which generator made the traces (the simulator when the key is absent).
    #[serde(default, skip_serializing_if = "Generator::is_simulator")]
    pub generator: Generator,
}

/// The generator of a set's traces.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Generator {
    /// [`generate`]: scenario variations run through the simulator.
    #[default]
    Simulator,
    /// [`signatures::generate`]: the seed's trace shapes, with the force noise σ_F uniform
    /// between the two bounds, pN (integers, so that a spec compares exactly).
    Signatures {
        /// Lower bound of σ_F, pN.
        noise_min_pn: u32,
        /// Upper bound of σ_F, pN.
        noise_max_pn: u32,
    },
}

impl Generator {
    /// Whether this is the simulator (the key is then left out of `dataset.json`).
    pub fn is_simulator(&self) -> bool {
        *self == Generator::Simulator
    }
}

/// How a request relates to the set a folder already holds ([`DatasetSpec::resume`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resume {
    /// The same set: finish any missing traces.
    Same,
    /// The same set with more traces: keep `0..from`, add `from..n`.
    Extend {
        /// Traces the folder's set has.
        from: usize,
    },
}

/// A request that does not continue the set a folder holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SpecMismatch {
    /// The folder was written with another format version.
    FormatVersion {
        /// The folder's.
        found: u32,
        /// This crate's.
        expected: u32,
    },
    /// Another seed.
    Seed {
        /// The folder's.
        found: u64,
        /// Asked for.
        asked: u64,
    },
    /// Rotation on in one, off in the other.
    Rotation {
        /// The folder's.
        found: bool,
        /// Asked for.
        asked: bool,
    },
    /// Another generator.
    Generator {
        /// The folder's.
        found: Generator,
        /// Asked for.
        asked: Generator,
    },
    /// Fewer traces than the folder's set has.
    Smaller {
        /// The folder's.
        found: usize,
        /// Asked for.
        asked: usize,
    },
}

impl fmt::Display for SpecMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let on = |b: bool| if b { "on" } else { "off" };
        match *self {
            SpecMismatch::FormatVersion { found, expected } => write!(
                f,
                "format_version: the folder's set has {found}, this version writes {expected}"
            ),
            SpecMismatch::Seed { found, asked } => write!(
                f,
                "seed: the folder's set has seed {found}, this run asks for {asked}"
            ),
            SpecMismatch::Rotation { found, asked } => write!(
                f,
                "rotation: the folder's set has rotation {}, this run asks for {}",
                on(found),
                on(asked)
            ),
            SpecMismatch::Generator { found, asked } => write!(
                f,
                "generator: the folder's set was made by {found:?}, this run asks for {asked:?}"
            ),
            SpecMismatch::Smaller { found, asked } => write!(
                f,
                "n: the folder's set has {found} traces, this run asks for {asked}; \
                 traces {asked}..{} would stay in the folder outside the set (n can only grow)",
                found - 1
            ),
        }
    }
}

impl std::error::Error for SpecMismatch {}

impl DatasetSpec {
    /// The spec of a set of `n` traces from `seed`, in this crate's format.
    pub fn new(seed: u64, n: usize, rotation: bool) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            seed,
            n,
            rotation,
            generator: Generator::Simulator,
        }
    }

    /// Whether this request may continue `existing` (the folder's set): the same format
    /// version, seed and rotation, and at least as many traces. The error names the first
    /// difference (format version, seed, rotation, then n).
    pub fn resume(&self, existing: &DatasetSpec) -> Result<Resume, SpecMismatch> {
        if existing.format_version != self.format_version {
            return Err(SpecMismatch::FormatVersion {
                found: existing.format_version,
                expected: self.format_version,
            });
        }
        if existing.seed != self.seed {
            return Err(SpecMismatch::Seed {
                found: existing.seed,
                asked: self.seed,
            });
        }
        if existing.rotation != self.rotation {
            return Err(SpecMismatch::Rotation {
                found: existing.rotation,
                asked: self.rotation,
            });
        }
        if existing.generator != self.generator {
            return Err(SpecMismatch::Generator {
                found: existing.generator,
                asked: self.generator,
            });
        }
        match self.n.cmp(&existing.n) {
            std::cmp::Ordering::Less => Err(SpecMismatch::Smaller {
                found: existing.n,
                asked: self.n,
            }),
            std::cmp::Ordering::Equal => Ok(Resume::Same),
            std::cmp::Ordering::Greater => Ok(Resume::Extend { from: existing.n }),
        }
    }

    /// The file stems of the set's traces, `trace_00000` to `trace_<n−1>`.
    pub fn stems(&self) -> impl Iterator<Item = String> {
        (0..self.n).map(stem)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode_codes_are_the_schema_labels() {
        let ours: Vec<&str> = Mode::ALL.iter().map(|m| m.as_str()).collect();
        assert_eq!(ours, nanopush_io::trace::MODE_LABELS);
        for (k, m) in Mode::ALL.iter().enumerate() {
            assert_eq!(usize::from(m.code()), k);
        }
    }

    #[test]
    fn classes_cycle_with_and_without_rotation() {
        assert_eq!(class_of(0, true), Behaviour::Sliding);
        assert_eq!(class_of(5, true), Behaviour::Rotation);
        assert_eq!(class_of(6, true), Behaviour::Sliding);
        assert_eq!(class_of(5, false), Behaviour::Sliding);
        assert_eq!(class_of(9, false), Behaviour::ContactLost);
        assert_eq!(stem(7), "trace_00007");
    }

    #[test]
    fn resume_names_the_first_difference() {
        let set = DatasetSpec::new(1, 4, true);
        assert_eq!(set.resume(&set), Ok(Resume::Same));
        assert_eq!(
            DatasetSpec::new(1, 10, true).resume(&set),
            Ok(Resume::Extend { from: 4 })
        );
        let e = DatasetSpec::new(7, 4, true).resume(&set).unwrap_err();
        assert_eq!(e, SpecMismatch::Seed { found: 1, asked: 7 });
        assert!(e.to_string().contains("seed 1, this run asks for 7"), "{e}");
        let e = DatasetSpec::new(1, 4, false).resume(&set).unwrap_err();
        assert!(
            e.to_string().contains("rotation on, this run asks for off"),
            "{e}"
        );
        let e = DatasetSpec::new(1, 2, true).resume(&set).unwrap_err();
        assert!(e.to_string().contains("traces 2..3 would stay"), "{e}");
        let old = DatasetSpec {
            format_version: 0,
            ..set
        };
        assert!(matches!(
            set.resume(&old),
            Err(SpecMismatch::FormatVersion {
                found: 0,
                expected: FORMAT_VERSION
            })
        ));
        assert_eq!(
            set.stems().collect::<Vec<_>>(),
            ["trace_00000", "trace_00001", "trace_00002", "trace_00003"]
        );
        let json = serde_json::to_string(&set).unwrap();
        assert_eq!(
            json,
            r#"{"format_version":1,"seed":1,"n":4,"rotation":true}"#
        );
        assert!(
            serde_json::from_str::<DatasetSpec>(r#"{"format_version":1,"seed":1,"n":4}"#).is_err()
        );
    }

    /// A no-motion variation (μ_s′ ≥ 3): the label is no-motion with a contact and no E or D,
    /// the trace holds the simulator's samples, and the same seed gives the same bits.
    #[test]
    fn generate_labels_a_stuck_particle_and_is_deterministic() {
        let (record, trace) = generate(42, 3, true).unwrap();
        assert_eq!(record.aimed, "no-motion");
        assert_eq!(record.label, "no-motion");
        assert_eq!(record.trace, "trace_00003.csv");
        assert!(record.events.contact.is_some());
        assert_eq!(record.events.shearing, None);
        assert_eq!(record.events.contact_loss, None);
        assert!((0.1e-9..0.5e-9).contains(&record.force_noise_n));
        assert!((200e-9..300e-9).contains(&record.particle_radius_m));
        assert!(trace.len() > 100);
        assert!(trace.mode.iter().all(|&m| m <= 1), "free or stick only");
        let (again, trace2) = generate(42, 3, true).unwrap();
        assert_eq!((again, trace2), (record, trace));
    }
}
