//! Scores the analysis on a signature set in memory and prints the confusion matrix and the
//! landmark errors: `cargo run --release -p nanopush-dataset --example score_signatures --
//! SEED N [NOISE_MIN_NN NOISE_MAX_NN] [-v]` (the tuning tool of the analysis; the report seed
//! is scored by the tests). With `SET=DIR` in the environment it scores the first N traces of
//! a set folder written by `nanopush dataset` instead; `-v` prints each misclassified trace
//! and each contact more than 2 samples early.

use nanopush_analysis::{Behaviour, ClassifierParams, Confusion, DetectorParams, EventErrors};
use nanopush_dataset::signatures::{generate, trace_seed};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |k: usize, d: f64| args.get(k).and_then(|a| a.parse().ok()).unwrap_or(d);
    let (seed, n) = (arg(0, 1.0) as u64, arg(1, 400.0) as usize);
    let noise = (arg(2, 0.5) * 1e-9, arg(3, 1.5) * 1e-9);
    let verbose = args.iter().any(|a| a == "-v");
    let detector = DetectorParams::new(3e-9, 5).expect("defaults");
    let mut confusion = Confusion::default();
    let mut errors = EventErrors::new(2);
    let dir = std::env::var("SET").ok();
    for i in 0..n {
        let (record, trace) = match &dir {
            Some(d) => {
                let stem = nanopush_dataset::stem(i);
                let record: nanopush_dataset::Record =
                    nanopush_io::read_json(format!("{d}/{stem}.json"), "a record").expect("record");
                let t =
                    nanopush_io::ForceTrace::read_sim(format!("{d}/{stem}.csv")).expect("trace");
                let p = nanopush_io::PushTrace {
                    stage_y_m: t.position_m,
                    force_measured_n: t.force_n,
                    ..Default::default()
                };
                (record, p)
            }
            None => generate(trace_seed(seed, i), i, noise),
        };
        let params = ClassifierParams {
            detector,
            particle_radius: record.particle_radius_m,
        };
        let a = nanopush_analysis::analyze(&trace.stage_y_m, &trace.force_measured_n, params)
            .expect("a valid trace");
        let truth = Behaviour::from_label(&record.label).expect("label");
        confusion.add_analysis(truth, &a);
        errors.add(&record.events, &a.events);
        if verbose
            && (truth != a.behaviour
                || a.events
                    .contact
                    .map(|c| c.index + 2 < record.events.contact.unwrap_or(0))
                    .unwrap_or(false))
        {
            println!(
                "{i}: {} -> {} ({:.2}) truth {:?} found B {:?} E {:?} D {:?} sigma {:.2} nN | {:?}",
                record.label,
                a.behaviour.as_str(),
                a.confidence,
                record.events,
                a.events.contact.map(|l| l.index),
                a.events.shearing.map(|l| l.index),
                a.events.contact_loss.map(|l| l.index),
                record.force_noise_n * 1e9,
                a.features
            );
        }
    }
    print!("{confusion}{errors}");
}
