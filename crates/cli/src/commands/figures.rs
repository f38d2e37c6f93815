//! `nanopush figures`: the seed's parameter studies (Figs. 16–20), each defined by a file in
//! `scenarios/figures/` (a `[figure]` table with the swept parameter and a `[scenario]` table
//! of overrides), run as a sweep and drawn as tip lag and contact angle against the parameter.

use clap::Args;
use nanopush_jobs::sweep::{FIGURES, run_figure};
use std::path::PathBuf;
use std::process::ExitCode;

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
    for (name, _) in FIGURES {
        if !args.only.is_empty() && !args.only.iter().any(|o| o == name) {
            continue;
        }
        let dir = args.out.join(name);
        let def = run_figure(name, &dir, !args.no_progress)?;
        println!("{name}: {} -> {}", def.title, dir.display());
    }
    Ok(ExitCode::SUCCESS)
}
