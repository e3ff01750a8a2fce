//! Many runs across threads.
//!
//! [`for_each_parallel`] hands the items of a slice to `threads` worker threads of a rayon pool
//! (work stealing, one item per task, so long and short runs balance), while the calling thread
//! only watches: every `tick` it calls `monitor`, which reports progress and may stop the batch
//! (the Python binding checks for Ctrl-C there). A stopped batch finishes the items being worked
//! on and leaves the rest untouched. [`advance_batch`] steps each of many resumable runs through
//! a chunk with it (the binding's `advance_many`); [`simulate_many`] is the same for whole runs.
//!
//! Each item is worked on by exactly one thread with the same code as a serial run, so results
//! do not depend on the number of threads.
//!
//! Why rayon (BENCHMARKS.md, "Thread pool"; `cargo bench -p usvcore-core --bench replacements`):
//! it replaced a hand-written pool of scoped threads around a locked iterator. Timed against
//! that pool in the same runs, the time at 1 and 2 threads is equal within the machine's noise
//! (ratios 0.66 to 1.16 across minima and medians), 2 threads scale about as that pool's do
//! (1.72 against 1.86 and 2.13 against 2.29, from the minima of two runs at load 7 and 12), and
//! Ctrl-C stops a Python batch in 29 ms (median; the target is 0.3 s): the cancel flag is
//! checked before each item, and each item is one chunk of one run. The pools are kept between
//! calls (building one per call cost up to 1.8x in that bench), one per thread count.

use crate::controller::callback::LawCallback;
use crate::error::{CoreError, CoreResult};
use crate::reference::{RefSample, StageSamples};
use crate::simulation::chunks::Chunk;
use crate::simulation::lanes::{self, LaneKey, LaneRun};
use crate::simulation::{simulate, Run, RunConfig, RunOutput};
use crate::user_law::{self, UserLaw};
use rayon::prelude::*;
use rayon::{ThreadPool, ThreadPoolBuilder};
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often the calling thread wakes to run the monitor.
pub const DEFAULT_TICK: Duration = Duration::from_millis(20);

/// The pool of `threads` workers, built on first use and kept (a batch steps its runs one chunk
/// at a time, so it calls [`for_each_parallel`] many times); None if the system refuses threads.
fn pool(threads: usize) -> Option<Arc<ThreadPool>> {
    static POOLS: Mutex<Vec<(usize, Arc<ThreadPool>)>> = Mutex::new(Vec::new());
    // A poisoned lock only means a thread panicked while holding it; the list is still valid.
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == threads) {
        return Some(Arc::clone(p));
    }
    let p = Arc::new(ThreadPoolBuilder::new().num_threads(threads).build().ok()?);
    pools.push((threads, Arc::clone(&p)));
    Some(p)
}

