//! One operator's session on one instrument: the latest image and its detections, the pushes
//! so far, and the push that is running, with its live samples broadcast to every open page.

use crate::live::{Live, PushWatch, Tap};
use anyhow::Context;
use nanopush_controller::TaskObserver;
use nanopush_controller::task::ParticleSelector;
use nanopush_image::{DetectOptions, Particle, detect};
use nanopush_instrument::{Instrument, SafetyLimits, Scan, ScanRequest};
use nanopush_physics::params::{Setup, Strategy};
use nanopush_simafm::harness::{SimSession, SimTask, TaskSpec, run_task_observed_on, task_limits};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A detected particle as the page shows it (stage coordinates).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ParticleView {
    /// Centre x, m.
    pub x_m: f64,
    /// Centre y, m.
    pub y_m: f64,
    /// Estimated radius R_est = h/2, m.
    pub radius_m: f64,
    /// The grain touches the image border (its centre is less certain).
    pub touches_border: bool,
}

impl From<&Particle> for ParticleView {
    fn from(p: &Particle) -> Self {
        Self {
            x_m: p.x,
            y_m: p.y,
            radius_m: p.radius,
            touches_border: p.touches_border,
        }
    }
}

/// A height image as the page draws it: row-major heights, row 0 at `yoff_m`.
#[derive(Debug, Clone, Serialize)]
pub struct ImageView {
    /// Columns.
    pub xres: usize,
    /// Rows.
    pub yres: usize,
    /// Left edge of the image, stage x, m.
    pub xoff_m: f64,
    /// Bottom edge of the image, stage y, m.
    pub yoff_m: f64,
    /// Width, m.
    pub xreal_m: f64,
    /// Height, m.
    pub yreal_m: f64,
    /// Heights, m, `xres·yres` values, row-major.
    pub heights_m: Vec<f64>,
}

impl From<&Scan> for ImageView {
    fn from(s: &Scan) -> Self {
        let m = &s.map;
        Self {
            xres: m.xres,
            yres: m.yres,
            xoff_m: m.xoff,
            yoff_m: m.yoff,
            xreal_m: m.xreal,
            yreal_m: m.yreal,
            heights_m: m.data.clone(),
        }
    }
}

/// One finished push of the session, as the history lists it.
#[derive(Debug, Clone, Serialize)]
pub struct PushSummary {
    /// 1, 2, ... in the session.
    pub number: usize,
    /// `height` or `force`.
    pub strategy: String,
    /// How the task ended (`success`, `missed_target`, ..., or `stopped`, `fault`).
    pub outcome: String,
    /// Particle chosen, stage (x, y), m.
    pub particle_m: [f64; 2],
    /// Target, stage (x, y), m.
    pub target_m: [f64; 2],
    /// |P_final − T| in the final image, m (None when it was not found).
    pub final_error_m: Option<f64>,
    /// Re-pushes after the first.
    pub retries: u32,
    /// Controller II's largest peak-to-peak tracking error, N.
    pub force_tracking_pp_n: Option<f64>,
    /// Largest tared normal force, N.
    pub max_normal_force_n: f64,
    /// The files of the push, relative to `/runs/{number}/`.
    pub files: Vec<String>,
    /// Why the push did not run to a report (a stop or a fault).
    pub message: Option<String>,
}

/// A scan the page asks for; what is left out takes the task's image setting.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScanSettings {
    /// Centre of the frame, stage (x, y), m (default: the sample field's centre).
    pub centre_m: Option<[f64; 2]>,
    /// Frame side, m: 100 nm to 100 µm.
    pub size_m: Option<f64>,
    /// Pixels per line (the frame is N×N): 8 to 512.
    pub pixels: Option<usize>,
    /// Dwell per pixel and direction, s: 10 µs to 1 s.
    pub pixel_time_s: Option<f64>,
}

impl ScanSettings {
    /// Each given field within its allowed range.
    pub fn check(&self) -> anyhow::Result<()> {
        let within = |name: &str, v: f64, lo: f64, hi: f64, allowed: &str| {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                anyhow::bail!("{name} = {v}: allowed {allowed}");
            }
            Ok(())
        };
        if let Some(c) = self.centre_m {
            within("centre_m[0]", c[0], -1e-3, 1e-3, "-1e-3 to 1e-3 m")?;
            within("centre_m[1]", c[1], -1e-3, 1e-3, "-1e-3 to 1e-3 m")?;
        }
        if let Some(v) = self.size_m {
            within("size_m", v, 100e-9, 100e-6, "1e-7 to 1e-4 m")?;
        }
        if let Some(n) = self.pixels {
            within("pixels", n as f64, 8.0, 512.0, "8 to 512 pixels per line")?;
        }
        if let Some(v) = self.pixel_time_s {
            within("pixel_time_s", v, 10e-6, 1.0, "1e-5 to 1 s")?;
        }
        Ok(())
    }
}

