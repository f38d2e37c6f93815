//! Wall time of one whole pushing task on the simulated AFM (target: under 2 s per particle):
//! park, image, detect, plan, push 0.87 µm with retries, re-park, re-image, on the default
//! scenario, with the amplitude–distance lookup computed once before measuring (it belongs to
//! the set-up, not to the task; `AmplitudeLookup::from_setup`).
//!
//! Run with `cargo bench -p nanopush-simafm --bench task`. Before measuring, each case runs once
//! and prints its outcome, retries and the simulated instrument time the task would take on a
//! real AFM (`instrument_time_s`) to stderr.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use nanopush_controller::task::ParticleSelector;
use nanopush_imaging::scan::AmplitudeLookup;
use nanopush_physics::params::Strategy;
use nanopush_simafm::harness::{TaskSpec, run_simulated_task_with};

fn task(c: &mut Criterion) {
    let setup = nanopush_scenario::defaults();
    let t0 = Instant::now();
    let lookup = AmplitudeLookup::from_setup(&setup).expect("lookup");
    eprintln!(
        "work lookup: {:.2} s (once per set-up)",
        t0.elapsed().as_secs_f64()
    );
    let p = &setup.sample.particles[0];
    let mut group = c.benchmark_group("task");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    for (name, strategy) in [("height", Strategy::Height), ("force", Strategy::Force)] {
        let spec = TaskSpec {
            particle: ParticleSelector::Position([p.x, p.y]),
            target: [p.x, p.y + 0.87e-6],
            strategy,
        };
        let once = run_simulated_task_with(&setup, &spec, 11, Some(&lookup)).expect("task runs");
        eprintln!(
            "work {name}: {:?}, {} retries, true error {:.1} nm, instrument time {:.1} s",
            once.report.outcome,
            once.report.retries,
            once.true_error_m * 1e9,
            once.report.instrument_time_s
        );
        group.bench_function(name, |b| {
            b.iter(|| {
                black_box(run_simulated_task_with(
                    black_box(&setup),
                    &spec,
                    11,
                    Some(&lookup),
                ))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, task);
criterion_main!(benches);
