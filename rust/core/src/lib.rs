//! usvcore-core: the pure-Rust core of usvcore.
//!
//! Implements "Disturbance-Observer-Based Sliding Mode Control Design for Nonlinear Unmanned
//! Surface Vessel With Uncertainties" (IEEE Access). Equation numbers refer to that paper.
//!
//! | module | what |
//! |---|---|
//! | [`vessel`] | mass (4), Coriolis (5), damping (6), dynamics (3), water-jet (7) |
//! | [`kinematics`] | rotation (1)-(2), heading wrapping |
//! | [`disturbance`] | bias plus harmonics; the paper's (43) |
//! | [`reference`] | the time grid and the reference sampled on its RK4 stages |
//! | [`controller`] | C3 (15)-(18) in [`controller::dobsmc`], C2 (42) in [`controller::pid`], C1 (reconstruction) in [`controller::adsc`], open loop in [`controller::open_loop`] |
//! | [`observer`] | the disturbance observer (19)-(21) |
//! | [`integrator`] | the one RK4, with the one-stage-ahead option |
//! | [`trajectory`] | the paper's SET1 (45)-(47) and SET2 (48)-(50), evaluated in the core |
//! | [`guidance`] | path following: paths (waypoints, lines and arcs) and their geometry, LOS / ILOS / ALOS guidance, a heading reference filter |
//! | [`simulation`] | the one closed loop, generic over its stages; configuration, records, divergence, resumable runs; the step API (the plant stepped from outside with a held force, a built-in controller one control instant at a time) |
//! | [`metrics`] | MIAC (44), peak error, control effort, observer error |
//! | [`batch`] | many runs across threads |
//! | [`actuator`] | force and rate limits, the water-jet (7) with least-squares allocation |
//! | [`sampling`] | sampled-data control: period, zero-order hold, noise, delay |
//! | [`environment`] | ocean current (relative velocity), wind, JONSWAP waves |
//! | [`trig`] | `sin` and `cos` of one angle for `R(psi)` (2), inlined (fdlibm's algorithm) |
//! | [`record_buffers`] | recycled record buffers (no page faults for the records of repeated runs) |
//! | [`schema`] | the settings schema: each setting (controllers, actuators, sampling, environment) a serde type with its defaults and checks, read from and written to plain data ([`schema::Value`]) with the path of every error |
//! | [`stage_settings`] | a run's optional stages, each section read through the schema |
//! | [`rng`] | seeded xoshiro256** for noise, gusts and wave phases |

pub mod actuator;
pub mod batch;
pub mod controller;
pub mod disturbance;
pub mod environment;
pub mod error;
pub mod evaluate;
pub mod guidance;
pub mod integrator;
pub mod kinematics;
pub mod metrics;
mod named;
pub mod numfmt;
pub mod observer;
pub mod record_buffers;
pub mod reference;
pub mod rng;
pub mod sampling;
pub mod schema;
pub mod simd;
pub mod simulation;
pub mod stage_settings;
pub mod trajectory;
pub mod trig;
pub mod user_law;
pub mod vessel;

pub use error::{CoreError, CoreResult};