/// What the page asks to push.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushRequest {
    /// The particle's stage position (x, y), m: the detection nearest it is pushed.
    pub particle_m: [f64; 2],
    /// Target, stage (x, y), m.
    pub target_m: [f64; 2],
    /// `height` (controller I) or `force` (controller II).
    pub strategy: String,
    /// Strategy parameters for this push, by scenario key (one of [`PUSH_PARAMETERS`], in
    /// the key's unit), over the session's scenario; checked as the scenario file is.
    #[serde(default)]
    pub settings: BTreeMap<String, serde_json::Value>,
}

/// A strategy parameter the page offers for a push: a scenario key of the controller's side
/// (the instrument and its sample stay the session's).
#[derive(Debug, Clone, Copy)]
pub struct PushParameter {
    /// Scenario key.
    pub key: &'static str,
    /// What the page calls it.
    pub label: &'static str,
    /// The strategy it applies to (`None`: both).
    pub strategy: Option<&'static str>,
    /// The values a choice key allows (empty: a number in the key's range).
    pub choices: &'static [&'static str],
}

/// The strategy parameters a push may set. `push.speed` also sets the controller's path step
/// `push.step` = V·T_c (`push.control_interval`), so the task and its preview push at the
/// same speed.
pub const PUSH_PARAMETERS: [PushParameter; 5] = [
    PushParameter {
        key: "push.speed",
        label: "push speed V",
        strategy: None,
        choices: &[],
    },
    PushParameter {
        key: "push.contact_angle_deg",
        label: "contact angle θ₀ (sets the pushing height)",
        strategy: None,
        choices: &[],
    },
    PushParameter {
        key: "simulation.force_reference_rule",
        label: "F_ref rule",
        strategy: Some("force"),
        choices: &["from_trial", "explicit"],
    },
    PushParameter {
        key: "simulation.force_reference",
        label: "F_ref (rule explicit, or when the trial push does not slide)",
        strategy: Some("force"),
        choices: &[],
    },
    PushParameter {
        key: "simulation.force_gain",
        label: "z-law gain g_z",
        strategy: Some("force"),
        choices: &[],
    },
];

/// A strategy parameter as the page shows it: its current value in the session's scenario,
/// unit and allowed range.
#[derive(Debug, Clone, Serialize)]
pub struct ParameterView {
    /// Scenario key (what a push request's `settings` names).
    pub key: &'static str,
    /// What the page calls it.
    pub label: &'static str,
    /// The strategy it applies to (`height`, `force`, or null: both).
    pub strategy: Option<&'static str>,
    /// The session's value (a number in `unit`, or a choice).
    pub value: serde_json::Value,
    /// The unit (empty when dimensionless or a choice).
    pub unit: &'static str,
    /// Smallest allowed value (numbers).
    pub min: Option<f64>,
    /// Largest allowed value (numbers).
    pub max: Option<f64>,
    /// Allowed values (choices).
    pub choices: &'static [&'static str],
}

/// The strategy parameters with the values of `setup`.
pub fn parameter_views(setup: &Setup) -> Vec<ParameterView> {
    let tree = serde_json::to_value(setup).unwrap_or_default();
    PUSH_PARAMETERS
        .iter()
        .map(|p| {
            let value = p.key.split('.').fold(&tree, |v, part| &v[part]).clone();
            let range = nanopush_scenario::range_of(p.key);
            ParameterView {
                key: p.key,
                label: p.label,
                strategy: p.strategy,
                value,
                unit: range.map_or("", |r| r.unit),
                min: range.map(|r| r.lo),
                max: range.map(|r| r.hi),
                choices: p.choices,
            }
        })
        .collect()
}

