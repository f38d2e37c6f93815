//! `nanopush figures`: the seed's parameter studies (Figs. 16–20), each defined by a file in
//! `scenarios/figures/` (a `[figure]` table with the swept parameter and a `[scenario]` table
//! of overrides), run as a sweep and drawn as tip lag and contact angle against the parameter.

use super::sweep::{SweepRun, run_grid_with};
use anyhow::Context;
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The figure definitions shipped with nanopush (the files of `scenarios/figures/`).
pub const FIGURES: [(&str, &str); 4] = [
    (
        "fig16_tilt",
        include_str!("../../../../scenarios/figures/fig16_tilt.toml"),
    ),
    (
        "fig17_initial_angle",
        include_str!("../../../../scenarios/figures/fig17_initial_angle.toml"),
    ),
    (
        "fig19_friction",
        include_str!("../../../../scenarios/figures/fig19_friction.toml"),
    ),
    (
        "fig20_radius",
        include_str!("../../../../scenarios/figures/fig20_radius.toml"),
    ),
];

/// Arguments of `nanopush figures`.
#[derive(Args, Debug)]
pub struct FiguresArgs {
    /// Output folder; each figure gets a subfolder with results.csv, sweep.json and its plots.
    #[arg(long, default_value = "docs/figures")]
    pub out: PathBuf,
    /// Run only the named figure(s), e.g. `fig16_tilt`.
    #[arg(long)]
    pub only: Vec<String>,
    /// Hide the progress bars.
    #[arg(long)]
    pub no_progress: bool,
}

/// A parsed figure file.
pub struct FigureDef {
    /// Title.
    pub title: String,
    /// The `--param` argument.
    pub param: String,
    /// The `[scenario]` table as TOML text.
    pub scenario: String,
}

/// Parses a figure file.
pub fn parse(name: &str, text: &str) -> anyhow::Result<FigureDef> {
    let mut table: toml::Table = text.parse().with_context(|| format!("figure `{name}`"))?;
    let figure = table
        .remove("figure")
        .and_then(|v| v.as_table().cloned())
        .with_context(|| format!("figure `{name}`: missing [figure] table"))?;
    let get = |k: &str| {
        figure
            .get(k)
            .and_then(|v| v.as_str())
            .map(str::to_string)
            .with_context(|| format!("figure `{name}`: [figure] needs a string `{k}`"))
    };
    let scenario = match table.remove("scenario") {
        Some(toml::Value::Table(t)) => toml::to_string(&t)?,
        Some(_) => anyhow::bail!("figure `{name}`: [scenario] must be a table"),
        None => String::new(),
    };
    Ok(FigureDef {
        title: get("title")?,
        param: get("param")?,
        scenario,
    })
}

/// Runs `nanopush figures`.
pub fn run(args: &FiguresArgs) -> anyhow::Result<ExitCode> {
    for only in &args.only {
        if !FIGURES.iter().any(|(n, _)| n == only) {
            let names: Vec<&str> = FIGURES.iter().map(|(n, _)| *n).collect();
            anyhow::bail!(
                "--only {only}: no such figure; allowed: {}",
                names.join(", ")
            );
        }
    }
    for (name, text) in FIGURES {
        if !args.only.is_empty() && !args.only.iter().any(|o| o == name) {
            continue;
        }
        let def = parse(name, text)?;
        let dir = args.out.join(name);
        run_one(&def, &dir, !args.no_progress)?;
        println!("{name}: {} -> {}", def.title, dir.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn run_one(def: &FigureDef, dir: &Path, progress: bool) -> anyhow::Result<()> {
    let run = SweepRun {
        scenario: Default::default(),
        params: vec![def.param.clone()],
        out: Some(dir.to_path_buf()),
        shard: None,
        no_progress: !progress,
        // the figures' folders are this command's own (committed under docs/figures)
        force: true,
    };
    run_grid_with(&run, Some(&def.scenario), Some(&def.title))?;
    Ok(())
}
