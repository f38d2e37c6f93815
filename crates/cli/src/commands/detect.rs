//! `nanopush detect`: particles in a height image (Gwyddion `.gwy` or `.gsf`), in the image's
//! physical coordinates, as a list or JSON, drawn over the image on request.

use clap::{Args, ValueEnum};
use nanopush_image::{CentreMethod, DetectOptions, HeightMap, Segmentation, Tip};
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;

/// Grain segmentation.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SegArg {
    /// Connected grains split at saddles deeper than 2·σ (touching particles of any size).
    Prominence,
    /// Threshold and 8-connected components.
    Threshold,
    /// Watershed inside the threshold mask (splits touching particles).
    Watershed,
}

/// Sub-pixel centre method.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum CentreArg {
    /// Least-squares spherical cap on the top of each grain.
    CapFit,
    /// Height-weighted centroid.
    Centroid,
}

/// Arguments of `nanopush detect`.
#[derive(Args, Debug)]
pub struct DetectArgs {
    /// Height image: `.gwy` (Gwyddion native) or `.gsf` (Gwyddion Simple Field); heights in m.
    pub file: PathBuf,
    /// Channel index (0-based) or title of a multi-channel `.gwy`: detect in that channel
    /// alone. Default: the height (topography) channel, its trace and retrace combined when
    /// the file holds both scan directions.
    #[arg(long)]
    pub channel: Option<String>,
    /// Print `{"particles": [...]}` as JSON (SI: m).
    #[arg(long)]
    pub json: bool,
    /// Draw the detections over the image into a PNG.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    /// Segmentation.
    #[arg(long, value_enum, default_value = "prominence")]
    pub segmentation: SegArg,
    /// Centre method.
    #[arg(long, value_enum, default_value = "cap-fit")]
    pub centre: CentreArg,
    /// Smallest particle radius kept, m (particles 3 pixels across are always kept).
    #[arg(long, default_value = "50e-9", allow_hyphen_values = true)]
    pub min_radius: f64,
    /// Known tip apex radius, m (0 < r ≤ 10 µm): each particle's lateral size is then also
    /// measured on the image eroded by this tip (Villarrubia), reported as its corrected
    /// diameter.
    #[arg(long, allow_hyphen_values = true)]
    pub tip_radius: Option<f64>,
    /// Known tip cone half-angle, degrees, 0 ≤ α < 90 (with --tip-radius; default 20).
    #[arg(long, requires = "tip_radius", allow_hyphen_values = true)]
    pub tip_angle_deg: Option<f64>,
    /// Skip the removal of scan-line offsets (the image has none; detection still takes its
    /// own background plane and local background).
    #[arg(long)]
    pub no_level: bool,
}

#[derive(Serialize)]
struct Found {
    /// Centre x, m (Gwyddion convention: pixel (i, j) centre at xoff + (j + 0.5)·xreal/xres).
    x_m: f64,
    /// Centre y, m.
    y_m: f64,
    /// Radius from the apparent height (h/2), m.
    radius_m: f64,
    /// Apparent height above the levelled background, m.
    height_m: f64,
    /// Grain area, pixels.
    area_px: usize,
    /// Whether the grain touches the image border.
    touches_border: bool,
    /// Apparent lateral diameter at half height, m (broadened by the tip).
    apparent_diameter_m: f64,
    /// The lateral diameter on the image eroded by the known tip, m (null without --tip-radius).
    corrected_diameter_m: Option<f64>,
}

/// The tip of `--tip-radius` and `--tip-angle-deg`, checked: a finite radius in (0, 10 µm] and a
/// half-angle in [0°, 90°).
fn tip_option(args: &DetectArgs) -> anyhow::Result<Option<Tip>> {
    if !(args.min_radius.is_finite() && args.min_radius >= 0.0) {
        anyhow::bail!(
            "--min-radius {}: allowed a finite radius >= 0 m, e.g. 50e-9",
            args.min_radius
        );
    }
    let Some(radius) = args.tip_radius else {
        return Ok(None);
    };
    if !(radius.is_finite() && radius > 0.0 && radius <= 10e-6) {
        anyhow::bail!(
            "--tip-radius {radius}: allowed a tip apex radius in (0, 1e-5] m, e.g. 20e-9"
        );
    }
    let angle = args.tip_angle_deg.unwrap_or(20.0);
    if !(angle.is_finite() && (0.0..90.0).contains(&angle)) {
        anyhow::bail!("--tip-angle-deg {angle}: allowed a cone half-angle in [0, 90) degrees");
    }
    Ok(Some(Tip {
        radius,
        cone_half_angle: angle.to_radians(),
    }))
}

