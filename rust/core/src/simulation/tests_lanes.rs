//! Runs stepped in lanes ([`crate::simulation::lanes`], through [`advance_batch`]) against the
//! same runs simulated alone: every record, index and status bit for bit.

use crate::batch::{advance_batch, BatchRun};
use crate::controller::callback::CFnLaw;
use crate::controller::dobsmc::LawForm;
use crate::controller::{ControllerSpec, DobSmc, Pid};
use crate::disturbance::Disturbance;
use crate::reference::{RefColumns, RefSample, StageSamples, TimeGrid};
use crate::simulation::chunks::Chunk;
use crate::simulation::lanes::{width, GROUP_STEPS};
use crate::simulation::{simulate, Run, RunConfig, RunOutput, Status};
use crate::trajectory::{PaperPath, PathSamples};
use crate::vessel::{Vessel, VesselParams};
use nalgebra::{Matrix3, Vector3};
use std::sync::atomic::Ordering;

/// The whole reference of `path` on `grid`.
fn reference(path: PaperPath, grid: &TimeGrid) -> Vec<RefSample> {
    (0..grid.n_stages())
        .map(|k| path.sample(grid.stage_time(k)))
        .collect()
}

/// One run of the batch: its configuration and path, and whether it reads the reference as its
/// own columns (else the shared path chunk).
struct Case {
    cfg: RunConfig,
    path: PaperPath,
    columns: bool,
}

fn c3(model: Vessel, k: f64, eps: f64, h: [f64; 3], delta: f64) -> ControllerSpec {
    let h = Matrix3::from_diagonal(&Vector3::from(h));
    let c = DobSmc::new(
        model,
        Vector3::new(k, k + 1.0, k - 0.5),
        Vector3::repeat(eps),
        delta,
        h,
        Vector3::new(0.5, -0.2, 0.0),
        LawForm::Exact,
    )
    .unwrap();
    ControllerSpec::DobSmc(c)
}

/// Runs that differ in everything lanes carry per run, and a few that lanes do not step (PID,
/// the printed form), mixed in.
fn cases(grid: TimeGrid) -> Vec<Case> {
    let paper = Vessel::new(VesselParams::paper(), "vessel").unwrap();
    let cs2 = Vessel::new(VesselParams::cybership2(), "vessel").unwrap();
    let mut out = Vec::new();
    for i in 0..14u32 {
        let f = f64::from(i);
        let path = if i % 5 == 3 {
            PaperPath::Set2
        } else {
            PaperPath::Set1
        };
        let plant = if i % 4 == 1 {
            cs2.clone()
        } else {
            paper.clone()
        };
        // Most runs control the plant they run on; some a model of the other vessel.
        let model = if i % 6 == 5 {
            cs2.clone()
        } else {
            plant.clone()
        };
        let controller = match i {
            4 => ControllerSpec::Pid(Pid::paper()),
            9 => {
                let mut c = DobSmc::paper(model.clone()).unwrap();
                c.form = LawForm::Printed;
                ControllerSpec::DobSmc(c)
            }
            // So strong that the run's state leaves the bound within the first second.
            7 => c3(model.clone(), 10.0, 1e9, [0.1309; 3], 1e-9),
            _ => c3(
                model.clone(),
                8.0 + f,
                60.0 + 7.0 * f,
                [0.1309, 0.12 + 0.01 * f, 0.2],
                0.05 + 0.01 * f,
            ),
        };
        let mut d = Disturbance::paper();
        d.bias *= 1.0 + 0.1 * f;
        let start = path.sample(0.0);
        // A heading off by more than pi (the wrap lane by lane), other offsets small.
        let dpsi = if i == 2 { 3.5 } else { 0.02 * f };
        let eta0 = start.eta + Vector3::new(0.1 * f, -0.05 * f, dpsi);
        let mut cfg = RunConfig::new(
            plant,
            d,
            controller,
            grid,
            eta0,
            Vector3::new(0.2, 0.0, 0.0),
        );
        match i % 3 {
            0 => cfg.record_every = 1,
            1 => cfg.keep_records = false,
            _ => cfg.record_every = 7,
        }
        out.push(Case {
            cfg,
            path,
            columns: i % 7 == 6,
        });
    }
    out
}