/// `base` with a push's `settings` applied (each one of [`PUSH_PARAMETERS`]), validated as a
/// scenario is; `None` without settings. The error names the key, the value and what is
/// allowed.
pub fn controller_setup(
    base: &Setup,
    settings: &BTreeMap<String, serde_json::Value>,
) -> anyhow::Result<Option<Setup>> {
    if settings.is_empty() {
        return Ok(None);
    }
    let mut b = nanopush_scenario::ScenarioBuilder::new()
        .merge_toml(&nanopush_scenario::to_toml(base), "the session's scenario")?;
    for (key, value) in settings {
        if !PUSH_PARAMETERS.iter().any(|p| p.key == key) {
            let allowed: Vec<&str> = PUSH_PARAMETERS.iter().map(|p| p.key).collect();
            anyhow::bail!(
                "setting `{}`: not a push parameter; allowed {}",
                clip(key),
                allowed.join(", ")
            );
        }
        let text = match value {
            serde_json::Value::Number(n) => n.to_string(),
            serde_json::Value::String(t) => t.clone(),
            other => anyhow::bail!(
                "setting `{key}` = {}: allowed a number (in the key's unit) or a choice",
                clip(&other.to_string())
            ),
        };
        b = b.set(&format!("{key}={text}"))?;
        if key == "push.speed" {
            let speed = value.as_f64().unwrap_or(f64::NAN);
            let step = speed * base.push.control_interval;
            b = b.set(&format!("push.step={step:e}"))?;
        }
    }
    Ok(Some(b.build()?))
}

/// At most 60 characters of a client's text, for error messages.
fn clip(text: &str) -> String {
    let mut t: String = text.chars().take(60).collect();
    if t.len() < text.len() {
        t.push('…');
    }
    t
}

impl PushRequest {
    /// The task it asks for, or why it cannot be one.
    pub fn spec(&self) -> anyhow::Result<TaskSpec> {
        let strategy = match self.strategy.as_str() {
            "height" => Strategy::Height,
            "force" => Strategy::Force,
            other => anyhow::bail!("strategy `{other}`: allowed `height` or `force`"),
        };
        for (what, v) in [("particle_m", self.particle_m), ("target_m", self.target_m)] {
            if !v.iter().all(|x| x.is_finite()) {
                anyhow::bail!("{what} {v:?}: allowed two finite stage coordinates in m");
            }
        }
        Ok(TaskSpec {
            particle: ParticleSelector::Position(self.particle_m),
            target: self.target_m,
            strategy,
        })
    }
}

/// The state of the session the page reads.
#[derive(Debug, Clone, Serialize)]
pub struct StateView {
    /// The latest image (None before the first).
    pub image: Option<ImageView>,
    /// Its detections, numbered by position in this list.
    pub particles: Vec<ParticleView>,
    /// The measured stage position x, y, z, m.
    pub tip_m: [f64; 3],
    /// Tip radius r, m (for the plan's approach point).
    pub tip_radius_m: f64,
    /// Clearance ε_a of the approach point, m.
    pub clearance_m: f64,
    /// Success tolerance of the task, m.
    pub success_tolerance_m: f64,
    /// A push is running.
    pub busy: bool,
    /// The session's pushes, oldest first.
    pub history: Vec<PushSummary>,
    /// The strategy parameters a push may set, with the session's values.
    pub parameters: Vec<ParameterView>,
    /// The instrument the session drives.
    pub instrument: String,
}

/// The instrument a session drives.
pub enum Backend {
    /// The simulated AFM of the scenario, with its ground truth.
    Simulated(Box<SimSession>),
    /// Any other instrument behind the `Instrument` trait (the driver of a real controller),
    /// inside the scenario's safety limits.
    Driver {
        /// The instrument.
        inst: Box<dyn Instrument + Send>,
        /// The scenario's safety limits on its capabilities.
        limits: nanopush_instrument::Limits,
    },
}

impl Backend {
    /// The instrument inside its safety limits, for work outside a task.
    fn instrument(&mut self) -> SafetyLimits<&mut dyn Instrument> {
        match self {
            Backend::Simulated(sim) => {
                let limits = sim.limits();
                SafetyLimits::new(sim.afm_mut() as &mut dyn Instrument, limits)
            }
            Backend::Driver { inst, limits } => SafetyLimits::new(&mut **inst, *limits),
        }
    }

