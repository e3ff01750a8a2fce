//! Several runs per core: the paper's loop (C3 (15)-(21) on plant (1)-(6), RK4, no optional
//! stage) stepped for 2 or 4 runs at once, one run per SIMD lane ([`crate::simd::F64s`]).
//!
//! A batch's runs are independent, and every one of them takes the same operations at every
//! step: the loop of [`crate::simulation::closed_loop`] is one chain of dependent operations, and
//! a core that works through one run's chain has its vector units mostly idle. Here each
//! operation of the step is one packed instruction for the runs of a group: 4 lanes where the
//! processor has AVX2 (detected at run time), 2 lanes (SSE2, the x86-64 baseline) otherwise.
//!
//! # Bit for bit
//! Each lane evaluates what [`ClosedLoop::advance`] evaluates, with the same operations in the
//! same order: the stage of [`crate::simulation::closed_loop::StageSystem`] with
//! [`crate::controller::DobSmc`]'s exact form of (17), its observer (19)-(21) with a diagonal
//! `H`, the plant (3) with [`Vessel`]'s structured products, `R(psi)` a stage ahead, the RK4 of
//! [`crate::integrator::rk4_step_from_k1`], and `sin_cos` by [`crate::trig::sin_cos_lanes`]
//! (the scalar kernels, shared). What is not the same for every lane is done lane by lane with
//! the scalar code itself: the divergence check's message, the recorder and the indices
//! ([`Recorder::keep`]), the heading wrap of a lane out of `(-pi, pi]`, the disturbance's and the
//! reference's samples. A run stepped here gives the bits a run stepped alone gives; tests
//! compare every record and index.
//!
//! # Which runs
//! A group is runs on the paper's loop with C3 in its exact form and a diagonal observer gain,
//! on the same time grid, with the same record spacing and divergence bound, the same damping
//! forms (linear or not, plant and model), and at the same step of the same chunk length.
//! Anything else, a user law, the optional stages (actuators, sampled-data control, the
//! environment) and other controllers, is stepped one run at a time as before
//! ([`crate::batch::advance_batch`] sorts them). A run that stops (diverges, or its indices
//! become non-finite) leaves its group at that step with the status it would have alone; the
//! others go on.

// Loops over lane or state indices read several arrays at that index (states and their
// derivatives, lanes of different quantities): an index reads more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

use crate::controller::DobSmc;
use crate::disturbance::StageDisturbance;
use crate::reference::{RefSample, StageSamples, TimeGrid};
use crate::simd::{F64s, Real};
use crate::simulation::closed_loop::{stopped_at, LoopParts};
use crate::simulation::config::{RunConfig, State};
use crate::simulation::divergence::{divergence, Status};
use crate::simulation::records::{PaperRecorder, Recorder, Sample};
use crate::simulation::stages::{ActuatorStage, Ideal};
use crate::trig::sin_cos_lanes;
use crate::vessel::Vessel;
use nalgebra::Vector3;

/// The loop state the lanes carry: `eta`, `nu` and the observer's `Z` (C3's other controller
/// states are zero and stay zero: their derivative is zero).
const LANE_STATES: usize = 9;

/// Group steps taken in lanes (tests check that lanes stepped what they compare).
#[cfg(test)]
pub(crate) static GROUP_STEPS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The most runs one group steps at once.
pub const MAX_LANES: usize = 4;

/// Runs per group on this processor: 4 with AVX2, else 2; the environment variable
/// `USVCORE_LANES` (read once) can ask for fewer: `2`, or `1` (no lanes: every run alone).
pub fn width() -> usize {
    static WIDTH: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *WIDTH.get_or_init(|| {
        let most = most_lanes();
        match std::env::var("USVCORE_LANES").as_deref() {
            Ok("1") => 1,
            Ok("2") => 2.min(most),
            _ => most,
        }
    })
}

/// The widest group this processor steps: 4 with AVX2, else 2.
fn most_lanes() -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            return 4;
        }
    }
    2
}

/// What must be equal for runs to share a group (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LaneKey {
    grid: [u64; 3],
    partial: bool,
    record_every: u64,
    divergence_bound: u64,
    plant_linear: bool,
    model_linear: bool,
    shared_forces: bool,
    steps: u64,
    stages: u64,
    chunk_len: usize,
}

