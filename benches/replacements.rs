//! The measurements behind two library replacements (BENCHMARKS.md, "Libraries instead of
//! hand-written code"): `cargo bench -p usvcore-core --bench replacements [-- ROUNDS [RUNS]]`.
//!
//! - rng: 100,000 standard normals and 100,000 uniforms from the core's [`Rng`]
//!   (`rand_xoshiro` + `rand_distr`'s ziggurat) against the hand-written xoshiro256** with a
//!   Box-Muller normal that it replaced (kept below as the peer).
//! - pool: RUNS (default 8) runs of C3 on a line (2 s, 2,000 steps each) through
//!   [`for_each_parallel`] (rayon; one thread: on the calling thread) against the hand-written
//!   pool of scoped threads it replaced (kept below), at 1 and 2 threads.
//!
//! The machine is shared and noisy, so the variants are timed in interleaved rounds (each
//! round times every variant once, in an order that rotates) and the minimum and the median
//! over the rounds are printed, with the ratios new / old.

use nalgebra::Vector3;
use std::hint::black_box;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use usvcore_core::batch::{for_each_parallel, DEFAULT_TICK};
use usvcore_core::controller::{ControllerSpec, DobSmc};
use usvcore_core::disturbance::Disturbance;
use usvcore_core::reference::{RefSample, TimeGrid};
use usvcore_core::rng::Rng;
use usvcore_core::simulation::{simulate, RunConfig, RunOutput};
use usvcore_core::vessel::{Vessel, VesselParams};

// -- the replaced generator: xoshiro256** seeded by splitmix64, Box-Muller normals --------------

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

struct OldRng {
    s: [u64; 4],
    spare: Option<f64>,
}

impl OldRng {
    fn new(seed: u64) -> Self {
        let mut sm = seed;
        let s = [0; 4].map(|_: u64| splitmix64(&mut sm));
        Self { s, spare: None }
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    #[inline]
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    #[inline]
    fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let radius = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(radius * s);
        radius * c
    }
}

// -- the replaced pool: scoped threads taking items from a locked iterator ----------------------

fn old_for_each_parallel<T, W, M>(
    items: &mut [T],
    threads: usize,
    cancel: &AtomicBool,
    tick: Duration,
    work: W,
    mut monitor: M,
) -> usize
where
    T: Send,
    W: Fn(&mut T) + Sync,
    M: FnMut() -> bool,
{
    let threads = threads.clamp(1, items.len().max(1));
    let queue = Mutex::new(items.iter_mut());
    let done = AtomicUsize::new(0);
    let running = AtomicUsize::new(threads);
    let caller = std::thread::current();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    if cancel.load(Ordering::Relaxed) {
                        break;
                    }
                    let next = queue.lock().unwrap_or_else(|e| e.into_inner()).next();
                    let Some(item) = next else { break };
                    work(item);
                    done.fetch_add(1, Ordering::Relaxed);
                }
                running.fetch_sub(1, Ordering::Release);
                caller.unpark();
            });
        }
        while running.load(Ordering::Acquire) > 0 {
            std::thread::park_timeout(tick);
            if running.load(Ordering::Acquire) > 0 && !cancel.load(Ordering::Relaxed) && !monitor()
            {
                cancel.store(true, Ordering::Relaxed);
            }
        }
    });
    done.into_inner()
}

fn line(t: f64) -> RefSample {
    RefSample {
        eta: Vector3::new(30.0, 3.0 * t, std::f64::consts::FRAC_PI_2),
        eta_dot: Vector3::new(0.0, 3.0, 0.0),
        eta_ddot: Vector3::zeros(),
    }
}

fn jobs(runs: u32) -> (Vec<RunConfig>, Vec<RefSample>) {
    let plant = Vessel::new(VesselParams::paper(), "vessel").expect("paper vessel");
    let grid = TimeGrid::new(1e-3, 2.0).expect("grid");
    let reference: Vec<RefSample> = grid.stage_times().into_iter().map(line).collect();
    let cfgs = (0..runs)
        .map(|i| {
            let mut c = DobSmc::paper(plant.clone()).expect("paper C3");
            c.k = Vector3::repeat(5.0 + f64::from(i));
            let mut cfg = RunConfig::new(
                plant.clone(),
                Disturbance::paper(),
                ControllerSpec::DobSmc(c),
                grid,
                Vector3::new(30.0, 0.0, std::f64::consts::FRAC_PI_2),
                Vector3::new(3.0, 0.0, 0.0),
            );
            cfg.record_every = u64::MAX;
            cfg
        })
        .collect();
    (cfgs, reference)
}

