//! The paper's reference trajectories, SET1 (45)-(47) and SET2 (48)-(50), evaluated in the core.
//!
//! Any trajectory can be handed to a run as samples on the RK4 stage grid
//! ([`crate::reference`]); these two the core also evaluates itself, at the stage times as it
//! steps ([`PathSamples`]), so a run on them needs no reference arrays at all. Python's
//! `PaperSet1.evaluate` and `PaperSet2.evaluate` call [`PaperPath::sample`] too, so the
//! reference a user evaluates is, bit for bit, the one the run tracked.
//!
//! Each piece holds the times up to and including its end (`T1` belongs to the first piece);
//! before `t = 0` the first piece and after the last joint the last piece are continued.
//! Derivatives are analytic per piece: position and planar velocity are continuous,
//! `psi_d-dot` and `eta_d-ddot` jump at the joints.

use crate::reference::{RefSample, StageSamples, TimeGrid};
use crate::trig::sin_cos;
use nalgebra::Vector3;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// SET1 joints: `T1 = 10`, `T2 = 10 + 2 pi`, `T3 = 10 + 4 pi` (`T4 = 20 + 4 pi` ends it).
pub const SET1_JOINTS: [f64; 3] = [10.0, 10.0 + 2.0 * PI, 10.0 + 4.0 * PI];
/// SET2 joint: `T1 = 10 pi` (`T2 = 20 pi` ends it).
pub const SET2_JOINT: f64 = 10.0 * PI;

/// One of the paper's reference trajectories.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PaperPath {
    /// (45)-(47): north along `x = 30`, a left quarter circle about `(18, 30)`, a right quarter
    /// circle about `(18, 54)`, north along `x = 6`; 3 m/s, radius 12 m, yaw rate 0.25 rad/s.
    Set1,
    /// (48)-(50): a figure eight, clockwise about `(0, -15)` then counter-clockwise about
    /// `(0, 15)`; 3 m/s, radius 15 m, yaw rate 0.2 rad/s, `psi_d` from 0 to `-2 pi` and back.
    Set2,
    /// No reference: `eta_d = 0` at every time, for a run whose controller reads none (a path
    /// follower, [`crate::controller::PathFollowing`], whose records take the path's closest
    /// point instead). Named `"STILL"`.
    Still,
}

impl PaperPath {
    /// The path named `name` (`"SET1"` or `"SET2"`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "SET1" => Some(Self::Set1),
            "SET2" => Some(Self::Set2),
            "STILL" => Some(Self::Still),
            _ => None,
        }
    }

    /// `eta_d`, `eta_d-dot` and `eta_d-ddot` at each of `times`, each row-major `(n, 3)`.
    pub fn columns(self, times: &[f64]) -> [Vec<f64>; 3] {
        let mut out = [(); 3].map(|_| Vec::with_capacity(3 * times.len()));
        for &t in times {
            let r = self.sample(t);
            out[0].extend_from_slice(r.eta.as_slice());
            out[1].extend_from_slice(r.eta_dot.as_slice());
            out[2].extend_from_slice(r.eta_ddot.as_slice());
        }
        out
    }

    /// [`PaperPath::from_name`], or the error naming the two paths.
    pub fn named(name: &str) -> crate::error::CoreResult<Self> {
        Self::from_name(name).ok_or_else(|| crate::error::CoreError::UnknownPath {
            name: name.to_string(),
        })
    }

    /// `eta_d`, `eta_d-dot` and `eta_d-ddot` at time `t`.
    #[inline(always)]
    pub fn sample(&self, t: f64) -> RefSample {
        match self {
            Self::Set1 => set1(t),
            Self::Set2 => set2(t),
            Self::Still => RefSample::default(),
        }
    }
}

/// SET1, eqs. (45)-(47).
#[inline(always)]
fn set1(t: f64) -> RefSample {
    let [t1, t2, t3] = SET1_JOINTS;
    let w = 0.25;
    let zero = Vector3::zeros();
    if t <= t1 {
        // straight line north along x = 30
        RefSample {
            eta: Vector3::new(30.0, 3.0 * t, FRAC_PI_2),
            eta_dot: Vector3::new(0.0, 3.0, 0.0),
            eta_ddot: zero,
        }
    } else if t <= t2 {
        // left turn about (18, 30)
        let a = w * (t - t1);
        let (sa, ca) = sin_cos(a);
        RefSample {
            eta: Vector3::new(18.0 + 12.0 * ca, 30.0 + 12.0 * sa, FRAC_PI_2 + a),
            eta_dot: Vector3::new(-3.0 * sa, 3.0 * ca, w),
            eta_ddot: Vector3::new(-0.75 * ca, -0.75 * sa, 0.0),
        }
    } else if t <= t3 {
        // right turn about (18, 54)
        let a = w * (t - t2);
        let (sa, ca) = sin_cos(a);
        RefSample {
            eta: Vector3::new(18.0 - 12.0 * sa, 54.0 - 12.0 * ca, PI - a),
            eta_dot: Vector3::new(-3.0 * ca, 3.0 * sa, -w),
            eta_ddot: Vector3::new(0.75 * sa, 0.75 * ca, 0.0),
        }
    } else {
        // straight line north along x = 6
        RefSample {
            eta: Vector3::new(6.0, 54.0 + 3.0 * (t - t3), FRAC_PI_2),
            eta_dot: Vector3::new(0.0, 3.0, 0.0),
            eta_ddot: zero,
        }
    }
}

