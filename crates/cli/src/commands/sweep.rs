//! `nanopush sweep`: a parameter grid of dynamic pushes, in parallel, resumable, shardable;
//! `nanopush sweep merge` joins shards.

use crate::scenario_args::ScenarioArgs;
use anyhow::Context;
use clap::{Args, Subcommand};
use nanopush_scenario::ScenarioBuilder;
use nanopush_sweep::{Grid, ParamRange, Shard, SweepSpec};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `nanopush sweep`.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    #[command(flatten)]
    pub run: SweepRun,
}

/// `nanopush sweep merge`.
#[derive(Subcommand, Debug)]
pub enum SweepAction {
    /// Join the results of shards (`--shard I/N` runs) into one folder.
    Merge {
        /// Shard output folders.
        #[arg(required = true, num_args = 1..)]
        dirs: Vec<PathBuf>,
        /// Merged output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Write into DIR even when it holds another kind of output or files nanopush did not
        /// write.
        #[arg(long)]
        force: bool,
    },
}

/// A sweep run.
#[derive(Args, Debug)]
pub struct SweepRun {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// A swept key: `KEY=START:STOP:N` (N linearly spaced values) or `KEY=V1,V2,...`;
    /// repeatable (the grid is the product, first parameter slowest). `KEY1+KEY2=...` sets
    /// several keys to the same value.
    #[arg(long = "param", value_name = "KEY=START:STOP:N")]
    pub params: Vec<String>,
    /// Output folder: results.csv (one row per point, written as points finish), sweep.json,
    /// and one figure per swept parameter.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run only shard I of N (0-based; e.g. `--shard $SLURM_ARRAY_TASK_ID/8`).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Hide the progress bar.
    #[arg(long)]
    pub no_progress: bool,
    /// Write into DIR even when it holds another kind of output or files nanopush did not write.
    #[arg(long)]
    pub force: bool,
}

/// Runs `nanopush sweep`.
pub fn run(args: &SweepArgs) -> anyhow::Result<ExitCode> {
    match &args.action {
        Some(SweepAction::Merge { dirs, out, force }) => merge(dirs, out, *force),
        None => run_grid_with(&args.run, None, None),
    }
}

