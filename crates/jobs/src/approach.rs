//! The tapping-mode amplitude–distance curve A(d) (MODEL.md §9.2, the seed's Fig. 2), written
//! as approach.csv, approach.json (landmarks) and a figure.

use anyhow::Context;
use nanopush_imaging::tapping::{
    self, ApproachCurve, Branch, Column, ColumnValues, Landmarks, TappingParams,
};
use nanopush_io::Table;
use nanopush_plot::{Figure, Marker, Panel, Series, Style};
use std::fmt::Write as _;
use std::path::Path;

/// Computes the curve of `s` with `params` (a progress bar when `progress`) and writes it into
/// `dir` ([`write_outputs`]), claimed as an `approach-curve` folder (`force`: even when it
/// holds another kind of output).
pub fn run(
    s: &nanopush_scenario::Scenario,
    params: &TappingParams,
    dir: &Path,
    force: bool,
    progress: bool,
) -> anyhow::Result<(ApproachCurve, Landmarks)> {
    crate::claim_output(dir, "approach-curve", force)?;
    let (bar, mut advance) = crate::progress::curve(progress);
    let curve = tapping::approach_curve_with_progress(s, params, &mut advance);
    bar.finish_and_clear();
    let curve = curve?;
    let marks = tapping::landmarks(&curve, params.setpoint_ratio);
    write_outputs(&curve, &marks, dir)?;
    Ok((curve, marks))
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

/// The landmarks and the solver work, as printed lines.
pub fn summary_text(c: &ApproachCurve, m: &Landmarks, dir: &Path) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "A0 = {:.1} nm (far: {:.3} nm); tapping starts at d_A = {}; slope dA/dd = {}",
        m.free_amplitude * 1e9,
        m.far_amplitude * 1e9,
        nm(m.onset_separation),
        m.slope.map_or("none".into(), |s| format!("{s:.4}"))
    );
    let _ = writeln!(
        out,
        "setpoint A_sp = {:.1} nm at d_sp = {}, peak tapping force {}; sticking (A < 5 % A0) at d_B = {}",
        m.setpoint_amplitude * 1e9,
        nm(m.setpoint_separation),
        m.setpoint_peak_force
            .map_or("none".into(), |f| format!("{:.1} nN", f * 1e9)),
        nm(m.sticking_separation)
    );
    let s = &c.stats;
    let _ = writeln!(
        out,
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
    let _ = writeln!(
        out,
        "wrote {0}/approach.csv, approach.json, approach.svg, approach.png",
        dir.display()
    );
    out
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
