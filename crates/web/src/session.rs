//! One operator's session on one instrument: the latest image and its detections, the pushes
//! so far, and the push that is running, with its live samples broadcast to every open page.

use crate::live::{Live, Tap};
use anyhow::Context;
use nanopush_controller::task::ParticleSelector;
use nanopush_image::{DetectOptions, Particle, detect};
use nanopush_instrument::{Instrument, Scan, ScanRequest};
use nanopush_physics::params::{Setup, Strategy};
use nanopush_simafm::harness::{SimSession, SimTask, TaskSpec};
use serde::{Deserialize, Serialize};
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
pub struct PushRequest {
    /// The particle's stage position (x, y), m: the detection nearest it is pushed.
    pub particle_m: [f64; 2],
    /// Target, stage (x, y), m.
    pub target_m: [f64; 2],
    /// `height` (controller I) or `force` (controller II).
    pub strategy: String,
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
}

/// The session: the instrument and what the page has seen of it.
pub struct Session {
    sim: SimSession,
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
        let s = Self {
            tip_m,
            sim,
            image: None,
            particles: Vec::new(),
            history: Vec::new(),
            out: out.to_path_buf(),
        };
        Ok(s)
    }

    /// Images the sample field's centre at the current (safe) height with the task's image
    /// settings (`controller.image_size`, `image_pixels`, `image_pixel_time`).
    pub fn take_image(&mut self) -> anyhow::Result<()> {
        self.scan(&ScanSettings::default())
    }

    /// Images with `settings` (each field, when given, replaces the task's image setting).
    pub fn scan(&mut self, settings: &ScanSettings) -> anyhow::Result<()> {
        let c = &self.sim.setup().controller;
        let field = self.sim.afm().sample().field_size;
        let request = ScanRequest {
            centre: settings
                .centre_m
                .unwrap_or([field[0] / 2.0, field[1] / 2.0]),
            size: settings.size_m.unwrap_or(c.image_size),
            pixels: settings.pixels.unwrap_or(c.image_pixels as usize),
            pixel_time: settings.pixel_time_s.unwrap_or(c.image_pixel_time),
        };
        settings.check()?;
        let scan = self.sim.instrument().scan(&request)?;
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
        let setup = self.sim.setup();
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
        let number = self.history.len() + 1;
        stop.store(false, Ordering::SeqCst);
        let result = self.sim.run_through(&spec, |afm| {
            Box::new(Tap::new(afm, live.clone(), stop.clone(), pace))
        });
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
            self.sim.setup(),
            [p.x, p.y],
            p.radius,
            req.target_m,
            spec.strategy,
        )
    }

    /// Auto-parks where the tip is (MODEL.md §5.4: tare, approach to the contact threshold,
    /// retract to the park offset) with the task's park settings.
    pub fn park(&mut self) -> anyhow::Result<nanopush_controller::park::Park> {
        let p = self.sim.setup().controller.clone();
        let interval = self.sim.setup().push.control_interval;
        let mut inst = self.sim.instrument();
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
        let mut inst = self.sim.instrument();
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
