//! `nanopush analyze`: the landmarks, behaviour and friction estimates of a force trace
//! (MODEL.md §8.1, §11), or the scores of the analysis over a labelled dataset.
//!
//! Input: the simulator's `trace.csv` (the schema of `nanopush_io::trace`; `stage_y_m`,
//! `force_measured_n` and `t_s` are used) or, with `--columns POS,FORCE[,TIME]`, any delimited
//! text: each entry is a header name when the file has a header (each must exist) or a 0-based
//! column number (with or without a header); units by `--position-unit`, `--force-unit`,
//! `--time-unit` (both read by `nanopush_io::ForceTrace`). Errors name the line and column: missing columns, text in a number, time that
//! does not increase, an empty file. A trace the detectors cannot interpret (too few samples,
//! a constant or non-monotonic position axis, non-finite values) is refused with the reason
//! (`nanopush_analysis::check_trace`).

use crate::scenario_args::ScenarioArgs;
use anyhow::{Context, bail};
use clap::Args;
use nanopush_analysis::{
    Analysis, Behaviour, ClassifierParams, Confusion, DetectorParams, EventErrors, Landmark,
    Predictor, analyze, estimate_friction,
};
use nanopush_io::ForceTrace;
use nanopush_io::force_trace::{FORCE_UNITS, POSITION_UNITS, TIME_UNITS, unit_factor};
use nanopush_plot::{Figure, Marker, Panel, Series, Style};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `nanopush analyze`.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// The trace (CSV). Omit with `--evaluate`.
    #[arg(value_name = "TRACE.csv", required_unless_present = "evaluate")]
    pub trace: Option<PathBuf>,
    /// Print one JSON object (SI units).
    #[arg(long)]
    pub json: bool,
    /// Draw the force trace with the landmarks (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Read a generic delimited file: which columns hold the stage position, the force and
    /// optionally the time, `POS,FORCE[,TIME]`. Each entry is a header name when the file has a
    /// header (every name must be in it) or a 0-based column number (`0,1,2`; the only form
    /// for a file without a header). Without --columns the file must be the simulator's
    /// trace.csv.
    #[arg(long, value_delimiter = ',', value_name = "POS,FORCE[,TIME]")]
    pub columns: Option<Vec<String>>,
    /// Unit of the position column of a generic CSV: m, um or nm.
    #[arg(long, default_value = "m")]
    pub position_unit: String,
    /// Unit of the force column of a generic CSV: N, uN or nN.
    #[arg(long, default_value = "N")]
    pub force_unit: String,
    /// Unit of the time column of a generic CSV: s or ms.
    #[arg(long, default_value = "s")]
    pub time_unit: String,
    /// Contact threshold F_th, N (MODEL.md §12.1).
    #[arg(long, default_value_t = 3e-9)]
    pub contact_threshold: f64,
    /// Samples near zero force that make a contact loss, N_loss (MODEL.md §12.1).
    #[arg(long, default_value_t = 5)]
    pub loss_samples: u32,
    /// Score the analysis over a dataset folder written by `nanopush dataset`.
    #[arg(long, value_name = "DIR", conflicts_with = "trace")]
    pub evaluate: Option<PathBuf>,
    /// The set-up of the push (for the particle radius, the predictive display and the
    /// friction estimates); the embedded defaults when omitted.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// The analysis of a trace read from `path`, or the reason it cannot be analysed (with the
/// file line of the sample at fault).
fn analyze_trace(
    path: &Path,
    trace: &ForceTrace,
    params: ClassifierParams,
) -> anyhow::Result<Analysis> {
    analyze(&trace.position_m, &trace.force_n, params).map_err(|e| {
        let line = e
            .sample()
            .and_then(|k| trace.lines.get(k))
            .map_or(String::new(), |l| format!(" (line {l})"));
        anyhow::anyhow!("{}{line}: cannot analyse this trace: {e}", path.display())
    })
}

fn landmark_json(l: Option<Landmark>) -> Value {
    l.map_or(
        Value::Null,
        |l| json!({"index": l.index, "position_m": l.position_m, "force_n": l.force_n}),
    )
}