impl LaneKey {
    /// The key of a run that lanes can step through a chunk of `chunk_len` samples, or None.
    pub(crate) fn of(
        cfg: &RunConfig,
        c: &DobSmc,
        steps: u64,
        stages: u64,
        chunk_len: usize,
    ) -> Option<Self> {
        let grid = &cfg.grid;
        let received = stages + chunk_len as u64;
        let whole_chunk = chunk_len > 0 && received <= grid.n_stages() && received % 2 == 1;
        let usable = c.form == crate::controller::dobsmc::LawForm::Exact
            && c.observer.diagonal
            && cfg.integrator == crate::integrator::Integrator::Rk4
            && whole_chunk;
        usable.then(|| Self {
            grid: [grid.dt.to_bits(), grid.t_final.to_bits(), grid.n_full],
            partial: grid.partial,
            record_every: cfg.record_every,
            divergence_bound: cfg.divergence_bound.to_bits(),
            plant_linear: cfg.plant.linear_damping,
            model_linear: c.model.linear_damping,
            shared_forces: cfg.plant.same_velocity_forces(&c.model),
            steps,
            stages,
            chunk_len,
        })
    }
}

type L<const N: usize> = F64s<N>;

/// Three lanes: one vector of (3) for each run of the group.
#[derive(Debug, Clone, Copy)]
struct V3<const N: usize>([L<N>; 3]);

impl<const N: usize> V3<N> {
    #[inline(always)]
    fn gather(v: [Vector3<f64>; N]) -> Self {
        let mut out = [L::splat(0.0); 3];
        for (j, o) in out.iter_mut().enumerate() {
            *o = L::from_fn(|i| v[i][j]);
        }
        Self(out)
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> Vector3<f64> {
        Vector3::new(self.0[0].0[i], self.0[1].0[i], self.0[2].0[i])
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self([self.0[0] * o.0[0], self.0[1] * o.0[1], self.0[2] * o.0[2]])
    }
}

/// A matrix with the zero pattern of (4) (`M`, `M^-1`, `L`), in lanes.
#[derive(Debug, Clone, Copy)]
struct Block<const N: usize> {
    a00: L<N>,
    a11: L<N>,
    a12: L<N>,
    a21: L<N>,
    a22: L<N>,
}

impl<const N: usize> Block<N> {
    fn gather(m: [&nalgebra::Matrix3<f64>; N]) -> Self {
        let e = |r: usize, c: usize| L::from_fn(|i| m[i][(r, c)]);
        Self {
            a00: e(0, 0),
            a11: e(1, 1),
            a12: e(1, 2),
            a21: e(2, 1),
            a22: e(2, 2),
        }
    }
    /// `A v` ([`crate::vessel::block_times`]).
    #[inline(always)]
    fn times(&self, v: &V3<N>) -> V3<N> {
        V3([
            self.a00 * v.0[0],
            self.a11 * v.0[1] + self.a12 * v.0[2],
            self.a21 * v.0[1] + self.a22 * v.0[2],
        ])
    }
}

/// A vessel's numbers in lanes: what [`Vessel::velocity_forces`] and the mass products read.
#[derive(Debug, Clone, Copy)]
struct VesselLanes<const N: usize> {
    mass: Block<N>,
    mass_inv: Block<N>,
    c23: L<N>,
    /// The damping coefficients of (6) and the nonlinear ones, in [`Vessel::damping`]'s order.
    lin: [L<N>; 5],
    nonlin: [L<N>; 10],
    linear: bool,
}

impl<const N: usize> VesselLanes<N> {
    fn gather(v: [&Vessel; N]) -> Self {
        let p = |f: fn(&Vessel) -> f64| L::from_fn(|i| f(v[i]));
        Self {
            mass: Block::gather(v.map(|x| &x.mass)),
            mass_inv: Block::gather(v.map(|x| &x.mass_inv)),
            c23: p(Vessel::c23),
            lin: [
                p(|x| x.params.x_u),
                p(|x| x.params.y_v),
                p(|x| x.params.y_r),
                p(|x| x.params.n_v),
                p(|x| x.params.n_r),
            ],
            nonlin: [
                p(|x| x.params.x_absu_u),
                p(|x| x.params.x_uuu),
                p(|x| x.params.y_absv_v),
                p(|x| x.params.y_absr_v),
                p(|x| x.params.y_absv_r),
                p(|x| x.params.y_absr_r),
                p(|x| x.params.n_absv_v),
                p(|x| x.params.n_absr_v),
                p(|x| x.params.n_absv_r),
                p(|x| x.params.n_absr_r),
            ],
            linear: v[0].linear_damping,
        }
    }

