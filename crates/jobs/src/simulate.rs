//! One dynamic push written as a trace (CSV, NPY: the schema of `nanopush_io::trace`), a
//! summary (JSON) and a figure (SVG, PNG).

use anyhow::Context;
use nanopush_plot::{Figure, Marker, Panel, Series, Style};
use nanopush_sim::{EventKind, SimResult};
use std::fmt::Write as _;
use std::path::Path;

/// Simulates the scenario's push and writes it into `dir` ([`write_outputs`]); `dir` is
/// claimed as a `simulate` folder (`force`: even when it holds another kind of output).
pub fn run(s: &nanopush_scenario::Scenario, dir: &Path, force: bool) -> anyhow::Result<SimResult> {
    crate::claim_output(dir, "simulate", force)?;
    let result = nanopush_sim::simulate(s)?;
    write_outputs(&result, dir)?;
    Ok(result)
}

/// Writes trace.csv, trace.npy (+ .json), summary.json and trace.svg into `dir`.
pub fn write_outputs(r: &SimResult, dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let trace = nanopush_dataset::push_trace(r);
    trace.write_csv(dir.join("trace.csv"))?;
    trace.write_npy(dir.join("trace.npy"))?;
    let summary = serde_json::json!({
        "units": "SI: m, N, s, rad",
        "summary": r.summary,
        "events": r.events,
        "stats": r.stats,
    });
    nanopush_io::write_json(&summary, dir.join("summary.json"))?;
    let fig = figure(r);
    fig.save(&dir.join("trace.svg"))?;
    fig.save(&dir.join("trace.png"))?;
    Ok(())
}

/// The outcome, the first event of each kind and the solver work, as printed lines.
pub fn summary_text(r: &SimResult, dir: &Path) -> String {
    let mut out = String::new();
    let s = &r.summary;
    let _ = writeln!(
        out,
        "outcome {}: particle moved {:.1} nm for {:.1} nm commanded (error {:+.1} nm); peak force {:.1} nN",
        s.outcome,
        s.particle_displacement * 1e9,
        s.commanded_distance * 1e9,
        s.positioning_error * 1e9,
        s.peak_force * 1e9
    );
    // first occurrence of each kind of event, with its count
    let mut seen: Vec<EventKind> = Vec::new();
    for e in &r.events {
        if seen.contains(&e.kind) {
            continue;
        }
        seen.push(e.kind);
        let count = r.events.iter().filter(|x| x.kind == e.kind).count();
        let times = if count > 1 {
            format!("  (first of {count})")
        } else {
            String::new()
        };
        let _ = writeln!(
            out,
            "  {:>10.6} s  travel {:>9.2} nm  {:<12} F_meas {:>7.2} nN{times}",
            e.t,
            e.travel * 1e9,
            format!("{:?}", e.kind),
            e.force_measured * 1e9
        );
    }
    let st = &r.stats;
    let _ = writeln!(
        out,
        "solver: {} equilibrium solves, {} Newton iterations, {} events, {} dynamic phases ({} steps)",
        st.equilibrium_solves, st.newton_iterations, st.events, st.dynamic_phases, st.dynamic_steps
    );
    let _ = writeln!(
        out,
        "wrote {0}/trace.csv, trace.npy, summary.json, trace.svg, trace.png",
        dir.display()
    );
    out
}

/// Force and positions against stage travel, like the seed's Figs. 15, 21 and 24.
pub fn figure(r: &SimResult) -> Figure {
    let y0 = r.samples.first().map_or(0.0, |s| s.stage[1]);
    let travel = |s: &nanopush_sim::Sample| (s.stage[1] - y0) * 1e9;
    let series = |label: &str, f: &dyn Fn(&nanopush_sim::Sample) -> f64| {
        Series::line(label, r.samples.iter().map(|s| (travel(s), f(s))).collect())
    };
    let markers: Vec<Marker> = r
        .events
        .iter()
        .filter(|e| {
            matches!(
                e.kind,
                EventKind::Contact | EventKind::ContactLoss | EventKind::TravelEnd
            )
        })
        .chain(
            r.events
                .iter()
                .filter(|e| e.kind == EventKind::Shearing)
                .take(1),
        )
        .map(|e| Marker {
            x: e.travel * 1e9,
            label: format!(" {:?}", e.kind),
        })
        .collect();
    let mut force = Panel::new("stage travel (nm)", "force (nN)");
    force
        .series
        .push(series("measured force F_meas", &|s| s.force_measured * 1e9));
    force
        .series
        .push(series("tip-particle normal force F_n", &|s| {
            s.normal_force_tp * 1e9
        }));
    let mut friction = series("substrate friction on particle", &|s| s.friction_ps * 1e9);
    friction.style = Style::Dashed;
    force.series.push(friction);
    force.markers = markers.clone();
    let mut pos = Panel::new("stage travel (nm)", "position along the push (nm)");
    pos.series
        .push(series("particle centre", &|s| (s.particle[1] - y0) * 1e9));
    pos.series
        .push(series("tip-sphere centre", &|s| (s.tip[1] - y0) * 1e9));
    let mut base = series("base", &|s| (s.stage[1] - y0) * 1e9);
    base.style = Style::Dashed;
    pos.series.push(base);
    pos.markers = markers;
    Figure {
        title: format!(
            "Simulated push: {} ({:.0} nm moved)",
            r.summary.outcome,
            r.summary.particle_displacement * 1e9
        ),
        panels: vec![force, pos],
        width: 1000,
        panel_height: 420,
    }
}