type Slot<'a> = (&'a RunConfig, Option<RunOutput>);

fn pool_once(
    cfgs: &[RunConfig],
    reference: &[RefSample],
    threads: usize,
    rayon_pool: bool,
) -> usize {
    let mut slots: Vec<Slot<'_>> = cfgs.iter().map(|c| (c, None)).collect();
    let cancel = AtomicBool::new(false);
    let work = |slot: &mut Slot<'_>| slot.1 = simulate(slot.0, reference).ok();
    let n = if rayon_pool {
        for_each_parallel(&mut slots, threads, &cancel, DEFAULT_TICK, work, || true)
    } else {
        old_for_each_parallel(&mut slots, threads, &cancel, DEFAULT_TICK, work, || true)
    };
    assert!(slots.iter().all(|s| s.1.is_some()));
    n
}

fn main() {
    // Arguments after `--`: rounds, then runs per pool call (criterion's `--bench` is skipped).
    let numbers: Vec<u32> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let rounds = numbers.first().map_or(15, |&r| r as usize);
    let runs = numbers.get(1).copied().unwrap_or(8);
    let (cfgs, reference) = jobs(runs);
    let n = 100_000;
    type Variant<'a> = (&'static str, Box<dyn FnMut() + 'a>);
    let mut variants: Vec<Variant<'_>> = Vec::new();
    let mut r = Rng::new(1);
    variants.push((
        "normal x1e5, rand_distr ziggurat",
        Box::new(move || {
            black_box((0..n).map(|_| r.normal()).sum::<f64>());
        }),
    ));
    let mut r = OldRng::new(1);
    variants.push((
        "normal x1e5, hand Box-Muller",
        Box::new(move || {
            black_box((0..n).map(|_| r.normal()).sum::<f64>());
        }),
    ));
    let mut r = Rng::new(1);
    variants.push((
        "uniform x1e5, rand_xoshiro",
        Box::new(move || {
            black_box((0..n).map(|_| r.uniform()).sum::<f64>());
        }),
    ));
    let mut r = OldRng::new(1);
    variants.push((
        "uniform x1e5, hand xoshiro",
        Box::new(move || {
            black_box((0..n).map(|_| r.uniform()).sum::<f64>());
        }),
    ));
    for threads in [1usize, 2] {
        let (c, r) = (&cfgs, &reference);
        variants.push((
            if threads == 1 {
                "pool, 1 thread, rayon"
            } else {
                "pool, 2 threads, rayon"
            },
            Box::new(move || {
                black_box(pool_once(c, r, threads, true));
            }),
        ));
        variants.push((
            if threads == 1 {
                "pool, 1 thread, hand"
            } else {
                "pool, 2 threads, hand"
            },
            Box::new(move || {
                black_box(pool_once(c, r, threads, false));
            }),
        ));
    }
    let k = variants.len();
    let mut times = vec![Vec::with_capacity(rounds); k];
    for v in variants.iter_mut() {
        (v.1)(); // warm-up
    }
    for round in 0..rounds {
        for j in 0..k {
            let i = (j + round) % k;
            let start = Instant::now();
            (variants[i].1)();
            times[i].push(start.elapsed().as_secs_f64());
        }
    }
    let stats: Vec<(f64, f64)> = times
        .iter_mut()
        .map(|t| {
            t.sort_by(f64::total_cmp);
            (t[0], t[t.len() / 2])
        })
        .collect();
    println!("{rounds} interleaved rounds, {runs} runs of 2,000 steps per pool call");
    println!("| variant | min (ms) | median (ms) |");
    println!("|---|---|---|");
    for (v, (min, med)) in variants.iter().zip(&stats) {
        println!("| {} | {:.3} | {:.3} |", v.0, min * 1e3, med * 1e3);
    }
    println!("\nratios new / old (min, median):");
    for pair in (0..k).step_by(2) {
        let (a, b) = (stats[pair], stats[pair + 1]);
        println!("  {}: {:.3}, {:.3}", variants[pair].0, a.0 / b.0, a.1 / b.1);
    }
    let s1 = (stats[5].0 / stats[7].0, stats[4].0 / stats[6].0);
    println!(
        "2-thread scaling (min, 1 thread / 2 threads): hand {:.2}, rayon {:.2}",
        s1.0, s1.1
    );
}
