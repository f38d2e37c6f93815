//! `nanopush analyze`: the landmarks, behaviour and friction estimates of a force trace
//! (MODEL.md §8.1, §11), or the scores of the analysis over a labelled dataset.
//!
//! Input: the simulator's `trace.csv` (the schema of `nanopush_io::trace`; `stage_y_m`,
//! `force_measured_n` and `t_s` are used) or, with `--columns POS,FORCE[,TIME]`, any delimited
//! text: each entry is a header name when the file has a header (each must exist) or a 0-based
//! column number (with or without a header); units by `--position-unit`, `--force-unit`,
//! `--time-unit`. Errors name the line and column: missing columns, text in a number, time that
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
use nanopush_io::{CsvSpec, IoError, PushTrace, Table, trace};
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

/// A trace read from a file: stage position (m), force (N), time (s, if given).
pub struct Trace {
    /// Stage position along the push, m.
    pub position: Vec<f64>,
    /// Measured force, N.
    pub force: Vec<f64>,
    /// Sampling interval from the time column (mean), s.
    pub interval_s: Option<f64>,
    /// Particle position of a simulator trace (ground truth), m.
    pub particle: Option<Vec<f64>>,
    /// The 1-based file line of each sample (for messages).
    pub lines: Vec<u64>,
}