fn fingerprint(text: &str) -> String {
    // FNV-1a, 64 bit: stable across Rust versions and platforms.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// Runs a sweep; `extra` is TOML merged over the scenario (figure definitions), `title`
/// replaces the figure title.
pub fn run_grid_with(
    run: &SweepRun,
    extra: Option<&str>,
    title: Option<&str>,
) -> anyhow::Result<ExitCode> {
    let out = run
        .out
        .as_ref()
        .context("--out DIR is required (where results.csv is written)")?;
    if run.params.is_empty() {
        anyhow::bail!(
            "give at least one --param KEY=START:STOP:N, e.g. --param cantilever.tilt_deg=0:20:11"
        );
    }
    let builder = run.scenario.builder(extra)?;
    let base = builder.clone().build()?;
    let params = run
        .params
        .iter()
        .map(|p| p.parse::<ParamRange>())
        .collect::<Result<Vec<_>, _>>()?;
    let grid = Grid::new(params)?;
    let shard = run.shard.as_deref().map(str::parse::<Shard>).transpose()?;
    let spec = SweepSpec {
        grid,
        shard,
        outputs: nanopush_sim::study::OUTPUTS
            .iter()
            .map(|s| s.to_string())
            .collect(),
        fingerprint: fingerprint(&nanopush_scenario::to_toml(&base)),
    };
    // Validate the keys on the first point before starting: a typo fails at once.
    if let Some(first) = spec.grid.point(0).as_ref() {
        point_scenario(&builder, first).map_err(anyhow::Error::msg)?;
    }
    nanopush_sweep::claim_output(out, "sweep", run.force)?;
    let report = nanopush_sweep::run_sweep(&spec, out, !run.no_progress, |point| {
        let setup = point_scenario(&builder, point)?;
        nanopush_sim::study::point(&setup)
    })?;
    println!(
        "sweep: {} points, {} already done, {} computed, {} failed{}",
        report.total,
        report.skipped,
        report.done,
        report.failed,
        if report.interrupted {
            " (interrupted: re-run the same command to finish)"
        } else {
            ""
        }
    );
    write_figures(&spec, out, title)?;
    println!("wrote {}", out.join(nanopush_sweep::RESULTS_FILE).display());
    Ok(if report.interrupted {
        ExitCode::from(130)
    } else {
        ExitCode::SUCCESS
    })
}

fn point_scenario(
    builder: &ScenarioBuilder,
    point: &nanopush_sweep::GridPoint,
) -> Result<nanopush_scenario::Scenario, String> {
    let mut b = builder.clone();
    for (keys, value) in &point.values {
        // `a+b=...` sweeps several keys together (e.g. equal friction coefficients)
        for key in keys.split('+') {
            b = b
                .set(&format!("{key}={value:e}"))
                .map_err(|e| e.to_string())?;
        }
    }
    b.build().map_err(|e| e.to_string())
}

/// One figure per swept parameter: tip lag and contact angle (the seed's Figs. 16–20), with
/// lengths shown in nm. `title` replaces the default title; the file stem is `sweep_<key>`
/// (the first key of a `+`-joined group).
pub fn write_figures(spec: &SweepSpec, out: &Path, title: Option<&str>) -> anyhow::Result<()> {
    let rows = nanopush_sweep::read_results(out)?;
    let swept: Vec<&str> = spec
        .grid
        .params
        .iter()
        .filter(|p| p.len() > 1)
        .map(|p| p.key.split('+').next().unwrap_or(&p.key))
        .collect();
    for (i, (stem, mut fig)) in
        nanopush_sweep::figures(spec, &rows, &["tip_lag_y_m", "contact_angle_deg"])
            .into_iter()
            .enumerate()
    {
        if let Some(t) = title {
            fig.title = t.to_string();
        }
        for panel in &mut fig.panels {
            readable_axes(panel);
        }
        let stem = match swept.get(i) {
            Some(key) => format!(
                "sweep_{}",
                key.replace(|c: char| !c.is_ascii_alphanumeric(), "_")
            ),
            None => stem,
        };
        fig.save(&out.join(format!("{stem}.svg")))?;
        fig.save(&out.join(format!("{stem}.png")))?;
    }
    Ok(())
}

/// Friendlier axis labels: nm for lengths, a short name for tied keys.
fn readable_axes(panel: &mut nanopush_plot::Panel) {
    let names = [
        ("tip_lag_y_m", "tip lag y_e (nm)", 1e9),
        ("contact_angle_deg", "contact angle θ (°)", 1.0),
    ];
    let mut y_scale = 1.0;
    if let Some((name, label, scale)) = names.iter().find(|(n, _, _)| panel.y_label == *n) {
        panel.y_label = label.to_string();
        y_scale = *scale;
        for s in &mut panel.series {
            if s.label == *name {
                s.label = label.to_string();
            }
        }
    }
    let keys: Vec<&str> = panel.x_label.split('+').collect();
    let mut x_label = match keys.len() {
        1 => keys[0].to_string(),
        n => format!("{} (and {} tied keys)", keys[0], n - 1),
    };
    let is_length = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .all(|(x, _)| *x > 0.0 && *x < 1e-3);
    let x_scale = if is_length {
        x_label.push_str(" (nm)");
        1e9
    } else {
        1.0
    };
    panel.x_label = x_label;
    for s in &mut panel.series {
        for p in &mut s.points {
            p.0 *= x_scale;
            p.1 *= y_scale;
        }
    }
}

fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> anyhow::Result<ExitCode> {
    if dirs.iter().all(|d| d != out) {
        nanopush_sweep::claim_output(out, "sweep", force)?;
    }
    let report = nanopush_sweep::merge(dirs, out)?;
    println!(
        "merged {} rows of {} points ({} duplicates); {} missing",
        report.rows, report.total, report.duplicates, report.missing
    );
    let spec = nanopush_sweep::read_spec(out)?;
    write_figures(&spec, out, None)?;
    Ok(if report.missing == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