/// Apply `work` to every item on `threads` worker threads (at least one).
///
/// `monitor` runs on the calling thread every `tick` while the workers run (with one thread the
/// items run on the calling thread, and `monitor` between them once a tick has passed);
/// returning `false` stops the batch (items not yet started are skipped). Setting `cancel` from
/// elsewhere does the same. Returns the number of items worked on.
pub fn for_each_parallel<T, W, M>(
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
    let done = AtomicUsize::new(0);
    let finished = AtomicBool::new(false);
    let caller = std::thread::current();
    let run = |items: &mut [T]| {
        items.par_iter_mut().with_max_len(1).for_each(|item| {
            if !cancel.load(Ordering::Relaxed) {
                work(item);
                done.fetch_add(1, Ordering::Relaxed);
            }
        });
        finished.store(true, Ordering::Release);
        caller.unpark();
    };
    match (threads > 1).then(|| pool(threads)).flatten() {
        Some(pool) => pool.in_place_scope(|s| {
            s.spawn(|_| run(items));
            while !finished.load(Ordering::Acquire) {
                std::thread::park_timeout(tick);
                if !finished.load(Ordering::Acquire)
                    && !cancel.load(Ordering::Relaxed)
                    && !monitor()
                {
                    cancel.store(true, Ordering::Relaxed);
                }
            }
        }),
        // One thread (or none to be had from the system): the items on the calling thread, the
        // monitor between them once a tick has passed. Callers that each ask for one thread at
        // the same time (a sweep's chunks on threads) so run in parallel, not queued on one
        // shared worker.
        None => {
            let mut last = Instant::now();
            for item in items.iter_mut() {
                if cancel.load(Ordering::Relaxed) {
                    break;
                }
                if last.elapsed() >= tick {
                    last = Instant::now();
                    if !monitor() {
                        cancel.store(true, Ordering::Relaxed);
                        break;
                    }
                }
                work(item);
                done.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
    done.into_inner()
}

/// One run's share of a batch call ([`advance_batch`]).
pub struct BatchRun<'a, P> {
    pub run: Run,
    /// The user's law driving the run in place of its controller, if any.
    pub law: Option<UserLaw<P>>,
    /// The run's chunk of reference.
    pub samples: &'a Chunk<'a>,
    /// Why the run stopped in this call: its error, its law's failure ([`CoreError::Law`]) or a
    /// panic ([`CoreError::Internal`]); `None`: it can go on.
    pub failure: Option<CoreError>,
}

/// Step every run of `items` through its chunk, on `threads` threads ([`for_each_parallel`]),
/// each exactly as a serial run; a panic in one run is caught and becomes its failure, an
/// internal error naming `what` (the caller's entry point). `monitor(steps)` runs on the
/// calling thread every [`DEFAULT_TICK`] with the steps taken so far in this call, and may stop
/// the batch by returning `false` (runs not yet started are left as they were). Returns the
/// steps taken.
///
/// Runs of the paper's loop with C3 that share a [`LaneKey`] are stepped in groups of
/// [`lanes::width`], one run per SIMD lane ([`crate::simulation::lanes`]; the same bits); a
/// group is one item for the threads, and a panic in it is the failure of each of its runs.
/// With `in_lanes` false every run is stepped alone.
pub fn advance_batch<P: LawCallback + Send>(
    items: &mut [BatchRun<'_, P>],
    threads: usize,
    what: &str,
    in_lanes: bool,
    mut monitor: impl FnMut(u64) -> bool,
) -> u64 {
    let steps = AtomicU64::new(0);
    let cancel = AtomicBool::new(false);
    let width = if in_lanes { lanes::width() } else { 1 };
    let mut work = group_for_lanes(items, width);
    let step_one = |item: &mut BatchRun<'_, P>| {
        let before = item.run.steps_taken();
        let (run, law, samples) = (&mut item.run, item.law.as_ref(), item.samples);
        item.failure = match catch_unwind(AssertUnwindSafe(|| user_law::advance(run, law, samples)))
        {
            Ok(advanced) => advanced.err(),
            Err(_) => Some(CoreError::Internal { what: what.into() }),
        };
        steps.fetch_add(item.run.steps_taken() - before, Ordering::Relaxed);
    };
    let step_work = |w: &mut Work<&mut BatchRun<'_, P>>| match w {
        Work::One(item) => step_one(item),
        Work::Lanes(group) => {
            let before: u64 = group.iter().map(|it| it.run.steps_taken()).sum();
            if catch_unwind(AssertUnwindSafe(|| step_lanes(group))).is_err() {
                for item in group.iter_mut() {
                    item.failure = Some(CoreError::Internal { what: what.into() });
                }
            }
            let after: u64 = group.iter().map(|it| it.run.steps_taken()).sum();
            steps.fetch_add(after - before, Ordering::Relaxed);
        }
    };
    let monitor = || monitor(steps.load(Ordering::Relaxed));
    for_each_parallel(
        &mut work,
        threads,
        &cancel,
        DEFAULT_TICK,
        step_work,
        monitor,
    );
    steps.into_inner()
}

/// One item for the threads of a batch ([`advance_batch`], the step API's
/// [`crate::simulation::plant_step::step_many`]): a run or plant alone, or a group stepped in
/// lanes.
pub(crate) enum Work<T> {
    One(T),
    Lanes(Vec<T>),
}

impl<T> Work<T> {
    /// `group` as work: in lanes if it has two members or more, none if it is empty.
    pub(crate) fn of_group(mut group: Vec<T>) -> Option<Self> {
        match group.len() {
            0 => None,
            1 => group.pop().map(Self::One),
            _ => Some(Self::Lanes(group)),
        }
    }
}

/// `items` as work for the threads: runs without a user law that share a [`LaneKey`] in groups
/// of `width` (runs that share their reference next to each other, so that a group reads one
/// sample for all), the rest alone, in the order of `items` otherwise.
fn group_for_lanes<'r, 'a, P>(
    items: &'r mut [BatchRun<'a, P>],
    width: usize,
) -> Vec<Work<&'r mut BatchRun<'a, P>>> {
    let mut work = Vec::with_capacity(items.len());
    let mut keyed: Vec<(LaneKey, usize, &'r mut BatchRun<'a, P>)> = Vec::new();
    for item in items.iter_mut() {
        let key = (item.law.is_none() && width > 1)
            .then(|| item.run.lane_key(item.samples.len()))
            .flatten();
        match key {
            Some(k) => {
                let at = std::ptr::from_ref(item.samples).addr();
                keyed.push((k, at, item));
            }
            None => work.push(Work::One(item)),
        }
    }
    // Equal keys next to each other, first-seen order kept between keys (a map: a batch of
    // thousands of runs may have as many keys).
    let mut rank: HashMap<LaneKey, usize> = HashMap::new();
    for (k, _, _) in &keyed {
        let next = rank.len();
        rank.entry(*k).or_insert(next);
    }
    keyed.sort_by_key(|(k, at, _)| (rank[k], *at));
    let mut group = Vec::with_capacity(width);
    let mut last: Option<LaneKey> = None;
    for (k, _, item) in keyed {
        if last != Some(k) || group.len() == width {
            work.extend(Work::of_group(std::mem::take(&mut group)));
        }
        last = Some(k);
        group.push(item);
    }
    work.extend(Work::of_group(group));
    work
}

