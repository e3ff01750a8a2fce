//! Runs driven by a user's law in place of their built-in controller
//! (`controller::callback`): a [`UserLaw`] is either kind of [`CallbackLaw`], a callback of the
//! caller's type `P` (the binding's Python callable) or a compiled C function, and the
//! functions here advance and finish a [`Run`] with or without one, reporting the law's failure
//! as [`CoreError::Law`] (every run the binding makes goes through them).

use crate::controller::callback::{CFnLaw, CallbackLaw, LawCallback, LawFailure};
use crate::controller::path_following::{Guided, PathFollowing, GUIDED_LAW_STATES};
use crate::controller::ControllerSpec;
use crate::error::{CoreError, CoreResult};
use crate::reference::StageSamples;
use crate::simulation::{Run, RunConfig, RunOutput, Status};
use crate::trajectory::PaperPath;

/// A user's law as a run holds it.
pub enum UserLaw<P> {
    /// A callback of the caller's type (a Python callable in the binding).
    Callback(CallbackLaw<P>),
    /// A C function, called directly.
    Compiled(CallbackLaw<CFnLaw>),
}

macro_rules! with_law {
    ($law:expr, $l:ident => $body:expr) => {
        match $law {
            UserLaw::Callback($l) => $body,
            UserLaw::Compiled($l) => $body,
        }
    };
}

/// The path follower a run's law runs under, if its controller is one (the law is then its
/// surge/heading law, [`Guided`]).
fn follower(run: &Run) -> Option<PathFollowing> {
    match &run.config().controller {
        ControllerSpec::PathFollowing(pf) => Some(pf.clone()),
        _ => None,
    }
}

/// `$body` with `$c` the law `$l`, or the law under the path follower `$pf` if there is one.
macro_rules! guided {
    ($pf:expr, $l:expr, $c:ident => $body:expr) => {
        match $pf {
            Some(follower) => {
                let $c = &Guided { follower, law: $l };
                $body
            }
            None => {
                let $c = $l;
                $body
            }
        }
    };
}

impl<P: LawCallback> UserLaw<P> {
    /// A run of `cfg` driven by this law (under the guidance of `cfg`'s path follower, if it
    /// has one: the law's states are then at most [`GUIDED_LAW_STATES`]).
    pub fn run(&self, cfg: RunConfig) -> CoreResult<Run> {
        let n_states = with_law!(self, l => l.n_states());
        if let ControllerSpec::PathFollowing(pf) = &cfg.controller {
            if n_states > GUIDED_LAW_STATES {
                return Err(CoreError::GuidedLawStates {
                    got: n_states,
                    max: GUIDED_LAW_STATES,
                    taken: crate::controller::CTRL_STATES - GUIDED_LAW_STATES,
                });
            }
            let pf = pf.clone();
            return with_law!(self, l => Run::new_with(cfg, &Guided { follower: &pf, law: l }));
        }
        with_law!(self, l => Run::new_with(cfg, l))
    }

    /// Whether the law is a C function (a run driven by it needs no interpreter).
    pub fn is_compiled(&self) -> bool {
        matches!(self, Self::Compiled(_))
    }

    /// The first failure of the law, if it failed (its run stopped there).
    pub fn failure(&self) -> Option<LawFailure> {
        with_law!(self, l => l.failure())
    }

    /// Whether the law returned a disturbance estimate at some call.
    pub fn gave_estimate(&self) -> bool {
        with_law!(self, l => l.gave_estimate())
    }

    /// The law's failure as an error.
    fn check(&self) -> CoreResult<()> {
        self.failure()
            .map_or(Ok(()), |f| Err(CoreError::Law(Box::new(f))))
    }
}

/// Step `run` through `samples`, driven by `law` (`None`: its own controller); the law's failure
/// is an error ([`CoreError::Law`]).
pub fn advance<P: LawCallback, S: StageSamples + ?Sized>(
    run: &mut Run,
    law: Option<&UserLaw<P>>,
    samples: &S,
) -> CoreResult<()> {
    match law {
        Some(l) => {
            let pf = follower(run);
            with_law!(l, c => guided!(pf.as_ref(), c, g => run.advance_with(g, samples)))?;
            l.check()
        }
        None => run.advance(samples),
    }
}

/// Step `run` through the stages up to `stop` (exclusive) of the paper's trajectory `path`,
/// evaluated at each stage time, driven by `law` as in [`advance`].
pub fn advance_path<P: LawCallback>(
    run: &mut Run,
    law: Option<&UserLaw<P>>,
    path: PaperPath,
    stop: u64,
) -> CoreResult<()> {
    match law {
        Some(_) => {
            let samples = run.path_samples(path, stop)?;
            advance(run, law, &samples)
        }
        None => run.advance_path(path, stop),
    }
}

/// Close `run`, driven by `law` as in [`advance`], and return its output. The loop ends a run
/// as diverged at the first step whose state, derivative, sample or indices would not be finite,
/// so the output is finite; that is checked once more here, over every record and index
/// ([`CoreError::NonFiniteOutput`], a bug, otherwise).
pub fn finish<P: LawCallback>(run: Run, law: Option<&UserLaw<P>>) -> CoreResult<RunOutput> {
    let out = match law {
        Some(l) => {
            let pf = follower(&run);
            let out = with_law!(l, c => guided!(pf.as_ref(), c, g => run.finish_with(g)))?;
            l.check().map(|()| out)?
        }
        None => run.finish()?,
    };
    if !out.is_finite() {
        let status = match out.status {
            Status::Ok => "ok",
            Status::Diverged { .. } => "diverged",
        };
        let metrics = out.metrics;
        return Err(CoreError::NonFiniteOutput { metrics, status });
    }
    Ok(out)
}
