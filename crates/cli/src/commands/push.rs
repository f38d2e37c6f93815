//! `nanopush push`: the whole pushing task on the simulated AFM (image, detect, push with
//! retries, re-image, verify), or its Monte Carlo over seeded trials.

use super::approach::table_of;
use crate::scenario_args::ScenarioArgs;
use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use nanopush_controller::task::{ParticleSelector, TaskReport};
use nanopush_physics::params::{Setup, Strategy};
use nanopush_plot::{Figure, Panel, Series};
use nanopush_simafm::harness::{SimTask, TaskSpec, run_simulated_task, trial};
use nanopush_simafm::monte_carlo::{
    McSummary, MonteCarlo, TRIAL_COLUMNS, TrialRow, fault_row, outcome_name, strategy_name,
    summarise,
};
use nanopush_simafm::report::{nm_or_lost, retries_text, task_files};
use nanopush_sweep::runner::{Indices, RunDir, RunOptions, RunReport, Stop, TextSpec};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Pushing strategy on the command line.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum StrategyArg {
    /// Controller I: constant height.
    Height,
    /// Controller II: constant contact force.
    Force,
}

/// Arguments of `nanopush push`.
#[derive(Args, Debug)]
pub struct PushArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The particle: its stage position `X,Y` (m) or its index in the first image's detections.
    #[arg(long, value_name = "X,Y|INDEX", allow_hyphen_values = true)]
    pub particle: String,
    /// Target position `X,Y`, stage coordinates, m.
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub target: String,
    /// Controller I (height) or II (force); default: the scenario's `simulation.strategy`.
    #[arg(long, value_enum)]
    pub strategy: Option<StrategyArg>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Monte Carlo: number of seeded trials (1 runs the task once and writes everything).
    #[arg(long, default_value_t = 1)]
    pub trials: u64,
    /// Seed of the run (default: the scenario's `simulation.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Monte Carlo: the sample layout of each trial is translated by a uniform random offset
    /// of at most this much per axis, m (the target moves with it).
    #[arg(long, default_value_t = 100e-9, allow_hyphen_values = true)]
    pub jitter: f64,
    /// Monte Carlo: run only trial INDEX (0-based, the `index` column of `trials.csv`) of the
    /// run with this --seed and --jitter, and write everything of it as for a single run.
    #[arg(long, value_name = "INDEX", conflicts_with = "trials")]
    pub trial: Option<u64>,
    /// Write into DIR even when it holds another kind of output or files nanopush did not write.
    #[arg(long)]
    pub force: bool,
}

fn parse_pair(text: &str, what: &str) -> anyhow::Result<[f64; 2]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y] = parts[..] else {
        bail!("--{what} `{text}`: expected X,Y in metres, e.g. 1.25e-6,2.1e-6");
    };
    let num = |s: &str| -> anyhow::Result<f64> {
        let v: f64 = s
            .parse()
            .with_context(|| format!("--{what} `{text}`: `{s}` is not a number (metres)"))?;
        if !v.is_finite() {
            bail!("--{what} `{text}`: `{s}` is not finite; allowed: a finite position in m");
        }
        Ok(v)
    };
    Ok([num(x)?, num(y)?])
}

/// The particle selector of `--particle`.
pub fn parse_particle(text: &str) -> anyhow::Result<ParticleSelector> {
    if text.contains(',') {
        Ok(ParticleSelector::Position(parse_pair(text, "particle")?))
    } else {
        match text.trim().parse::<usize>() {
            Ok(i) => Ok(ParticleSelector::Index(i)),
            Err(_) => bail!(
                "--particle `{text}`: expected a stage position X,Y in metres (two numbers and a \
                 comma, e.g. 1.25e-6,1.25e-6) or a detection index 0, 1, ..."
            ),
        }
    }
}