    /// `C(nu) w` ([`Vessel::coriolis_times`]).
    #[inline(always)]
    fn coriolis_times(&self, nu: &V3<N>, w: &V3<N>) -> V3<N> {
        let a = self.mass.a11 * nu.0[1] + self.c23 * nu.0[2];
        let b = self.mass.a00 * nu.0[0];
        V3([-a * w.0[2], b * w.0[2], a * w.0[0] - b * w.0[1]])
    }

    /// `D(nu) nu` ([`Vessel::damping_forces`]).
    #[inline(always)]
    fn damping_forces(&self, nu: &V3<N>) -> V3<N> {
        let [x_u, y_v, y_r, n_v, n_r] = self.lin;
        let [u, v, r] = nu.0;
        if self.linear {
            return V3([-x_u * u, -y_v * v + -y_r * r, -n_v * v + -n_r * r]);
        }
        let [x_au, x_uuu, y_avv, y_arv, y_avr, y_arr, n_avv, n_arv, n_avr, n_arr] = self.nonlin;
        let (au, av, ar) = (u.abs(), v.abs(), r.abs());
        let d11 = -x_u - x_au * au - x_uuu * u * u;
        let d22 = -y_v - y_avv * av - y_arv * ar;
        let d23 = -y_r - y_avr * av - y_arr * ar;
        let d32 = -n_v - n_avv * av - n_arv * ar;
        let d33 = -n_r - n_avr * av - n_arr * ar;
        V3([d11 * u, d22 * v + d23 * r, d32 * v + d33 * r])
    }