fn unit(name: &str, value: &str, allowed: &[(&str, f64)]) -> anyhow::Result<f64> {
    allowed
        .iter()
        .find(|(u, _)| *u == value)
        .map(|(_, f)| *f)
        .with_context(|| {
            format!(
                "`--{name}` = `{value}`: unknown unit; allowed: {}",
                allowed
                    .iter()
                    .map(|(u, _)| *u)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
}

fn column(table: &Table, name: &str) -> Vec<f64> {
    table
        .column(name)
        .and_then(|c| c.as_f64())
        .map(<[f64]>::to_vec)
        .unwrap_or_default()
}

/// The mean sampling interval of a time column, s.
fn interval(t: &[f64], scale: f64) -> Option<f64> {
    (t.len() >= 2).then(|| scale * (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64)
}

/// Refuses a time column that does not increase, naming the line and the file's column.
fn check_time(path: &Path, table: &Table, name: &str, file_column: usize) -> anyhow::Result<()> {
    nanopush_io::check_monotonic(table, name).map_err(|e| match e {
        IoError::NotIncreasing {
            line: Some(line),
            value,
            previous,
            ..
        } => anyhow::anyhow!(
            "{}: line {line}, column {file_column} (`{name}`): time must increase; {value:e} follows {previous:e}",
            path.display()
        ),
        other => other.into(),
    })
}

/// Reads the simulator's trace.csv.
pub fn read_sim_trace(path: &Path) -> anyhow::Result<Trace> {
    let (t, lines) = PushTrace::read_csv_with_lines(path)?;
    let mut time = Table::new();
    time.push_f64(trace::TIME, "s", "time", t.t_s.clone());
    time.row_lines = Some(lines.clone());
    let time_column = 1 + trace::COLUMNS
        .iter()
        .position(|c| c.name == trace::TIME)
        .unwrap_or(0);
    check_time(path, &time, trace::TIME, time_column)?;
    Ok(Trace {
        interval_s: interval(&t.t_s, 1.0),
        position: t.stage_y_m,
        force: t.force_measured_n,
        particle: Some(t.particle_y_m),
        lines,
    })
}

/// Reads a generic delimited trace by the `--columns` rule: `columns` is `POS,FORCE[,TIME]`,
/// each a header name (when the file has a header) or a 0-based column number; `scale` the
/// SI factors of position, force and time.
pub fn read_generic_trace(
    path: &Path,
    columns: &[String],
    scale: (f64, f64, f64),
) -> anyhow::Result<Trace> {
    let given = columns.join(",");
    if !(2..=3).contains(&columns.len()) {
        bail!(
            "`--columns` = `{given}`: give 2 or 3 entries, POS,FORCE or POS,FORCE,TIME (header names or 0-based column numbers)"
        );
    }
    let number = |c: &str| {
        (!c.is_empty() && c.bytes().all(|b| b.is_ascii_digit()))
            .then(|| c.parse::<usize>().ok())
            .flatten()
    };
    let once = |picked: &[(String, usize)]| -> anyhow::Result<()> {
        for (k, (name, file_column)) in picked.iter().enumerate() {
            if picked[..k].iter().any(|(_, c)| c == file_column) {
                bail!(
                    "`--columns` = `{given}`: column {file_column} (`{name}`) is named twice; position, force and time need their own columns"
                );
            }
        }
        Ok(())
    };
    let header = nanopush_io::read_csv_header(path, &CsvSpec::default())?;
    // (table name, 0-based file column) of position, force, time
    let (table, picked): (Table, Vec<(String, usize)>) = match &header {
        Some(names) => {
            let listed = names
                .iter()
                .enumerate()
                .map(|(k, n)| format!("{k}: `{n}`"))
                .collect::<Vec<_>>()
                .join(", ");
            let picked = columns
                .iter()
                .map(|c| match number(c) {
                    Some(k) if k < names.len() => Ok((names[k].clone(), k)),
                    Some(k) => Err(anyhow::anyhow!(
                        "`--columns` entry `{k}`: {} has {} columns ({listed})",
                        path.display(),
                        names.len()
                    )),
                    None => names
                        .iter()
                        .position(|n| n == c)
                        .map(|k| (c.clone(), k))
                        .ok_or_else(|| {
                            anyhow::anyhow!(
                                "`--columns` entry `{c}`: the header of {} has no column named `{c}`; it has {listed} (give a name or a 0-based number)",
                                path.display()
                            )
                        }),
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            once(&picked)?;
            let spec = CsvSpec {
                columns: Some(picked.iter().map(|(n, _)| n.clone()).collect()),
                has_header: Some(true),
                ..CsvSpec::default()
            };
            (nanopush_io::read_csv(path, &spec)?, picked)
        }
        None => {
            let spec = CsvSpec {
                has_header: Some(false),
                ..CsvSpec::default()
            };
            let table = nanopush_io::read_csv(path, &spec)?;
            let width = table.columns.len();
            let picked = columns
                .iter()
                .map(|c| match number(c) {
                    Some(k) if k < width => Ok((format!("column_{}", k + 1), k)),
                    Some(k) => Err(anyhow::anyhow!(
                        "`--columns` entry `{k}`: {} has {width} columns (0 to {})",
                        path.display(),
                        width - 1
                    )),
                    None => Err(anyhow::anyhow!(
                        "`--columns` entry `{c}` is a name, but {} has no header (its first row is numbers): give 0-based column numbers, e.g. `--columns 0,1`",
                        path.display()
                    )),
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            once(&picked)?;
            (table, picked)
        }
    };
    let (sy, sf, st) = scale;
    let scaled = |name: &str, s: f64| column(&table, name).into_iter().map(|v| v * s).collect();
    let time = picked.get(2);
    if let Some((name, file_column)) = time {
        check_time(path, &table, name, file_column + 1)?;
    }
    Ok(Trace {
        position: scaled(&picked[0].0, sy),
        force: scaled(&picked[1].0, sf),
        interval_s: time.and_then(|(name, _)| interval(&column(&table, name), st)),
        particle: None,
        lines: table.row_lines.clone().unwrap_or_default(),
    })
}

/// The analysis of a trace read from `path`, or the reason it cannot be analysed (with the
/// file line of the sample at fault).
fn analyze_trace(path: &Path, trace: &Trace, params: ClassifierParams) -> anyhow::Result<Analysis> {
    analyze(&trace.position, &trace.force, params).map_err(|e| {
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
        unit(
            "position-unit",
            &args.position_unit,
            &[("m", 1.0), ("um", 1e-6), ("nm", 1e-9)],
        )?,
        unit(
            "force-unit",
            &args.force_unit,
            &[("N", 1.0), ("uN", 1e-6), ("nN", 1e-9)],
        )?,
        unit("time-unit", &args.time_unit, &[("s", 1.0), ("ms", 1e-3)])?,
    );
    let trace = match &args.columns {
        Some(columns) => read_generic_trace(path, columns, scale)?,
        None => read_sim_trace(path)?,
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
            "sample_interval_s": trace.interval_s,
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

fn figure(trace: &Trace, a: &Analysis, predictor: Option<&Predictor>) -> Figure {
    let y0 = trace.position.first().copied().unwrap_or(0.0);
    let nm = |y: f64| (y - y0) * 1e9;
    let mut force = Panel::new("stage travel (nm)", "force (nN)");
    force.series.push(Series::line(
        "measured force F_meas",
        trace
            .position
            .iter()
            .zip(&trace.force)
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
        let end = e.contact_loss.map_or(trace.position.len(), |d| d.index);
        let mut pos = Panel::new("stage travel (nm)", "particle position (nm)");
        pos.series.push(Series::line(
            "predicted particle centre",
            (b.index..end)
                .filter_map(|k| {
                    p.estimate(
                        trace.position[k],
                        trace.force[k] - e.baseline_n,
                        e.noise_sigma_n,
                    )
                    .map(|s| (nm(trace.position[k]), nm(s.position_m)))
                })
                .collect(),
        ));
        if let Some(truth) = &trace.particle {
            let mut t = Series::line(
                "particle centre (simulator)",
                trace
                    .position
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
        let trace = read_sim_trace(&trace_path)?;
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