/// Runs `nanopush push`.
pub fn run(args: &PushArgs) -> anyhow::Result<ExitCode> {
    let setup = args.scenario.load()?;
    let spec = TaskSpec {
        particle: parse_particle(&args.particle)?,
        target: parse_pair(&args.target, "target")?,
        strategy: match args.strategy {
            Some(StrategyArg::Height) => Strategy::Height,
            Some(StrategyArg::Force) => Strategy::Force,
            None => setup.simulation.strategy,
        },
    };
    if !(args.jitter >= 0.0 && args.jitter.is_finite()) {
        bail!("--jitter {}: allowed a finite length >= 0 m", args.jitter);
    }
    let seed = args.seed.unwrap_or(setup.simulation.seed);
    if args.trials == 0 {
        bail!("--trials 0: allowed 1 or more");
    }
    // refuse a count beyond the runner's limit before any work
    Indices::all(args.trials).with_context(|| format!("--trials {}", args.trials))?;
    // a single task and a Monte Carlo are different kinds of folder: one never mixes with the
    // other's files (a report beside an old summary)
    let kind = if args.trials > 1 {
        "push-trials"
    } else {
        "push"
    };
    nanopush_sweep::claim_output(&args.out, kind, args.force)?;
    let single = |setup: &Setup, spec: &TaskSpec, seed: u64| -> anyhow::Result<ExitCode> {
        let task = run_simulated_task(setup, spec, seed)?;
        write_task(setup, spec, &task, &args.out)?;
        print_task(&task, &args.out);
        Ok(if task.report.success {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    };
    if let Some(index) = args.trial {
        // the same trial set-up, spec and seed as row `index` of a Monte Carlo
        let (s, t, trial_seed) = trial(&setup, &spec, seed, index, args.jitter);
        return single(&s, &t, trial_seed);
    }
    if args.trials == 1 {
        return single(&setup, &spec, seed);
    }
    let (summary, report) = monte_carlo(&setup, &spec, seed, args.trials, args.jitter, &args.out)?;
    print_summary(&summary, &args.out);
    Ok(if report.interrupted {
        ExitCode::from(130)
    } else if summary.fault_trials > 0 {
        // a fault is the set-up's failure (e.g. a jitter that leaves the stage range), not a
        // result of the controller: say so in the exit status
        eprintln!(
            "{} of {} trials faulted (outcome `fault`, messages above): check the set-up",
            summary.fault_trials, summary.trials
        );
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Writes one task's outputs into `dir`: `report.json`, `report.md`, `trace.csv`, `force.svg`,
/// `before.gwy/.png`, `after.gwy/.png`.
pub fn write_task(
    setup: &Setup,
    spec: &TaskSpec,
    task: &SimTask,
    dir: &Path,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
    let r = &task.report;
    let files = task_files(spec, task);
    nanopush_io::write_json(&files.json, dir.join("report.json"))?;
    nanopush_io::write_csv(&table_of(files.trace), dir.join("trace.csv"))?;
    force_figure(r).save(&dir.join("force.svg"))?;
    write_scan(&r.initial_scan, &dir.join("before"), "before the push")?;
    write_scan(&r.final_scan, &dir.join("after"), "after the push")?;
    let _ = setup;
    std::fs::write(dir.join("report.md"), files.markdown)?;
    Ok(())
}

/// Writes a scan as `STEM.gwy` (Gwyddion, SI units) and `STEM.png` (colour map, scale bar,
/// the detected particles circled, axes in stage coordinates, µm).
fn write_scan(scan: &nanopush_instrument::Scan, stem: &Path, what: &str) -> anyhow::Result<()> {
    let m = &scan.map;
    nanopush_io::write_height_maps(
        stem.with_extension("gwy"),
        &[(&format!("Height ({what})"), m)],
        &[("Software", "nanopush (simulated AFM)")],
    )?;
    let found = nanopush_image::detect(m, &nanopush_image::DetectOptions::default());
    let title = format!(
        "tapping-mode image {what}: {}×{} px, {}",
        m.xres,
        m.yres,
        super::counted(found.len(), "particle")
    );
    let circles: Vec<_> = found.iter().map(|p| (p.x, p.y, p.radius)).collect();
    let fig = nanopush_plot::MapFigure::from_height_map(m, title, &circles);
    // axes in stage coordinates (the frame the report's positions use), not from the corner
    fig.save_png_at(&stem.with_extension("png"), [m.xoff, m.yoff])?;
    Ok(())
}

fn force_figure(r: &TaskReport) -> Figure {
    let pts = |f: &dyn Fn(&nanopush_controller::probe::Sample) -> f64| {
        r.trace.iter().map(|s| (s.t_s, f(s))).collect::<Vec<_>>()
    };
    let mut force = Panel::new("instrument time t (s)", "tared force F (nN)");
    force
        .series
        .push(Series::line("F_meas", pts(&|s| s.force_n * 1e9)));
    let mut pos = Panel::new("instrument time t (s)", "stage position (µm)");
    for (i, a) in ["x", "y", "z"].iter().enumerate() {
        pos.series.push(Series::line(
            format!("stage {a}"),
            pts(&|s| s.stage_m[i] * 1e6),
        ));
    }
    Figure {
        title: format!("Pushing task: {}", outcome_name(r.outcome)),
        panels: vec![force, pos],
        width: 1000,
        panel_height: 380,
    }
}

/// Prints one task's summary.
pub fn print_task(task: &SimTask, dir: &Path) {
    let r = &task.report;
    println!(
        "push: {} after {}; final error {} (image), {} (true); max force {:.1} nN; \
         instrument time {:.1} s",
        outcome_name(r.outcome),
        retries_text(r.retries),
        nm_or_lost(r.final_error_m),
        nm_or_lost(task.true_error_m),
        r.max_normal_force_n * 1e9,
        r.instrument_time_s
    );
    if let Some(pp) = r.force_tracking_pp_n {
        println!("force tracking error: {:.1} nN peak-to-peak", pp * 1e9);
    }
    println!(
        "wrote {0}/report.json, report.md, trace.csv, force.svg, before.*, after.*",
        dir.display()
    );
}

/// File name of the Monte Carlo's trial table inside the output folder.
const TRIALS_FILE: &str = "trials.csv";

/// Runs `trials` seeded trials in parallel on the runner of `nanopush-sweep`, appending each
/// finished one to `DIR/trials.csv` (`DIR` locked while it runs), and writes their summary to
/// `DIR/summary.json`. A re-run with the same arguments (checked against `DIR/spec.txt`, the
/// difference named otherwise) runs only the missing trials. Ctrl-C stops starting new trials
/// and keeps what is done (the report says `interrupted`).
pub fn monte_carlo(
    setup: &Setup,
    spec: &TaskSpec,
    seed: u64,
    trials: u64,
    jitter: f64,
    dir: &Path,
) -> anyhow::Result<(McSummary, RunReport)> {
    let work = Indices::all(trials)?;
    let entries = [
        ("scenario", nanopush_scenario::to_toml(setup)),
        ("particle", format!("{:?}", spec.particle)),
        ("target_m", format!("{:?}", spec.target)),
        ("strategy", strategy_name(spec.strategy).to_string()),
        ("seed", seed.to_string()),
        ("jitter_m", jitter.to_string()),
        ("trials", trials.to_string()),
    ];
    let run_spec = TextSpec::new(
        "spec.txt",
        entries.map(|(k, v)| (k.to_string(), v)).to_vec(),
    );
    let header = TRIAL_COLUMNS.map(String::from).to_vec();
    let mut run = RunDir::<TrialRow>::open(dir, TRIALS_FILE, header, &run_spec)?;
    let mc = MonteCarlo::new(setup, *spec, seed, jitter)?;
    let options = RunOptions {
        progress: true,
        stop: Stop::CtrlC,
    };
    let report = run.run(
        &work,
        &options,
        |i| {
            // an instrument fault of one trial (e.g. a safety stop outside a push) is that
            // trial's outcome, not the end of the run
            let (row, fault) = mc.trial_row(i);
            if let Some(e) = fault {
                eprintln!("trial {i} (seed {}): fault: {e}", row.seed);
            }
            row
        },
        |i, message| {
            let seed = mc.seed_of(i);
            eprintln!("trial {i} (seed {seed}): fault: {message}");
            fault_row(i, seed)
        },
    )?;
    let path = run.table_path().to_path_buf();
    if report.skipped > 0 {
        eprintln!(
            "{} of {trials} trials were already in {}; ran {} more",
            report.skipped,
            path.display(),
            report.done
        );
    }
    let mut rows = run.rows()?;
    rows.sort_by_key(|r| r.index);
    if report.interrupted {
        eprintln!(
            "interrupted: {} of {trials} trials done and kept in {}; re-run to finish",
            rows.len(),
            path.display()
        );
    }
    let summary = summarise(&rows, spec.strategy);
    nanopush_io::write_json(&summary, dir.join("summary.json"))?;
    Ok((summary, report))
}

/// A length statistic in nm with one decimal; `n/a` when it is infinite (it reaches a lost
/// trial) or there are no trials.
fn nm_stat(v: Option<f64>) -> String {
    v.map_or_else(|| "n/a".to_string(), |v| format!("{:.1} nm", v * 1e9))
}

fn print_summary(s: &McSummary, dir: &Path) {
    println!(
        "{} trials ({}): success {:.1} %; final error median {}, 95th percentile {}, max {} \
         (true: median {}, 95th {}, max {}); retries mean {:.2}, max {}",
        s.trials,
        s.strategy,
        s.success_rate * 100.0,
        nm_stat(s.final_error_median_m),
        nm_stat(s.final_error_p95_m),
        nm_stat(s.final_error_max_m),
        nm_stat(s.true_error_median_m),
        nm_stat(s.true_error_p95_m),
        nm_stat(s.true_error_max_m),
        s.retries_mean,
        s.retries_max
    );
    if s.lost_trials > 0 || s.unlocated_trials > 0 {
        println!(
            "{} lost (no true final position), {} not found in the final image: counted as \
             failures with an infinite error",
            s.lost_trials, s.unlocated_trials
        );
    }
    if let (Some(med), Some(p95), Some(max)) = (
        s.force_tracking_pp_median_n,
        s.force_tracking_pp_p95_n,
        s.force_tracking_pp_max_n,
    ) {
        println!(
            "force tracking peak-to-peak: median {:.2} nN, 95th percentile {:.2} nN, max {:.2} nN",
            med * 1e9,
            p95 * 1e9,
            max * 1e9
        );
    }
    let outcomes: Vec<String> = s.outcomes.iter().map(|(k, n)| format!("{k} {n}")).collect();
    println!("outcomes: {}", outcomes.join(", "));
    println!("wrote {0}/trials.csv, {0}/summary.json", dir.display());
}