/// The runs of `cases` stepped by [`advance_batch`] in chunks of `m` steps, on `threads`.
fn batched(cases: &[Case], grid: &TimeGrid, m: u64, threads: usize) -> Vec<RunOutput> {
    let refs: Vec<Vec<RefSample>> = cases.iter().map(|c| reference(c.path, grid)).collect();
    let flat: Vec<[Vec<f64>; 3]> = refs
        .iter()
        .map(|r| {
            let col = |f: fn(&RefSample) -> Vector3<f64>| -> Vec<f64> {
                r.iter()
                    .flat_map(|s| f(s).iter().copied().collect::<Vec<_>>())
                    .collect()
            };
            [col(|s| s.eta), col(|s| s.eta_dot), col(|s| s.eta_ddot)]
        })
        .collect();
    let mut runs: Vec<Option<Run>> = cases
        .iter()
        .map(|c| Some(Run::new(c.cfg.clone()).unwrap()))
        .collect();
    let total = grid.n_stages();
    let mut first = 0u64;
    while first < total {
        let stop = if first == 0 { 2 * m + 1 } else { first + 2 * m }.min(total);
        let chunks: Vec<Chunk<'_>> = cases
            .iter()
            .enumerate()
            .map(|(i, c)| {
                if c.columns {
                    let (a, b) = (3 * first as usize, 3 * stop as usize);
                    let [e, ed, edd] = &flat[i];
                    Chunk::Columns(RefColumns::new(&e[a..b], &ed[a..b], &edd[a..b]).unwrap())
                } else {
                    Chunk::Path(PathSamples {
                        path: c.path,
                        grid: *grid,
                        first,
                        len: (stop - first) as usize,
                    })
                }
            })
            .collect();
        // The path chunks are shared, as a batch shares them between runs of one trajectory.
        let set1 = chunks
            .iter()
            .position(|c| matches!(c, Chunk::Path(p) if p.path == PaperPath::Set1));
        let mut items: Vec<BatchRun<'_, CFnLaw>> = runs
            .iter_mut()
            .enumerate()
            .map(|(i, r)| {
                let own = &chunks[i];
                let shared = match (own, set1) {
                    (Chunk::Path(p), Some(j)) if p.path == PaperPath::Set1 => &chunks[j],
                    _ => own,
                };
                BatchRun {
                    run: r.take().unwrap(),
                    law: None,
                    samples: shared,
                    failure: None,
                }
            })
            .collect();
        let _ = advance_batch(&mut items, threads, "test", true, |_| true);
        for (slot, item) in runs.iter_mut().zip(items) {
            assert!(item.failure.is_none(), "{:?}", item.failure);
            *slot = Some(item.run);
        }
        first = stop;
    }
    runs.into_iter()
        .map(|r| r.unwrap().finish().unwrap())
        .collect()
}

/// The first thing that differs between two outputs (the whole output is too long to print).
fn difference(a: &RunOutput, b: &RunOutput) -> String {
    let (ra, rb) = (&a.records, &b.records);
    let columns = [
        ("t", &ra.t, &rb.t),
        ("eta", &ra.eta, &rb.eta),
        ("nu", &ra.nu, &rb.nu),
        ("error", &ra.error, &rb.error),
        ("tau", &ra.tau, &rb.tau),
        ("d_hat", &ra.d_hat, &rb.d_hat),
        ("disturbance", &ra.disturbance, &rb.disturbance),
    ];
    for (name, x, y) in columns {
        if let Some(j) = (0..x.len().min(y.len())).find(|&j| x[j].to_bits() != y[j].to_bits()) {
            return format!("{name}[{j}]: {} vs {}", x[j], y[j]);
        }
        if x.len() != y.len() {
            return format!("{name}: {} vs {} values", x.len(), y.len());
        }
    }
    format!(
        "metrics {:?} vs {:?}, status {:?} vs {:?}, steps {} vs {}",
        a.metrics, b.metrics, a.status, b.status, a.steps, b.steps
    )
}

#[test]
fn runs_in_lanes_are_the_runs_alone_bit_for_bit() {
    assert!(width() >= 2);
    // A last, shorter step as well.
    let grid = TimeGrid::new(0.01, 12.003).unwrap();
    let cases = cases(grid);
    let alone: Vec<RunOutput> = cases
        .iter()
        .map(|c| simulate(&c.cfg, &reference(c.path, &grid)).unwrap())
        .collect();
    // The cases are what they claim: one diverges, the others differ from each other.
    assert!(
        matches!(alone[7].status, Status::Diverged { .. }),
        "{:?}",
        alone[7].status
    );
    assert!(alone
        .iter()
        .enumerate()
        .all(|(i, o)| i == 7 || o.status == Status::Ok));
    assert_ne!(alone[0].miac, alone[3].miac);
    for (m, threads) in [(50, 1), (1200, 2), (7, 3)] {
        let before = GROUP_STEPS.load(Ordering::Relaxed);
        let lanes = batched(&cases, &grid, m, threads);
        // Lanes stepped most of the work (11 of the 14 runs qualify).
        let extra = GROUP_STEPS.load(Ordering::Relaxed) - before;
        assert!(
            extra >= 3 * grid.n_steps(),
            "{extra} lane-steps beyond the first lane"
        );
        for (i, (a, b)) in alone.iter().zip(&lanes).enumerate() {
            assert!(
                a == b,
                "run {i}, chunks of {m} steps on {threads} threads: {}",
                difference(a, b)
            );
        }
    }
}

