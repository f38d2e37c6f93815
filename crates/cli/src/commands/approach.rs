//! `nanopush approach-curve`: the tapping-mode amplitude–distance curve A(d) (MODEL.md §9.2,
//! the seed's Fig. 2), written as approach.csv, approach.json (landmarks) and a figure.

use crate::scenario_args::ScenarioArgs;
use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use nanopush_imaging::tapping::{
    self, ApproachCurve, Branch, Column, ColumnValues, Landmarks, TappingParams,
};
use nanopush_io::Table;
use nanopush_plot::{Figure, Marker, Panel, Series, Style};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `nanopush approach-curve`.
#[derive(Args, Debug)]
pub struct ApproachArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Settling cycles per grid point (default 5·Q): with `--settle` every point's; otherwise
    /// the most a point settles where shooting finds no stable periodic orbit.
    #[arg(long, value_name = "N")]
    pub cycles: Option<u32>,
    /// Grid step of the rest separation, nm.
    #[arg(long, value_name = "NM", default_value_t = tapping::GRID_STEP * 1e9)]
    pub step_nm: f64,
    /// Free amplitude A₀, nm.
    #[arg(long, value_name = "NM", default_value_t = tapping::FREE_AMPLITUDE * 1e9)]
    pub amplitude_nm: f64,
    /// Settle every point for the full `--cycles` (MODEL.md §9.2 as written, ~20× slower)
    /// instead of solving for its periodic orbit by shooting.
    #[arg(long)]
    pub settle: bool,
    /// Output folder: approach.csv, approach.json, approach.svg/.png.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write into DIR even when it holds another kind of output or files nanopush did not write.
    #[arg(long)]
    pub force: bool,
}

/// A progress bar for the points of an amplitude–distance curve (on stderr, hidden when it
/// is not a terminal), and the callback that advances it.
pub fn curve_progress() -> (ProgressBar, impl FnMut(usize, usize)) {
    let bar = ProgressBar::new(0);
    if let Ok(style) = ProgressStyle::with_template(
        "amplitude-distance curve [{wide_bar}] {pos}/{len} points {elapsed_precise} ETA {eta_precise}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    let handle = bar.clone();
    (bar, move |done: usize, total: usize| {
        handle.set_length(total as u64);
        handle.set_position(done as u64);
    })
}

/// Runs `nanopush approach-curve`.
pub fn run(args: &ApproachArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.scenario.load()?;
    nanopush_sweep::claim_output(&args.out, "approach-curve", args.force)?;
    let params = TappingParams {
        free_amplitude: args.amplitude_nm * 1e-9,
        grid_step: args.step_nm * 1e-9,
        settle_cycles: args.cycles,
        settling: if args.settle {
            tapping::Settling::Cycles
        } else {
            tapping::Settling::Shooting
        },
        ..TappingParams::model_defaults()
    };
    let (bar, mut progress) = curve_progress();
    let curve = tapping::approach_curve_with_progress(&scenario, &params, &mut progress);
    bar.finish_and_clear();
    let curve = curve?;
    let marks = tapping::landmarks(&curve, params.setpoint_ratio);
    write_outputs(&curve, &marks, &args.out)?;
    print_summary(&curve, &marks, &args.out);
    Ok(ExitCode::SUCCESS)
}

/// A table of a library's plain-data columns, for the writers of `nanopush-io`.
pub fn table_of(columns: Vec<Column>) -> Table {
    let mut t = Table::new();
    for c in columns {
        match c.values {
            ColumnValues::F64(v) => t.push_f64(c.name, c.unit, c.description, v),
            ColumnValues::Label { codes, labels } => {
                t.push_label(c.name, c.description, codes, labels)
            }
        };
    }
    t
}

/// Writes approach.csv, approach.json and approach.svg/.png into `dir`.
pub fn write_outputs(c: &ApproachCurve, marks: &Landmarks, dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    nanopush_io::write_csv(&table_of(c.columns()), dir.join("approach.csv"))?;
    // through a JSON value: its object keys are sorted, so the file lists them alphabetically
    let json = serde_json::to_value(c.summary(marks))?;
    nanopush_io::write_json(&json, dir.join("approach.json"))?;
    let fig = figure(c, marks);
    fig.save(&dir.join("approach.svg"))?;
    fig.save(&dir.join("approach.png"))?;
    Ok(())
}

fn nm(v: Option<f64>) -> String {
    v.map_or("none".into(), |x| format!("{:.2} nm", x * 1e9))
}

/// Prints the landmarks and the solver work.
pub fn print_summary(c: &ApproachCurve, m: &Landmarks, dir: &Path) {
    println!(
        "A0 = {:.1} nm (far: {:.3} nm); tapping starts at d_A = {}; slope dA/dd = {}",
        m.free_amplitude * 1e9,
        m.far_amplitude * 1e9,
        nm(m.onset_separation),
        m.slope.map_or("none".into(), |s| format!("{s:.4}"))
    );
    println!(
        "setpoint A_sp = {:.1} nm at d_sp = {}, peak tapping force {}; sticking (A < 5 % A0) at d_B = {}",
        m.setpoint_amplitude * 1e9,
        nm(m.setpoint_separation),
        m.setpoint_peak_force
            .map_or("none".into(), |f| format!("{:.1} nN", f * 1e9)),
        nm(m.sticking_separation)
    );
    let s = &c.stats;
    println!(
        "solver: {} points ({} periodic orbits by shooting, {} settled: up to {} settling + {} lock-in cycles), {} cycles, {} steps ({} rejected), {} bridge switches",
        c.points.len(),
        s.shooting_points,
        c.points.len() as u64 - s.shooting_points,
        c.settle_cycles,
        c.lockin_cycles,
        s.cycles,
        s.steps,
        s.rejected,
        s.bridge_switches
    );
    println!(
        "wrote {0}/approach.csv, approach.json, approach.svg, approach.png",
        dir.display()
    );
}

/// Amplitude against rest separation, both branches, like the seed's Fig. 2.
pub fn figure(c: &ApproachCurve, m: &Landmarks) -> Figure {
    let series = |label: &str, b: Branch| {
        Series::line(
            label,
            c.branch(b)
                .map(|p| (p.separation * 1e9, p.amplitude * 1e9))
                .collect(),
        )
    };
    let mut panel = Panel::new("rest separation d (nm)", "amplitude A (nm)");
    panel.series.push(series("approach", Branch::Approach));
    let mut retract = series("retract", Branch::Retract);
    retract.style = Style::Dashed;
    panel.series.push(retract);
    let marks = [
        (m.onset_separation, " A: tapping starts"),
        (m.setpoint_separation, " C: setpoint"),
        (m.sticking_separation, " B: sticking"),
    ];
    panel.markers = marks
        .iter()
        .filter_map(|(d, label)| {
            d.map(|x| Marker {
                x: x * 1e9,
                label: (*label).to_string(),
            })
        })
        .collect();
    Figure::single(
        format!(
            "Tapping amplitude-distance curve (A0 = {:.0} nm)",
            c.free_amplitude * 1e9
        ),
        panel,
    )
}