    /// `(C(nu) + D(nu)) nu` ([`Vessel::velocity_forces`]).
    #[inline(always)]
    fn velocity_forces(&self, nu: &V3<N>) -> V3<N> {
        self.coriolis_times(nu, nu).add(self.damping_forces(nu))
    }
}

/// C3 and the plant of a group, in lanes.
struct Params<const N: usize> {
    plant: VesselLanes<N>,
    model: VesselLanes<N>,
    k: V3<N>,
    eps: V3<N>,
    inv_delta: L<N>,
    h_inv: V3<N>,
    l: Block<N>,
    shared_forces: bool,
}

impl<const N: usize> Params<N> {
    fn gather(plants: [&Vessel; N], c: [&DobSmc; N], shared_forces: bool) -> Self {
        Self {
            plant: VesselLanes::gather(plants),
            model: VesselLanes::gather(c.map(|c| &c.model)),
            k: V3::gather(c.map(|c| c.k)),
            eps: V3::gather(c.map(|c| c.eps)),
            // As DobSmc::sat computes it (1 / Delta, then a product).
            inv_delta: L::from_fn(|i| 1.0 / c[i].delta),
            h_inv: V3::gather(c.map(|c| c.observer.h_inv.diagonal())),
            l: Block::gather(c.map(|c| &c.observer.l)),
            shared_forces,
        }
    }
}

/// The reference at one stage, in lanes.
#[derive(Debug, Clone, Copy)]
struct RefLanes<const N: usize> {
    eta: V3<N>,
    eta_dot: V3<N>,
    eta_ddot: V3<N>,
}

impl<const N: usize> RefLanes<N> {
    #[inline(always)]
    fn gather(r: &[RefSample; N]) -> Self {
        Self {
            eta: V3::gather(r.map(|s| s.eta)),
            eta_dot: V3::gather(r.map(|s| s.eta_dot)),
            eta_ddot: V3::gather(r.map(|s| s.eta_ddot)),
        }
    }
}

/// `(sin psi, cos psi)` in lanes.
type RotLanes<const N: usize> = (L<N>, L<N>);

/// `R(psi) v` ([`crate::kinematics::Rotation::apply`]).
#[inline(always)]
fn rotate<const N: usize>((s, c): RotLanes<N>, v: &V3<N>) -> V3<N> {
    V3([c * v.0[0] - s * v.0[1], s * v.0[0] + c * v.0[1], v.0[2]])
}

/// `R(psi)^T v` ([`crate::kinematics::Rotation::apply_transpose`]).
#[inline(always)]
fn rotate_back<const N: usize>((s, c): RotLanes<N>, v: &V3<N>) -> V3<N> {
    V3([c * v.0[0] + s * v.0[1], -s * v.0[0] + c * v.0[1], v.0[2]])
}

/// The heading error wrapped as [`crate::kinematics::wrap_angle`] does: unchanged in
/// `(-pi, pi]` (every lane tested at once), lane by lane otherwise.
#[inline(always)]
fn wrap<const N: usize>(a: L<N>) -> L<N> {
    use std::f64::consts::PI;
    if a.all(|x| x > -PI && x <= PI) {
        a
    } else {
        a.map(crate::kinematics::wrap_angle)
    }
}

/// What the controller side of a stage gives (the first stage's, recorded).
#[derive(Debug, Clone, Copy)]
struct Force<const N: usize> {
    tau: V3<N>,
    d_hat: V3<N>,
}

/// One RK4 stage of the loop in lanes: the derivative of `[eta, nu, Z]` and C3's output
/// (`StageSystem::stage` with `Continuous`, `Ideal`, `StillWater`, and `DobSmc` in its exact
/// form: (15), (17), (18), (19)-(21), then (1) and (3)).
#[inline(always)]
fn stage<const N: usize>(
    p: &Params<N>,
    x: &[L<N>; LANE_STATES],
    r: &RefLanes<N>,
    d: &V3<N>,
    rot: RotLanes<N>,
) -> ([L<N>; LANE_STATES], Force<N>) {
    let eta = V3([x[0], x[1], x[2]]);
    let nu = V3([x[3], x[4], x[5]]);
    let z = V3([x[6], x[7], x[8]]);
    let model = &p.model;
    // C3: DobSmc::control_with_forces.
    let r_nu = rotate(rot, &nu);
    let e = eta.sub(r.eta);
    let e = V3([e.0[0], e.0[1], wrap(e.0[2])]);
    let e_dot = r_nu.sub(r.eta_dot);
    let s = p.k.mul(e).add(e_dot);
    let sat = V3(s.0.map(|si| (si * p.inv_delta).clamp(-1.0, 1.0)));
    let cd_nu = model.velocity_forces(&nu);
    let c_s = model.coriolis_times(&nu, &s);
    let d_hat = z.add(p.h_inv.mul(nu));
    let k_term = p.k.mul(r_nu);
    let m_inv_terms = model.mass_inv.times(&p.eps.mul(sat).add(c_s));
    let rdot_nu = V3([-nu.0[2] * r_nu.0[1], nu.0[2] * r_nu.0[0], L::splat(0.0)]);
    let inner =
        p.k.mul(r.eta_dot)
            .add(r.eta_ddot)
            .sub(rdot_nu)
            .sub(m_inv_terms)
            .sub(k_term);
    let tau = model
        .mass
        .times(&rotate_back(rot, &inner))
        .add(cd_nu)
        .sub(d_hat);
    let z_dot = p.l.times(&cd_nu.sub(tau).sub(d_hat));
    // The plant: StillWater::acceleration.
    let vf = if p.shared_forces {
        cd_nu
    } else {
        p.plant.velocity_forces(&nu)
    };
    let nu_dot = p.plant.mass_inv.times(&tau.add(*d).sub(vf));
    // (1): eta-dot is R(psi) nu, the product C3 formed above.
    let dx = [
        r_nu.0[0],
        r_nu.0[1],
        r_nu.0[2],
        nu_dot.0[0],
        nu_dot.0[1],
        nu_dot.0[2],
        z_dot.0[0],
        z_dot.0[1],
        z_dot.0[2],
    ];
    (dx, Force { tau, d_hat })
}

/// `x + k a`, state by state.
#[inline(always)]
fn axpy<const N: usize>(
    x: &[L<N>; LANE_STATES],
    k: &[L<N>; LANE_STATES],
    a: L<N>,
) -> [L<N>; LANE_STATES] {
    let mut out = *x;
    for j in 0..LANE_STATES {
        out[j] = x[j] + k[j] * a;
    }
    out
}

/// The runs of one group, as the batch hands them over.
pub(crate) struct LaneRun<'a, S> {
    pub cfg: &'a RunConfig,
    pub controller: &'a DobSmc,
    pub parts: LoopParts<'a, StageDisturbance, PaperRecorder>,
    pub samples: &'a S,
}

/// After lanes stop: each stopped lane takes a running lane's state, disturbance sample and
/// `R(psi)` from here on, so that its values stay ordinary (they are never read again).
/// Returns the running lane copied, or `None` when no lane runs.
fn refill_stopped<const N: usize>(
    alive: &[bool; N],
    x: &mut [L<N>],
    start_d: &mut V3<N>,
    rot: &mut RotLanes<N>,
) -> Option<usize> {
    let live = alive.iter().position(|&a| a)?;
    for i in (0..N).filter(|&i| !alive[i]) {
        for xj in x.iter_mut() {
            xj.0[i] = xj.0[live];
        }
        for c in 0..3 {
            start_d.0[c].0[i] = start_d.0[c].0[live];
        }
        rot.0 .0[i] = rot.0 .0[live];
        rot.1 .0[i] = rot.1 .0[live];
    }
    Some(live)
}