/// Runs `nanopush detect`.
pub fn run(args: &DetectArgs) -> anyhow::Result<ExitCode> {
    let tip = tip_option(args)?;
    let channels = nanopush_io::height_channels(
        nanopush_io::read_height_maps(&args.file)?,
        args.channel.as_deref(),
    )
    .map_err(|e| anyhow::anyhow!("{}: --channel: {e}", args.file.display()))?;
    let title = channels.titles().join(" + ");
    let prepare = |m: &HeightMap| {
        if args.no_level {
            m.clone()
        } else {
            nanopush_image::remove_line_offsets(m)
        }
    };
    let trace = prepare(&channels.trace.1);
    let retrace = channels.retrace.as_ref().map(|r| prepare(&r.1));
    let options = DetectOptions {
        segmentation: match args.segmentation {
            SegArg::Prominence => Segmentation::Prominence,
            SegArg::Threshold => Segmentation::Threshold,
            SegArg::Watershed => Segmentation::Watershed,
        },
        centre: match args.centre {
            CentreArg::CapFit => CentreMethod::CapFit,
            CentreArg::Centroid => CentreMethod::Centroid,
        },
        min_radius: args.min_radius,
        tip,
        ..DetectOptions::default()
    };
    let particles = nanopush_image::detect_scan(&trace, retrace.as_ref(), &options);
    let map = nanopush_image::level_plane(&trace);
    let found: Vec<Found> = particles
        .iter()
        .map(|p| Found {
            x_m: p.x,
            y_m: p.y,
            radius_m: p.radius,
            height_m: p.height,
            area_px: p.area_px,
            touches_border: p.touches_border,
            apparent_diameter_m: p.apparent_diameter,
            corrected_diameter_m: p.corrected_diameter,
        })
        .collect();
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "file": args.file.display().to_string(),
                "channel": title,
                "channels": channels.titles(),
                "xres": map.xres,
                "yres": map.yres,
                "xreal_m": map.xreal,
                "yreal_m": map.yreal,
                "particles": found,
            }))?
        );
    } else {
        println!(
            "{}: channel `{title}`, {}×{} px over {:.3}×{:.3} µm: {}",
            args.file.display(),
            map.xres,
            map.yres,
            map.xreal * 1e6,
            map.yreal * 1e6,
            super::counted(found.len(), "particle")
        );
        let corrected = tip.is_some();
        println!(
            "  {:>10} {:>10} {:>10} {:>10} {:>8} {:>11}{}",
            "x (µm)",
            "y (µm)",
            "R (nm)",
            "h (nm)",
            "area px",
            "D app (nm)",
            if corrected { "  D tip-corr (nm)" } else { "" }
        );
        for p in &found {
            let d_corr = match p.corrected_diameter_m {
                Some(d) if corrected => format!("  {:>15.1}", d * 1e9),
                _ => String::new(),
            };
            println!(
                "  {:>10.4} {:>10.4} {:>10.2} {:>10.2} {:>8} {:>11.1}{}{}",
                p.x_m * 1e6,
                p.y_m * 1e6,
                p.radius_m * 1e9,
                p.height_m * 1e9,
                p.area_px,
                p.apparent_diameter_m * 1e9,
                d_corr,
                if p.touches_border { "  (border)" } else { "" }
            );
        }
    }
    if let Some(path) = &args.plot {
        let circles: Vec<_> = found.iter().map(|p| (p.x_m, p.y_m, p.radius_m)).collect();
        let fig = nanopush_plot::MapFigure {
            scale_bar: None,
            ..nanopush_plot::MapFigure::from_height_map(
                &map,
                format!("{} — {}", title, super::counted(found.len(), "particle")),
                &circles,
            )
        };
        fig.save_png(path)?;
        if !args.json {
            println!("wrote {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