    /// Runs the task of `spec` with the controller settings of `setup`, every reading going
    /// through a [`Tap`] (`live`, `stop`, `pace`) and each push told to `observer`. A driver's
    /// task has no ground truth.
    fn run(
        &mut self,
        spec: &TaskSpec,
        setup: &Setup,
        tap: (&Live, &Arc<AtomicBool>, Option<f64>),
        observer: &mut dyn TaskObserver,
    ) -> anyhow::Result<SimTask> {
        let (live, stop, pace) = tap;
        match self {
            Backend::Simulated(sim) => Ok(sim.run_observed(
                spec,
                Some(setup),
                |afm| Box::new(Tap::new(afm, live.clone(), stop.clone(), pace)),
                observer,
            )?),
            Backend::Driver { inst, limits } => {
                let mut tap = Tap::new(&mut **inst, live.clone(), stop.clone(), pace);
                let report = run_task_observed_on(&mut tap, setup, spec, *limits, observer)?;
                Ok(SimTask::without_truth(report))
            }
        }
    }
}

/// The session: the instrument and what the page has seen of it.
pub struct Session {
    backend: Backend,
    /// What the page calls the instrument.
    name: String,
    /// The session's scenario.
    setup: Setup,
    image: Option<Scan>,
    particles: Vec<Particle>,
    history: Vec<PushSummary>,
    out: PathBuf,
    /// The latest measured stage position x, y, z, m.
    tip_m: [f64; 3],
}

impl Session {
    /// A session on the simulated AFM of `setup` (random draws from its `simulation.seed`),
    /// writing each push's files under `out/push-NNN/`; no image yet ([`Session::take_image`]).
    pub fn new(setup: &Setup, out: &Path) -> anyhow::Result<Self> {
        let sim = SimSession::new(setup, setup.simulation.seed, None)?;
        let tip_m = sim.start_m();
        Ok(Self::over(
            Backend::Simulated(Box::new(sim)),
            "the scenario's simulated AFM",
            setup,
            tip_m,
            out,
        ))
    }

    /// A session on `inst` (a driver of a real controller) with the controller settings and
    /// safety limits of `setup`; the first image is centred on the scenario's sample field
    /// (`sample.field_size`/2), as on the simulated AFM.
    pub fn with_instrument(
        mut inst: Box<dyn Instrument + Send>,
        name: &str,
        setup: &Setup,
        out: &Path,
    ) -> anyhow::Result<Self> {
        let limits = task_limits(setup, &inst.capabilities());
        // one control tick at rest tells where the stage is
        let tip_m = inst
            .advance(setup.push.control_interval)
            .context("reading the instrument's stage position")?
            .stage;
        Ok(Self::over(
            Backend::Driver { inst, limits },
            name,
            setup,
            tip_m,
            out,
        ))
    }

    fn over(backend: Backend, name: &str, setup: &Setup, tip_m: [f64; 3], out: &Path) -> Self {
        Self {
            tip_m,
            backend,
            name: name.to_string(),
            setup: setup.clone(),
            image: None,
            particles: Vec::new(),
            history: Vec::new(),
            out: out.to_path_buf(),
        }
    }

    /// Images the sample field's centre at the current (safe) height with the task's image
    /// settings (`controller.image_size`, `image_pixels`, `image_pixel_time`).
    pub fn take_image(&mut self) -> anyhow::Result<()> {
        self.scan(&ScanSettings::default())
    }

    /// Images with `settings` (each field, when given, replaces the task's image setting).
    pub fn scan(&mut self, settings: &ScanSettings) -> anyhow::Result<()> {
        let c = &self.setup.controller;
        let field = self.setup.sample.field_size;
        let request = ScanRequest::square(
            settings
                .centre_m
                .unwrap_or([field[0] / 2.0, field[1] / 2.0]),
            settings.size_m.unwrap_or(c.image_size),
            settings.pixels.unwrap_or(c.image_pixels as usize),
            settings.pixel_time_s.unwrap_or(c.image_pixel_time),
        );
        settings.check()?;
        let scan = self.backend.instrument().scan(&request)?;
        self.tip_m = [
            scan.request.centre[0],
            scan.request.centre[1],
            self.tip_m[2],
        ];
        self.set_image(scan);
        Ok(())
    }

    fn set_image(&mut self, scan: Scan) {
        self.particles = detect(&scan.map, &DetectOptions::default());
        self.image = Some(scan);
    }