/// Lane `i` of the first `S` entries of a [`State`], the others taken from `rest` (C3's states
/// past `Z`, or a plant's controller states: zero).
fn full_state<const N: usize, const S: usize>(x: &[L<N>; S], i: usize, rest: &State) -> State {
    let mut s = *rest;
    for j in 0..S {
        s[j] = x[j].0[i];
    }
    s
}

/// The reference sample `k` of every run's chunk (read once if they share it).
#[inline(always)]
fn sample<S: StageSamples, const N: usize>(
    runs: &[LaneRun<'_, S>; N],
    shared: bool,
    k: usize,
) -> [RefSample; N] {
    if shared {
        [runs[0].samples.get(k); N]
    } else {
        let mut out = [RefSample::default(); N];
        for (o, r) in out.iter_mut().zip(runs) {
            *o = r.samples.get(k);
        }
        out
    }
}

/// `d` at stage `stage` of every run (evaluated once if they share it).
#[inline(always)]
fn d_at<S, const N: usize>(runs: &mut [LaneRun<'_, S>; N], shared: bool, stage: u64) -> V3<N> {
    if shared {
        let d = runs[0].parts.disturbance.at(stage);
        V3([L::splat(d[0]), L::splat(d[1]), L::splat(d[2])])
    } else {
        let mut d = [Vector3::zeros(); N];
        for (o, r) in d.iter_mut().zip(runs.iter_mut()) {
            *o = r.parts.disturbance.at(stage);
        }
        V3::gather(d)
    }
}

/// Lane `i`'s state and the start of its next step, written back into its loop.
#[inline(always)]
fn write_back<S, const N: usize>(
    r: &mut LaneRun<'_, S>,
    x: &[L<N>; LANE_STATES],
    i: usize,
    step: u64,
    start: (RefSample, Vector3<f64>),
) {
    for j in 0..LANE_STATES {
        r.parts.x[j] = x[j].0[i];
    }
    *r.parts.step = step;
    *r.parts.start = start;
}

/// Step the `N` runs of a group through their chunks of `len` samples from sample `first` on
/// (their first step's start is already taken: a later chunk, or the first chunk after its
/// first step). Every run must be at the same step with the same [`LaneKey`].
#[inline(always)]
fn advance_group<S: StageSamples, const N: usize>(
    runs: &mut [LaneRun<'_, S>; N],
    first: usize,
    len: usize,
) {
    let cfg = runs[0].cfg;
    let grid: &TimeGrid = &cfg.grid;
    let (record_every, bound) = (cfg.record_every, cfg.divergence_bound);
    let shared = cfg.plant.same_velocity_forces(&runs[0].controller.model);
    let p = Params::<N>::gather(
        std::array::from_fn(|i| &runs[i].cfg.plant),
        std::array::from_fn(|i| runs[i].controller),
        shared,
    );
    let same_reference = runs
        .iter()
        .all(|r| std::ptr::eq(r.samples, runs[0].samples));
    let same_d = runs
        .iter()
        .all(|r| r.parts.disturbance.same_values(runs[0].parts.disturbance));
    let mut alive = [true; N];
    for (i, r) in runs.iter_mut().enumerate() {
        // As `ClosedLoop::advance`: the samples are received whether or not the run steps.
        *r.parts.stages += len as u64;
        alive[i] = *r.parts.status == Status::Ok;
    }
    if !alive.iter().any(|&a| a) {
        return;
    }
    let mut step = *runs[0].parts.step;
    let mut x: [L<N>; LANE_STATES] = std::array::from_fn(|j| L::from_fn(|i| runs[i].parts.x[j]));
    let mut start_ref: [RefSample; N] = std::array::from_fn(|i| runs[i].parts.start.0);
    // The same samples in lanes: the previous step's end, carried over (gathered once).
    let mut start_lanes = RefLanes::gather(&start_ref);
    let mut start_d = V3::gather(std::array::from_fn(|i| runs[i].parts.start.1));
    let mut rot = sin_cos_lanes(x[2]);
    let idle = Ideal.initial();
    let mut k = first;
    while k + 1 < first + len {
        let t = grid.step_start(step);
        let h = grid.step_len(step);
        let rot2 = sin_cos_lanes(x[2] + x[5] * L::splat(0.5 * h));
        let (k1, force) = stage(&p, &x, &start_lanes, &start_d, rot);
        // The divergence check of `first_stage`: every lane at once, the message lane by lane.
        let mut fine = [true; N];
        for j in 0..LANE_STATES {
            for (i, f) in fine.iter_mut().enumerate() {
                *f &= (x[j].0[i].abs() <= bound) & k1[j].0[i].is_finite();
            }
        }
        let record = step % record_every == 0;
        let mut stopped = false;
        for (i, r) in runs.iter_mut().enumerate() {
            if !alive[i] {
                continue;
            }
            let start = (start_ref[i], start_d.lane(i));
            let reason = if fine[i] {
                let act = Ideal.apply(&force.tau.lane(i), &idle, None);
                let s = Sample {
                    t,
                    eta: Vector3::new(x[0].0[i], x[1].0[i], x[2].0[i]),
                    nu: Vector3::new(x[3].0[i], x[4].0[i], x[5].0[i]),
                    reference: &start.0,
                    act: &act,
                    tau_command: act.tau,
                    d: start.1,
                    d_hat: force.d_hat.lane(i),
                    env_load: Vector3::zeros(),
                    zeta: 0.0,
                    path: [0.0; 4],
                };
                let kept = r.parts.recorder.keep(r.parts.summary, &s, record);
                if kept.is_none() {
                    r.parts.counts.count(&act);
                }
                kept
            } else {
                let (xi, dxi) = (
                    full_state(&x, i, r.parts.x),
                    full_state(&k1, i, &State::zeros()),
                );
                Some(divergence(&xi, &dxi, bound).unwrap_or_else(|| {
                    unreachable!("a lane found out of bound passes the scalar check")
                }))
            };
            if let Some(reason) = reason {
                write_back(r, &x, i, step, start);
                *r.parts.status = stopped_at(grid, step, t, reason);
                alive[i] = false;
                stopped = true;
            }
        }
        if stopped {
            let Some(live) = refill_stopped(&alive, &mut x, &mut start_d, &mut rot) else {
                return;
            };
            for i in (0..N).filter(|&i| !alive[i]) {
                start_ref[i] = start_ref[live];
            }
            start_lanes = RefLanes::gather(&start_ref);
            continue;
        }
        // rk4_step_from_k1, the stage inputs at the midpoint and the end.
        let mid_ref = RefLanes::gather(&sample(runs, same_reference, k));
        let end_samples = sample(runs, same_reference, k + 1);
        let end_ref = RefLanes::gather(&end_samples);
        let mid_d = d_at(runs, same_d, 2 * step + 1);
        let end_d = d_at(runs, same_d, 2 * step + 2);
        let half = L::splat(0.5 * h);
        let hh = L::splat(h);
        let x2 = axpy(&x, &k1, half);
        let rot3 = sin_cos_lanes(x[2] + x2[5] * half);
        let (k2, _) = stage(&p, &x2, &mid_ref, &mid_d, rot2);
        let x3 = axpy(&x, &k2, half);
        let rot4 = sin_cos_lanes(x[2] + x3[5] * hh);
        let (k3, _) = stage(&p, &x3, &mid_ref, &mid_d, rot3);
        let x4 = axpy(&x, &k3, hh);
        let b = L::splat(h / 6.0);
        let two = L::splat(2.0);
        let rot_next = sin_cos_lanes(x[2] + (k1[2] + (k2[2] + k3[2]) * two + x4[5]) * b);
        let (k4, _) = stage(&p, &x4, &end_ref, &end_d, rot4);
        for j in 0..LANE_STATES {
            x[j] = x[j] + (k1[j] + (k2[j] + k3[j]) * two + k4[j]) * b;
        }
        rot = rot_next;
        start_ref = end_samples;
        start_lanes = end_ref;
        start_d = end_d;
        step += 1;
        k += 2;
        #[cfg(test)]
        GROUP_STEPS.fetch_add(N as u64 - 1, std::sync::atomic::Ordering::Relaxed);
    }
    for (i, r) in runs.iter_mut().enumerate() {
        if alive[i] {
            write_back(r, &x, i, step, (start_ref[i], start_d.lane(i)));
        }
    }
}

/// [`advance_group`] at 4 lanes, compiled for AVX2.
///
/// # Safety
/// The processor must have AVX2 ([`width`] checks it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_group_avx2<S: StageSamples>(
    runs: &mut [LaneRun<'_, S>; 4],
    first: usize,
    len: usize,
) {
    advance_group::<S, 4>(runs, first, len);
}

/// Step the runs of a group (at most [`MAX_LANES`], all with the same [`LaneKey`]) through
/// their chunks from sample `first` on (see [`advance_group`]): 4 at a time where [`width`] is 4,
/// else 2 at a time (and a last one alone).
pub(crate) fn advance_lanes<S: StageSamples>(
    runs: &mut [LaneRun<'_, S>],
    first: usize,
    len: usize,
) {
    #[cfg(target_arch = "x86_64")]
    if let Ok(group) = <&mut [LaneRun<'_, S>; 4]>::try_from(&mut *runs) {
        if width() == 4 {
            // SAFETY: width() is 4 only where the processor has AVX2 (most_lanes).
            unsafe { advance_group_avx2(group, first, len) };
            return;
        }
    }
    for pair in runs.chunks_mut(2) {
        if let Ok(group) = <&mut [LaneRun<'_, S>; 2]>::try_from(&mut *pair) {
            advance_group::<S, 2>(group, first, len);
        } else if let Ok(one) = <&mut [LaneRun<'_, S>; 1]>::try_from(pair) {
            advance_group::<S, 1>(one, first, len);
        }
    }
}

// ---- Stepped plants (the step API's batches) ----------------------------------------------

/// A stepped plant of a group ([`crate::simulation::plant_step::step_many`]): still water, the
/// force its actuator delivers held over the call.
pub(crate) struct PlantLane<'a, R> {
    pub vessel: &'a Vessel,
    pub grid: &'a TimeGrid,
    pub divergence_bound: f64,
    pub parts: LoopParts<'a, StageDisturbance, R>,
    /// The held force `tau` the actuator delivers.
    pub tau: Vector3<f64>,
}

/// One RK4 stage of a stepped plant in lanes: `StageSystem::stage` with the `Held` sampling
/// stage in still water, `[R(psi) nu, M^-1 (tau + d - (C + D) nu)]` ((1), (3)).
#[inline(always)]
fn plant_stage<const N: usize>(
    v: &VesselLanes<N>,
    x: &[L<N>; 6],
    tau: &V3<N>,
    d: &V3<N>,
    rot: RotLanes<N>,
) -> [L<N>; 6] {
    let nu = V3([x[3], x[4], x[5]]);
    let nu_dot = v.mass_inv.times(&tau.add(*d).sub(v.velocity_forces(&nu)));
    let eta_dot = rotate(rot, &nu);
    [
        eta_dot.0[0],
        eta_dot.0[1],
        eta_dot.0[2],
        nu_dot.0[0],
        nu_dot.0[1],
        nu_dot.0[2],
    ]
}

/// Step the `N` plants of a group `m` sub-steps each, as `ClosedLoop::advance` steps each
/// through a chunk of `m` steps (`2 m` samples of no reference); each plant at its own step,
/// under its own `d`. A plant that diverges stops there with its status; the others go on.
/// Every plant must be running, with its first step of the call taken, and all of them on
/// vessels of one damping form.
#[inline(always)]
fn advance_plants_group<R, const N: usize>(plants: &mut [PlantLane<'_, R>; N], m: u64) {
    let v = VesselLanes::<N>::gather(std::array::from_fn(|i| plants[i].vessel));
    let tau = V3::gather(std::array::from_fn(|i| plants[i].tau));
    let mut alive = [true; N];
    let mut step = [0u64; N];
    for (i, p) in plants.iter_mut().enumerate() {
        *p.parts.stages += 2 * m;
        alive[i] = *p.parts.status == Status::Ok;
        step[i] = *p.parts.step;
    }
    let mut x: [L<N>; 6] = std::array::from_fn(|j| L::from_fn(|i| plants[i].parts.x[j]));
    let mut start_d = V3::gather(std::array::from_fn(|i| plants[i].parts.start.1));
    let mut rot = sin_cos_lanes(x[2]);
    let two = L::splat(2.0);
    for _ in 0..m {
        let h = L::from_fn(|i| plants[i].grid.step_len(step[i]));
        let half = L::splat(0.5) * h;
        let rot2 = sin_cos_lanes(x[2] + x[5] * half);
        let k1 = plant_stage(&v, &x, &tau, &start_d, rot);
        let mut fine = [true; N];
        for j in 0..6 {
            for (i, f) in fine.iter_mut().enumerate() {
                *f &= (x[j].0[i].abs() <= plants[i].divergence_bound) & k1[j].0[i].is_finite();
            }
        }
        let mut stopped = false;
        for (i, p) in plants.iter_mut().enumerate() {
            if alive[i] && !fine[i] {
                let (xi, dxi) = (
                    full_state(&x, i, &State::zeros()),
                    full_state(&k1, i, &State::zeros()),
                );
                let bound = p.divergence_bound;
                let reason = divergence(&xi, &dxi, bound).unwrap_or_else(|| {
                    unreachable!("a lane found out of bound passes the scalar check")
                });
                write_plant_back(p, &x, &start_d, i, step[i]);
                let t = p.grid.step_start(step[i]);
                *p.parts.status = stopped_at(p.grid, step[i], t, reason);
                alive[i] = false;
                stopped = true;
            }
        }
        if stopped && refill_stopped(&alive, &mut x, &mut start_d, &mut rot).is_none() {
            return;
        }
        // `d` of each running plant at its own stages; a stopped lane takes a running one's.
        let mut mid = [Vector3::zeros(); N];
        let mut end = [Vector3::zeros(); N];
        for (i, p) in plants.iter_mut().enumerate() {
            if alive[i] {
                mid[i] = p.parts.disturbance.at(2 * step[i] + 1);
                end[i] = p.parts.disturbance.at(2 * step[i] + 2);
            }
        }
        if let Some(live) = alive.iter().position(|&a| a) {
            for i in (0..N).filter(|&i| !alive[i]) {
                (mid[i], end[i]) = (mid[live], end[live]);
            }
        }
        let mid_d = V3::gather(mid);
        let end_d = V3::gather(end);
        let x2: [L<N>; 6] = std::array::from_fn(|j| x[j] + k1[j] * half);
        let rot3 = sin_cos_lanes(x[2] + x2[5] * half);
        let k2 = plant_stage(&v, &x2, &tau, &mid_d, rot2);
        let x3: [L<N>; 6] = std::array::from_fn(|j| x[j] + k2[j] * half);
        let rot4 = sin_cos_lanes(x[2] + x3[5] * h);
        let k3 = plant_stage(&v, &x3, &tau, &mid_d, rot3);
        let x4: [L<N>; 6] = std::array::from_fn(|j| x[j] + k3[j] * h);
        let b = h / L::splat(6.0);
        let rot_next = sin_cos_lanes(x[2] + (k1[2] + (k2[2] + k3[2]) * two + x4[5]) * b);
        let k4 = plant_stage(&v, &x4, &tau, &end_d, rot4);
        for j in 0..6 {
            x[j] = x[j] + (k1[j] + (k2[j] + k3[j]) * two + k4[j]) * b;
        }
        rot = rot_next;
        start_d = end_d;
        for (i, s) in step.iter_mut().enumerate() {
            *s += u64::from(alive[i]);
        }
        #[cfg(test)]
        GROUP_STEPS.fetch_add(N as u64 - 1, std::sync::atomic::Ordering::Relaxed);
    }
    for (i, p) in plants.iter_mut().enumerate() {
        if alive[i] {
            write_plant_back(p, &x, &start_d, i, step[i]);
        }
    }
}

/// Lane `i`'s state, step and start sample of `d`, written back into its plant's loop.
#[inline(always)]
fn write_plant_back<R, const N: usize>(
    p: &mut PlantLane<'_, R>,
    x: &[L<N>; 6],
    start_d: &V3<N>,
    i: usize,
    step: u64,
) {
    for j in 0..6 {
        p.parts.x[j] = x[j].0[i];
    }
    *p.parts.step = step;
    p.parts.start.1 = start_d.lane(i);
}

/// [`advance_plants_group`] at 4 lanes, compiled for AVX2.
///
/// # Safety
/// The processor must have AVX2 ([`width`] checks it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_plants_avx2<R>(plants: &mut [PlantLane<'_, R>; 4], m: u64) {
    advance_plants_group::<R, 4>(plants, m);
}

/// Step the plants of a group (at most [`MAX_LANES`], on vessels of one damping form) `m`
/// sub-steps each ([`advance_plants_group`]): 4 at a time where [`width`] is 4, else 2 at a
/// time (and a last one alone).
pub(crate) fn advance_plants<R>(plants: &mut [PlantLane<'_, R>], m: u64) {
    #[cfg(target_arch = "x86_64")]
    if let Ok(group) = <&mut [PlantLane<'_, R>; 4]>::try_from(&mut *plants) {
        if width() == 4 {
            // SAFETY: width() is 4 only where the processor has AVX2 (most_lanes).
            unsafe { advance_plants_avx2(group, m) };
            return;
        }
    }
    for pair in plants.chunks_mut(2) {
        if let Ok(group) = <&mut [PlantLane<'_, R>; 2]>::try_from(&mut *pair) {
            advance_plants_group::<R, 2>(group, m);
        } else if let Ok(one) = <&mut [PlantLane<'_, R>; 1]>::try_from(pair) {
            advance_plants_group::<R, 1>(one, m);
        }
    }
}