/// A run in lanes reads its reference through its chunk: a run with its own columns equal to
/// the shared path gives the same bits as the runs on the path.
#[test]
fn own_columns_and_the_shared_path_give_the_same_run() {
    let grid = TimeGrid::new(0.02, 3.0).unwrap();
    let paper = Vessel::new(VesselParams::paper(), "vessel").unwrap();
    let cfg = RunConfig::new(
        paper.clone(),
        Disturbance::paper(),
        ControllerSpec::DobSmc(DobSmc::paper(paper).unwrap()),
        grid,
        Vector3::new(30.1, 0.0, 1.6),
        Vector3::zeros(),
    );
    let cases: Vec<Case> = (0..5)
        .map(|i| Case {
            cfg: cfg.clone(),
            path: PaperPath::Set1,
            columns: i % 2 == 1,
        })
        .collect();
    let out = batched(&cases, &grid, 40, 1);
    let alone = simulate(&cfg, &reference(PaperPath::Set1, &grid)).unwrap();
    for o in &out {
        assert!(o == &alone, "{}", difference(o, &alone));
    }
    assert!(alone.records.len() > 100);
    assert!(StageSamples::len(&reference(PaperPath::Set1, &grid)[..]) > 0);
}

// ---- Stepped plants -----------------------------------------------------------------------

use crate::actuator::{Actuator, ForceLimits};
use crate::environment::Current;
use crate::simulation::plant_step::{step_many_until, PlantConfig, PlantStepper, CHUNK_STEPS};

/// Plants that differ in what a lane carries (vessel, disturbance, reset time and so step
/// index, sub-step, bound, actuator), one in a current (stepped alone), one that diverges.
fn plants() -> Vec<PlantStepper> {
    let paper = Vessel::new(VesselParams::paper(), "vessel").unwrap();
    let cs2 = Vessel::new(VesselParams::cybership2(), "vessel").unwrap();
    (0..11u32)
        .map(|i| {
            let f = f64::from(i);
            let vessel = if i % 3 == 1 {
                cs2.clone()
            } else {
                paper.clone()
            };
            let mut d = Disturbance::paper();
            d.bias *= 0.5 + 0.1 * f;
            let dt = if i == 8 { 2e-3 } else { 1e-3 };
            let mut cfg = PlantConfig::new(vessel, d, dt);
            if i % 4 == 2 {
                cfg.actuator = Actuator::Forces(ForceLimits {
                    max: Vector3::new(30.0, 20.0, 10.0),
                    rate: Vector3::repeat(500.0),
                    initial: Vector3::zeros(),
                });
            }
            if i == 5 {
                cfg.environment.current = Some(Current::constant(0.2, 1.0));
            }
            if i == 9 {
                cfg.divergence_bound = 5.0; // left within the first calls
            }
            let mut p = PlantStepper::new(cfg).unwrap();
            let eta = Vector3::new(0.45 * f, -0.2 * f, 0.3 * f - 1.0);
            p.reset(eta, Vector3::new(0.1 * f, 0.0, 0.02), 0.37 * f, None)
                .unwrap();
            p
        })
        .collect()
}

fn force(i: usize, call: usize) -> Vector3<f64> {
    let (i, c) = (i as f64, call as f64);
    Vector3::new(40.0 + 3.0 * i - 5.0 * c, 10.0 * (i - 5.0), 4.0 - c)
}

#[test]
fn plants_in_lanes_are_the_plants_alone_bit_for_bit() {
    let mut alone = plants();
    let mut batch = plants();
    let calls = [1, 7, CHUNK_STEPS + 5, 2, 300];
    for (call, &n) in calls.iter().enumerate() {
        let taus: Vec<Vector3<f64>> = (0..alone.len()).map(|i| force(i, call)).collect();
        for (i, p) in alone.iter_mut().enumerate() {
            if p.status() == &Status::Ok {
                p.step(&taus[i], n).unwrap();
            }
        }
        let active: Vec<bool> = batch.iter().map(|p| p.status() == &Status::Ok).collect();
        let before = GROUP_STEPS.load(Ordering::Relaxed);
        for threads in [1, 2] {
            // Both thread counts from the same start: the second on a copy.
            let mut copy = batch.clone();
            step_many_until(&mut copy, &taus, n, threads, Some(&active), true, || true).unwrap();
            if threads == 2 {
                batch = copy;
            }
        }
        for (i, (a, b)) in alone.iter().zip(&batch).enumerate() {
            let ctx = format!("plant {i}, call {call} of {n} sub-steps");
            assert_eq!(
                a.state().map(f64::to_bits),
                b.state().map(f64::to_bits),
                "{ctx}"
            );
            assert_eq!(a.t().to_bits(), b.t().to_bits(), "{ctx}");
            assert_eq!(a.status(), b.status(), "{ctx}");
            assert_eq!(a.steps_taken(), b.steps_taken(), "{ctx}");
            assert_eq!(a.applied(), b.applied(), "{ctx}");
        }
        if n > 1 {
            let extra = GROUP_STEPS.load(Ordering::Relaxed) - before;
            assert!(extra > 0, "no plant was stepped in lanes in call {call}");
        }
    }
    assert!(matches!(alone[9].status(), Status::Diverged { .. }));
    assert!(alone
        .iter()
        .enumerate()
        .all(|(i, p)| i == 9 || p.status() == &Status::Ok));
}