/// Runs `nanopush analyze`.
pub fn run(args: &AnalyzeArgs) -> anyhow::Result<ExitCode> {
    let setup = args.scenario.load()?;
    let detector = DetectorParams::new(args.contact_threshold, args.loss_samples)?;
    if let Some(dir) = &args.evaluate {
        return evaluate(dir, detector, args.json);
    }
    let Some(path) = &args.trace else {
        bail!("give a TRACE.csv or `--evaluate DIR`");
    };
    let scale = (
        unit_factor("position-unit", &args.position_unit, POSITION_UNITS)?,
        unit_factor("force-unit", &args.force_unit, FORCE_UNITS)?,
        unit_factor("time-unit", &args.time_unit, TIME_UNITS)?,
    );
    let trace = match &args.columns {
        Some(columns) => ForceTrace::read_columns(path, columns, scale)?,
        None => ForceTrace::read_sim(path)?,
    };
    let params = ClassifierParams {
        detector,
        particle_radius: setup.particle.radius,
    };
    let a = analyze_trace(path, &trace, params)?;
    let predictor = Predictor::new(&setup);
    let ctx = nanopush_physics::pushing::PushContext::new(&setup);
    let sliding = (a.behaviour == Behaviour::Sliding).then_some(a.features.mean_force_n);
    let friction = match (&predictor, a.events.shearing) {
        (Some(p), Some(e)) => estimate_friction(
            p,
            e.force_n - a.events.baseline_n,
            sliding,
            ctx.adhesion_substrate,
            ctx.mu_substrate_static,
        ),
        _ => None,
    };
    if args.json {
        let out = json!({
            "units": "SI: m, N, s",
            "behaviour": a.behaviour.as_str(),
            "confidence": a.confidence,
            "events": {
                "contact": landmark_json(a.events.contact),
                "shearing": landmark_json(a.events.shearing),
                "contact_loss": landmark_json(a.events.contact_loss),
            },
            "latency_bound_samples": {
                "contact": nanopush_analysis::events::HISTORY,
                "shearing": nanopush_analysis::events::CONFIRM_SAMPLES,
                "contact_loss": args.loss_samples - 1,
            },
            "sample_interval_s": trace.sample_interval_s,
            "baseline_n": a.events.baseline_n,
            "noise_sigma_n": a.events.noise_sigma_n,
            "features": a.features,
            "friction": friction,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print_text(&a, friction.as_ref());
    }
    if let Some(plot) = &args.plot {
        figure(&trace, &a, predictor.as_ref()).save(plot)?;
        if !args.json {
            println!("wrote {}", plot.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn print_text(a: &Analysis, friction: Option<&nanopush_analysis::FrictionEstimate>) {
    let show = |name: &str, l: Option<Landmark>| match l {
        Some(l) => println!(
            "  {name:<16} sample {:>6}  position {:>10.2} nm  F_meas {:>8.2} nN",
            l.index,
            l.position_m * 1e9,
            l.force_n * 1e9
        ),
        None => println!("  {name:<16} none"),
    };
    println!(
        "baseline {:.3} nN, noise sigma_F {:.3} nN",
        a.events.baseline_n * 1e9,
        a.events.noise_sigma_n * 1e9
    );
    show("contact B", a.events.contact);
    show("shearing E", a.events.shearing);
    show("contact loss D", a.events.contact_loss);
    println!(
        "behaviour: {} (confidence {:.2})",
        a.behaviour.as_str(),
        a.confidence
    );
    let x = &a.features;
    println!(
        "  after E: {} samples, mean {:.2} nN, line residual {:.3} nN, {} stick-slip cycles, {} dips (period {:.1} nm), {} second peaks",
        x.samples,
        x.mean_force_n * 1e9,
        x.residual_rms_n * 1e9,
        x.stick_slip_cycles,
        x.dips,
        x.dip_period_m * 1e9,
        x.second_peaks
    );
    if let Some(f) = friction {
        println!(
            "friction (model adhesion): mu_s' = {:.3}{}; adhesion (model mu_s'): F_ad,s = {:.1} nN{}",
            f.static_coefficient,
            f.kinetic_coefficient
                .map_or(String::new(), |m| format!(", mu_s = {m:.3}")),
            f.adhesion_n * 1e9,
            f.force_ratio
                .map_or(String::new(), |r| format!("; F_slide/F_E = {r:.3}"))
        );
    }
}

fn figure(trace: &ForceTrace, a: &Analysis, predictor: Option<&Predictor>) -> Figure {
    let y0 = trace.position_m.first().copied().unwrap_or(0.0);
    let nm = |y: f64| (y - y0) * 1e9;
    let mut force = Panel::new("stage travel (nm)", "force (nN)");
    force.series.push(Series::line(
        "measured force F_meas",
        trace
            .position_m
            .iter()
            .zip(&trace.force_n)
            .map(|(&y, &f)| (nm(y), f * 1e9))
            .collect(),
    ));
    let e = &a.events;
    force.markers = [("B", e.contact), ("E", e.shearing), ("D", e.contact_loss)]
        .into_iter()
        .filter_map(|(n, l)| {
            l.map(|l| Marker {
                x: nm(l.position_m),
                label: format!(" {n}"),
            })
        })
        .collect();
    let mut panels = vec![force];
    if let (Some(p), Some(b)) = (predictor, e.contact) {
        let end = e.contact_loss.map_or(trace.position_m.len(), |d| d.index);
        let mut pos = Panel::new("stage travel (nm)", "particle position (nm)");
        pos.series.push(Series::line(
            "predicted particle centre",
            (b.index..end)
                .filter_map(|k| {
                    p.estimate(
                        trace.position_m[k],
                        trace.force_n[k] - e.baseline_n,
                        e.noise_sigma_n,
                    )
                    .map(|s| (nm(trace.position_m[k]), nm(s.position_m)))
                })
                .collect(),
        ));
        if let Some(truth) = &trace.particle_m {
            let mut t = Series::line(
                "particle centre (simulator)",
                trace
                    .position_m
                    .iter()
                    .zip(truth)
                    .map(|(&y, &p)| (nm(y), nm(p)))
                    .collect(),
            );
            t.style = Style::Dashed;
            pos.series.push(t);
        }
        pos.markers = panels[0].markers.clone();
        panels.push(pos);
    }
    Figure {
        title: format!(
            "Force-trace analysis: {} (confidence {:.2})",
            a.behaviour.as_str(),
            a.confidence
        ),
        panels,
        width: 1000,
        panel_height: 420,
    }
}

/// Scores the analysis over a dataset: exactly the traces its `dataset.json` lists; prints the
/// confusion matrix and landmark errors.
fn evaluate(dir: &Path, detector: DetectorParams, as_json: bool) -> anyhow::Result<ExitCode> {
    let Some(spec) = super::dataset::read_spec(dir)? else {
        bail!(
            "{}: no {} (write a set with `nanopush dataset --out {}`)",
            dir.display(),
            super::dataset::SPEC_FILE,
            dir.display()
        );
    };
    if spec.n == 0 {
        bail!("{}: the set has no traces (n = 0)", dir.display());
    }
    let mut confusion = Confusion::default();
    let mut errors = EventErrors::new(2);
    for stem in spec.stems() {
        let path = dir.join(format!("{stem}.json"));
        if !path.exists() {
            bail!(
                "{}: missing; the set lists traces 0..{} (finish it with `nanopush dataset --out {} --n {} --seed {}{}`)",
                path.display(),
                spec.n,
                dir.display(),
                spec.n,
                spec.seed,
                if spec.rotation { "" } else { " --no-rotation" }
            );
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let record: nanopush_dataset::Record = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a dataset record", path.display()))?;
        if record.trace != format!("{stem}.csv") {
            bail!(
                "{}: `trace` = `{}`; allowed: `{stem}.csv`",
                path.display(),
                record.trace
            );
        }
        let truth = Behaviour::from_label(&record.label)
            .with_context(|| format!("{}: unknown label `{}`", path.display(), record.label))?;
        let trace_path = dir.join(&record.trace);
        let trace = ForceTrace::read_sim(&trace_path)?;
        let params = ClassifierParams {
            detector,
            particle_radius: record.particle_radius_m,
        };
        let a = analyze_trace(&trace_path, &trace, params)?;
        confusion.add(truth, a.behaviour);
        errors.add(&record.events, &a.events);
    }
    let accuracy: Vec<(String, Option<f64>, u32)> = Behaviour::ALL
        .iter()
        .map(|b| {
            (
                b.as_str().to_owned(),
                confusion.accuracy(*b),
                confusion.total(*b),
            )
        })
        .collect();
    if as_json {
        let out = json!({
            "traces": spec.n,
            "labels": Behaviour::ALL.map(Behaviour::as_str),
            "confusion": confusion.counts,
            "accuracy": accuracy.iter().map(|(n, a, c)| (n.clone(), json!({"accuracy": a, "traces": c}))).collect::<serde_json::Map<_, _>>(),
            "events": {
                "tolerance_samples": errors.tolerance,
                "contact": errors.contact,
                "shearing": errors.shearing,
                "contact_loss": errors.contact_loss,
            },
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("{} traces; rows: truth, columns: predicted", spec.n);
    print!("{:>14}", "");
    for b in Behaviour::ALL {
        print!("{:>13}", b.as_str());
    }
    println!("{:>10}", "accuracy");
    for (b, row) in Behaviour::ALL.iter().zip(confusion.counts) {
        print!("{:>14}", b.as_str());
        for c in row {
            print!("{c:>13}");
        }
        match confusion.accuracy(*b) {
            Some(a) => println!("{:>9.1}%", 100.0 * a),
            None => println!("{:>10}", "-"),
        }
    }
    for (name, l) in [
        ("contact B", &errors.contact),
        ("shearing E", &errors.shearing),
        ("contact loss D", &errors.contact_loss),
    ] {
        println!(
            "{name:<15} within {} samples: {:.1}% ({} of {}); missed {}, spurious {}, max error {}, mean error {:.2} samples",
            errors.tolerance,
            100.0 * l.fraction_within(),
            l.within,
            l.total,
            l.missed,
            l.spurious,
            l.max_error,
            l.mean_error
        );
    }
    Ok(ExitCode::SUCCESS)
}
