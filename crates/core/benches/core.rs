//! Criterion benchmarks of the simulator core: one RHS evaluation per closure and
//! protocol kind, whole runs (no output) per integrator, and a run with sensitivities
//! against the runs of central differences (issue 23).
//!
//! `cargo bench -p sedof-core --bench core -- --warm-up-time 1 --measurement-time 3`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use sedof_core::integrate::{run, Control, NullSink};
use sedof_core::problem::Problem;
use sedof_core::scenario::{set, Method, Scenario};
use std::hint::black_box;

const TETANUS: &str = include_str!("../../../bench/scenarios/tetanus-1s.json");
const QUICK_RELEASE: &str = include_str!("../../../bench/scenarios/quick-release-1s.json");
const CYCLES_100: &str = include_str!("../../../bench/scenarios/cycles-100s.json");

fn problem(text: &str, sets: &[&str]) -> Problem {
    let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
    for s in sets {
        set::apply(&mut v, s).unwrap();
    }
    Problem::new(&Scenario::from_value(&v).unwrap()).unwrap()
}

fn rhs(c: &mut Criterion) {
    let mut g = c.benchmark_group("rhs");
    let protocols = [
        ("kinematic", r#"{"type": "isovelocity", "length": 0.06, "start": 0.0, "velocity": -0.03}"#, 0.0),
        ("force_clamp", r#"{"type": "isotonic", "length": 0.06, "release": 0.1, "force": 10.0}"#, 0.1),
        ("inertial", r#"{"type": "inertial", "length": 0.06, "release": 0.1, "mass": 2.0}"#, 0.1),
    ];
    for closure in ["equilibrium", "gearing"] {
        for (kind, protocol, release) in protocols {
            let closure_json = match closure {
                "gearing" => r#"{"type": "gearing", "kappa": 0.2}"#.to_string(),
                _ => r#"{"type": "equilibrium"}"#.to_string(),
            };
            let p =
                problem(QUICK_RELEASE, &[&format!("protocol={protocol}"), &format!("muscle.closure={closure_json}")]);
            let (ph0, y0) = p.initial();
            let (mut y, mut events) = (Vec::new(), Vec::new());
            let ph = p.transition(&ph0, release, y0, &mut y, &mut events);
            let mut dy = vec![0.0; y.len()];
            g.bench_function(BenchmarkId::new(closure, kind), |b| {
                b.iter(|| {
                    p.rhs(black_box(&ph), black_box(release + 1e-3), black_box(&y), &mut dy);
                    black_box(dy[0])
                })
            });
        }
    }
    g.finish();
}

fn runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("run_1s_no_output");
    for (name, text) in [("tetanus", TETANUS), ("quick_release", QUICK_RELEASE)] {
        for m in Method::ALL {
            let p = problem(text, &[&format!("solver.method=\"{}\"", m.name())]);
            g.bench_function(BenchmarkId::new(name, m.name()), |b| {
                b.iter(|| {
                    let r = run(&p, &mut NullSink, &Control::default());
                    assert!(r.outcome.is_ok());
                    black_box(r.stats.steps)
                })
            });
        }
    }
    g.finish();
    let mut g = c.benchmark_group("run_100s_no_output");
    g.sample_size(10);
    let p = problem(CYCLES_100, &[]);
    g.bench_function("cycles_100s", |b| b.iter(|| black_box(run(&p, &mut NullSink, &Control::default()).stats.steps)));
    g.finish();
}

/// Issue 23: one run with the sensitivities of five parameters against the ten runs of
/// their central differences (and one plain run), on an afterloaded concentric release.
fn sensitivities(c: &mut Criterion) {
    let text = include_str!("../../../scenarios/guenther2007/concentric-400.json");
    let sc = Scenario::from_json(text).unwrap();
    let p = Problem::new(&sc).unwrap();
    let paths = [
        "muscle.f_ae_max",
        "muscle.d_pde_max",
        "muscle.r_pde",
        "activation_dynamics.tau_act",
        "muscle.serial.stiffness",
    ];
    let mut g = c.benchmark_group("sensitivity");
    g.bench_function("plain_run", |b| b.iter(|| black_box(run(&p, &mut NullSink, &Control::default()).samples)));
    g.bench_function("sensitivity_run_5", |b| {
        b.iter(|| black_box(sedof_core::sensitivity::run(&sc, &paths, &Control::default()).unwrap().steps))
    });
    g.bench_function("fd_runs_10", |b| {
        b.iter(|| {
            for _ in 0..10 {
                let p = Problem::new(&sc).unwrap();
                black_box(run(&p, &mut NullSink, &Control::default()).samples);
            }
        })
    });
    g.finish();
}

criterion_group!(benches, rhs, runs, sensitivities);
criterion_main!(benches);