/// Step a group of runs with one [`LaneKey`] through their chunks in lanes. A first chunk's
/// first step (which sets the controller's initial state) is taken by each run alone.
fn step_lanes<P: LawCallback>(group: &mut [&mut BatchRun<'_, P>]) {
    let len = group[0].samples.len();
    let mut first = 0;
    if group[0].run.stages_received() == 0 {
        first = 3.min(len);
        for item in group.iter_mut() {
            let head: [RefSample; 3] = std::array::from_fn(|k| {
                if k < first {
                    item.samples.get(k)
                } else {
                    RefSample::default()
                }
            });
            item.failure = item.run.advance(&head[..first]).err();
        }
    }
    let mut runs: Vec<LaneRun<'_, _>> = group
        .iter_mut()
        .filter(|item| item.failure.is_none())
        .filter_map(|item| item.run.lane_run(item.samples))
        .collect();
    lanes::advance_lanes(&mut runs, first, len - first);
}

/// Run every `(config, reference)` pair (reference on the full stage grid) on `threads` threads;
/// the outputs are in the order of `jobs` and equal [`simulate`] run one by one.
pub fn simulate_many(
    jobs: &[(RunConfig, &[RefSample])],
    threads: usize,
) -> Vec<CoreResult<RunOutput>> {
    let mut slots: Vec<(usize, Option<CoreResult<RunOutput>>)> =
        (0..jobs.len()).map(|i| (i, None)).collect();
    let cancel = AtomicBool::new(false);
    for_each_parallel(
        &mut slots,
        threads,
        &cancel,
        DEFAULT_TICK,
        |(i, out)| *out = Some(simulate(&jobs[*i].0, jobs[*i].1)),
        || true,
    );
    slots
        .into_iter()
        .map(|(_, out)| out.unwrap_or_else(|| unreachable!("every job runs when nothing cancels")))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{ControllerSpec, DobSmc, Pid};
    use crate::disturbance::Disturbance;
    use crate::reference::TimeGrid;
    use crate::vessel::{Vessel, VesselParams};
    use nalgebra::Vector3;

    fn line(t: f64) -> RefSample {
        RefSample {
            eta: Vector3::new(3.0 * t, 1.0, 0.0),
            eta_dot: Vector3::new(3.0, 0.0, 0.0),
            eta_ddot: Vector3::zeros(),
        }
    }

    #[test]
    fn batch_equals_serial_for_any_thread_count() {
        let plant = Vessel::new(VesselParams::cybership2(), "vessel").unwrap();
        let grid = TimeGrid::new(1e-3, 0.3).unwrap();
        let reference: Vec<RefSample> = grid.stage_times().into_iter().map(line).collect();
        let jobs: Vec<(RunConfig, &[RefSample])> = (0..9)
            .map(|i| {
                let spec = if i % 3 == 0 {
                    ControllerSpec::Pid(Pid::paper())
                } else {
                    let mut c = DobSmc::paper(plant.clone()).unwrap();
                    c.k = Vector3::repeat(2.0 + f64::from(i));
                    ControllerSpec::DobSmc(c)
                };
                let eta0 = Vector3::new(0.1 * f64::from(i), 0.0, 0.05);
                let cfg = RunConfig::new(
                    plant.clone(),
                    Disturbance::paper(),
                    spec,
                    grid,
                    eta0,
                    Vector3::zeros(),
                );
                (cfg, reference.as_slice())
            })
            .collect();
        let serial: Vec<RunOutput> = jobs.iter().map(|(c, r)| simulate(c, r).unwrap()).collect();
        for threads in [1, 2, 3, 16] {
            let batch: Vec<RunOutput> = simulate_many(&jobs, threads)
                .into_iter()
                .map(Result::unwrap)
                .collect();
            assert_eq!(batch, serial, "{threads} threads");
        }
        // The runs differ from each other, so equality above is not vacuous.
        assert_ne!(serial[1].miac, serial[2].miac);
    }

    #[test]
    fn one_thread_runs_on_the_caller_and_still_stops() {
        let caller = std::thread::current().id();
        let mut items: Vec<u32> = vec![0; 1000];
        let cancel = AtomicBool::new(false);
        let worked = for_each_parallel(
            &mut items,
            1,
            &cancel,
            Duration::from_millis(1),
            |v| {
                assert_eq!(std::thread::current().id(), caller);
                std::thread::sleep(Duration::from_millis(2));
                *v = 1;
            },
            || false,
        );
        assert!(cancel.load(Ordering::Relaxed));
        assert_eq!(
            worked, 1,
            "the monitor runs after the first item (a tick has passed)"
        );
        assert_eq!(items.iter().filter(|v| **v == 1).count(), 1);
    }

    #[test]
    fn setting_cancel_from_another_thread_stops_the_batch() {
        let mut items: Vec<u32> = vec![0; 1000];
        let cancel = AtomicBool::new(false);
        let worked = std::thread::scope(|s| {
            s.spawn(|| {
                std::thread::sleep(Duration::from_millis(30));
                cancel.store(true, Ordering::Relaxed);
            });
            for_each_parallel(
                &mut items,
                2,
                &cancel,
                Duration::from_millis(5),
                |v| {
                    std::thread::sleep(Duration::from_millis(2));
                    *v = 1;
                },
                || true,
            )
        });
        assert_eq!(items.iter().filter(|v| **v == 1).count(), worked);
        assert!(
            worked < 1000,
            "cancelled batch still did all {worked} items"
        );
    }

    #[test]
    fn a_monitor_returning_false_stops_the_batch() {
        let mut items: Vec<u32> = vec![0; 1000];
        let cancel = AtomicBool::new(false);
        let worked = for_each_parallel(
            &mut items,
            2,
            &cancel,
            Duration::from_millis(1),
            |v| {
                std::thread::sleep(Duration::from_millis(2));
                *v = 1;
            },
            || false,
        );
        assert!(cancel.load(Ordering::Relaxed));
        let touched = items.iter().filter(|v| **v == 1).count();
        assert_eq!(touched, worked);
        assert!(
            worked < 1000,
            "cancelled batch still did all {worked} items"
        );
    }
}