    /// The state the page shows; `busy` from the caller (the push runs outside the lock).
    pub fn view(&mut self, busy: bool) -> StateView {
        let setup = &self.setup;
        let (tip_radius_m, clearance_m, success_tolerance_m) = (
            setup.tip.radius,
            setup.simulation.clearance,
            setup.controller.success_tolerance,
        );
        let tip_m = self.tip_m;
        StateView {
            image: self.image.as_ref().map(ImageView::from),
            particles: self.particles.iter().map(ParticleView::from).collect(),
            tip_m,
            tip_radius_m,
            clearance_m,
            success_tolerance_m,
            busy,
            history: self.history.clone(),
            parameters: parameter_views(setup),
            instrument: self.name.clone(),
        }
    }

    /// Runs the pushing task of `req` on the session's instrument (paced to at most `pace`
    /// instrument seconds per wall second when given), streaming every reading to `live` and stopping at the next control tick once `stop` is set (the stage then lifts
    /// by the safety limiter's retraction height). The final image becomes the session's
    /// image; the push's files go to `out/push-NNN/`.
    pub fn push(
        &mut self,
        req: &PushRequest,
        live: &Live,
        stop: &Arc<AtomicBool>,
        pace: Option<f64>,
    ) -> anyhow::Result<PushSummary> {
        let spec = req.spec()?;
        let controller = controller_setup(&self.setup, &req.settings)?;
        let number = self.history.len() + 1;
        stop.store(false, Ordering::SeqCst);
        let mut watch = PushWatch::new(live.clone());
        let setup = controller.as_ref().unwrap_or(&self.setup);
        let result = self
            .backend
            .run(&spec, setup, (live, stop, pace), &mut watch);
        let summary = match result {
            Ok(task) => self.record(number, req, &spec, &task)?,
            Err(e) => {
                let stopped = stop.load(Ordering::SeqCst);
                if stopped {
                    self.retract()?;
                }
                self.take_image()?;
                PushSummary {
                    number,
                    strategy: req.strategy.clone(),
                    outcome: if stopped { "stopped" } else { "fault" }.into(),
                    particle_m: req.particle_m,
                    target_m: req.target_m,
                    final_error_m: None,
                    retries: 0,
                    force_tracking_pp_n: None,
                    max_normal_force_n: 0.0,
                    files: Vec::new(),
                    message: Some(if stopped {
                        "stopped by the operator: the tip was lifted and the field re-imaged"
                            .to_string()
                    } else {
                        e.to_string()
                    }),
                }
            }
        };
        self.history.push(summary.clone());
        Ok(summary)
    }

    /// The simulator's prediction of `req` on the current image: the detection nearest the
    /// requested particle, pushed to the target.
    pub fn preview(&self, req: &PushRequest) -> anyhow::Result<nanopush_jobs::preview::Preview> {
        let spec = req.spec()?;
        let controller = controller_setup(&self.setup, &req.settings)?;
        let p = self
            .particles
            .iter()
            .min_by(|a, b| {
                let da = (a.x - req.particle_m[0]).hypot(a.y - req.particle_m[1]);
                let db = (b.x - req.particle_m[0]).hypot(b.y - req.particle_m[1]);
                da.total_cmp(&db)
            })
            .ok_or_else(|| anyhow::anyhow!("the image shows no particle to preview"))?;
        nanopush_jobs::preview::preview(
            controller.as_ref().unwrap_or(&self.setup),
            [p.x, p.y],
            p.radius,
            req.target_m,
            spec.strategy,
        )
    }

    /// Auto-parks where the tip is (MODEL.md §5.4: tare, approach to the contact threshold,
    /// retract to the park offset) with the task's park settings.
    pub fn park(&mut self) -> anyhow::Result<nanopush_controller::park::Park> {
        let p = self.setup.controller.clone();
        let interval = self.setup.push.control_interval;
        let mut inst = self.backend.instrument();
        let caps = inst.capabilities();
        let mut probe = nanopush_controller::probe::Probe::start(&mut inst, interval)?;
        let park = nanopush_controller::park::auto_park(
            &mut probe,
            &nanopush_controller::park::ParkSettings::from_params(&p, &caps),
        )?;
        let tip = probe.last.stage_m;
        drop(probe);
        self.tip_m = tip;
        Ok(park)
    }

    /// Lifts the tip 1 µm above where it is (after a stop inside a push).
    fn retract(&mut self) -> anyhow::Result<()> {
        let mut inst = self.backend.instrument();
        let p = inst.advance(1e-3)?.stage;
        inst.set_stage_target([p[0], p[1], p[2] + 1e-6])?;
        for _ in 0..2000 {
            let r = inst.advance(1e-3)?;
            self.tip_m = r.stage;
            if r.stage[2] > p[2] + 0.9e-6 {
                break;
            }
        }
        Ok(())
    }