/// SET2, eqs. (48)-(50).
#[inline(always)]
fn set2(t: f64) -> RefSample {
    let w = 0.2;
    if t <= SET2_JOINT {
        // clockwise circle about (0, -15)
        let a = w * t;
        let (sa, ca) = sin_cos(a);
        RefSample {
            eta: Vector3::new(15.0 * sa, -15.0 + 15.0 * ca, -a),
            eta_dot: Vector3::new(3.0 * ca, -3.0 * sa, -w),
            eta_ddot: Vector3::new(-0.6 * sa, -0.6 * ca, 0.0),
        }
    } else {
        // counter-clockwise circle about (0, 15)
        let a = w * (t - SET2_JOINT);
        let (sa, ca) = sin_cos(a);
        RefSample {
            eta: Vector3::new(15.0 * sa, 15.0 - 15.0 * ca, a - TAU),
            eta_dot: Vector3::new(3.0 * ca, 3.0 * sa, w),
            eta_ddot: Vector3::new(-0.6 * sa, 0.6 * ca, 0.0),
        }
    }
}

/// The stage samples `first..first + len` of `grid`, evaluated from `path` as the run asks for
/// them (nothing is stored).
#[derive(Debug, Clone, Copy)]
pub struct PathSamples {
    pub path: PaperPath,
    pub grid: TimeGrid,
    pub first: u64,
    pub len: usize,
}

impl StageSamples for PathSamples {
    #[inline]
    fn len(&self) -> usize {
        self.len
    }

    #[inline(always)]
    fn get(&self, k: usize) -> RefSample {
        self.path
            .sample(self.grid.stage_time(self.first + k as u64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(path: PaperPath, t: f64) {
        // Central differences inside a piece: eta_d-dot and eta_d-ddot are the analytic ones.
        let h = 1e-5;
        let (a, b, c) = (path.sample(t - h), path.sample(t), path.sample(t + h));
        let d1 = (c.eta - a.eta) / (2.0 * h);
        let d2 = (c.eta_dot - a.eta_dot) / (2.0 * h);
        assert!(
            (d1 - b.eta_dot).amax() < 1e-8,
            "{path:?} t = {t}: {d1} vs {}",
            b.eta_dot
        );
        assert!(
            (d2 - b.eta_ddot).amax() < 1e-8,
            "{path:?} t = {t}: {d2} vs {}",
            b.eta_ddot
        );
    }

    #[test]
    fn derivatives_are_those_of_the_positions() {
        for t in [0.5, 5.0, 12.0, 15.0, 19.0, 25.0, 30.0] {
            check_derivatives(PaperPath::Set1, t);
        }
        for t in [1.0, 10.0, 30.0, 40.0, 55.0] {
            check_derivatives(PaperPath::Set2, t);
        }
    }

    #[test]
    fn positions_are_continuous_at_the_joints_and_psi_d_dot_jumps() {
        let cases = [
            (PaperPath::Set1, SET1_JOINTS[0], 0.25),
            (PaperPath::Set1, SET1_JOINTS[1], -0.5),
            (PaperPath::Set1, SET1_JOINTS[2], 0.25),
            (PaperPath::Set2, SET2_JOINT, 0.4),
        ];
        for (path, tj, jump) in cases {
            let (a, b) = (path.sample(tj), path.sample(tj.next_up()));
            assert!((a.eta - b.eta).amax() < 1e-12, "{path:?} at {tj}");
            let planar = |s: &RefSample| Vector3::new(s.eta_dot[0], s.eta_dot[1], 0.0);
            assert!((planar(&a) - planar(&b)).amax() < 1e-12);
            assert!((b.eta_dot[2] - a.eta_dot[2] - jump).abs() < 1e-15);
        }
    }

    #[test]
    fn the_printed_points() {
        // SET1 starts at (30, 0, pi/2) and ends at (6, 84, pi/2) at T4 = 20 + 4 pi.
        let s = PaperPath::Set1.sample(0.0);
        assert_eq!(s.eta, Vector3::new(30.0, 0.0, FRAC_PI_2));
        let e = PaperPath::Set1.sample(20.0 + 4.0 * PI);
        assert!((e.eta - Vector3::new(6.0, 84.0, FRAC_PI_2)).amax() < 1e-12);
        // SET2 passes the origin at t = 0, 10 pi and 20 pi, heading 0, -2 pi and 0.
        for (t, psi) in [(0.0, 0.0), (10.0 * PI, -TAU), (20.0 * PI, 0.0)] {
            let s = PaperPath::Set2.sample(t);
            assert!(
                (s.eta - Vector3::new(0.0, 0.0, psi)).amax() < 1e-12,
                "t = {t}: {}",
                s.eta
            );
        }
        assert_eq!(PaperPath::from_name("SET2"), Some(PaperPath::Set2));
        assert_eq!(PaperPath::from_name("set1"), None);
    }

    #[test]
    fn path_samples_follow_the_stage_grid() {
        let grid = TimeGrid::new(0.3, 1.0).unwrap(); // steps 0.3, 0.3, 0.3, 0.1
        let s = PathSamples {
            path: PaperPath::Set1,
            grid,
            first: 3,
            len: 4,
        };
        assert_eq!(s.len(), 4);
        for k in 0..4 {
            let t = grid.stage_time(3 + k as u64);
            assert_eq!(s.get(k), PaperPath::Set1.sample(t));
        }
        assert_eq!(grid.stage_time(8), 1.0);
    }
}