    fn record(
        &mut self,
        number: usize,
        req: &PushRequest,
        spec: &TaskSpec,
        task: &SimTask,
    ) -> anyhow::Result<PushSummary> {
        let r = &task.report;
        let dir = self.run_dir(number);
        nanopush_jobs::claim_output(&dir, "push", true)?;
        nanopush_jobs::task::write_task(spec, task, &dir)
            .with_context(|| format!("writing push {number}"))?;
        if let Some(last) = r.trace.last() {
            self.tip_m = last.stage_m;
        }
        self.set_image(r.final_scan.clone());
        Ok(PushSummary {
            number,
            strategy: req.strategy.clone(),
            outcome: nanopush_simafm::monte_carlo::outcome_name(r.outcome).to_string(),
            particle_m: [r.initial_particle_m[0], r.initial_particle_m[1]],
            target_m: req.target_m,
            final_error_m: r.final_error_m.is_finite().then_some(r.final_error_m),
            retries: r.retries,
            force_tracking_pp_n: r.force_tracking_pp_n,
            max_normal_force_n: r.max_normal_force_n,
            files: RUN_FILES.iter().map(|f| f.to_string()).collect(),
            message: None,
        })
    }

    /// The session drives the scenario's simulated AFM (not a driver).
    pub fn is_simulated(&self) -> bool {
        matches!(self.backend, Backend::Simulated(_))
    }

    /// The folder of push `number`.
    pub fn run_dir(&self, number: usize) -> PathBuf {
        self.out.join(format!("push-{number:03}"))
    }
}

/// The files a push writes that the page offers for download.
pub const RUN_FILES: [&str; 8] = [
    "report.json",
    "report.md",
    "trace.csv",
    "force.svg",
    "before.gwy",
    "before.png",
    "after.gwy",
    "after.png",
];

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn settings(pairs: &[(&str, serde_json::Value)]) -> BTreeMap<String, serde_json::Value> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect()
    }

    #[test]
    fn a_push_speed_sets_the_controller_step_per_tick() {
        let base = nanopush_scenario::defaults();
        let s = controller_setup(&base, &settings(&[("push.speed", json!(2e-6))]))
            .unwrap()
            .unwrap();
        assert_eq!(s.push.speed, 2e-6);
        // Δs = V·T_c
        let step = 2e-6 * base.push.control_interval;
        assert!(
            (s.push.step - step).abs() <= 1e-12 * step,
            "{}",
            s.push.step
        );
        // everything else is the session's
        assert_eq!(s.particle, base.particle);
        assert_eq!(s.sample, base.sample);
        assert_eq!(controller_setup(&base, &BTreeMap::new()).unwrap(), None);
    }

    #[test]
    fn out_of_range_and_foreign_settings_are_named() {
        let base = nanopush_scenario::defaults();
        let e = controller_setup(&base, &settings(&[("push.speed", json!(5e-3))]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("push.speed") && e.contains("5e-3") && e.contains("1e-3"),
            "{e}"
        );
        let e = controller_setup(&base, &settings(&[("particle.radius", json!(1e-7))]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("particle.radius") && e.contains("push.speed"),
            "{e}"
        );
        let e = controller_setup(
            &base,
            &settings(&[("simulation.force_reference_rule", json!("guess"))]),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("force_reference_rule") && e.contains("guess"),
            "{e}"
        );
        let e = controller_setup(&base, &settings(&[("push.speed", json!([1]))]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("push.speed"), "{e}");
    }

    #[test]
    fn the_parameters_show_the_session_values_and_ranges() {
        let base = nanopush_scenario::defaults();
        let v = parameter_views(&base);
        let speed = v.iter().find(|p| p.key == "push.speed").unwrap();
        assert_eq!(speed.value, json!(base.push.speed));
        assert_eq!(speed.unit, "m/s");
        assert_eq!((speed.min, speed.max), (Some(1e-9), Some(1e-3)));
        let rule = v
            .iter()
            .find(|p| p.key == "simulation.force_reference_rule")
            .unwrap();
        assert_eq!(rule.value, json!("from_trial"));
        assert!(v.iter().all(|p| !p.value.is_null()), "{v:?}");
    }
}
