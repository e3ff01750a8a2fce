//! One-off evaluations of the model's pieces at given values, with those values checked: what
//! the Python layer offers for checking the core against an independent implementation
//! (`usvcore._core.vessel_matrices`, `waterjet_tau`, `controller_output`). The checks live
//! here so that the binding only converts.

use crate::controller::{ControlOutput, ControllerSpec, CtrlState, Measurement};
use crate::error::{all_finite, finite, CoreError, CoreResult};
use crate::reference::RefSample;
use crate::vessel::{self, Vessel};
use nalgebra::{Matrix3, Vector3};

/// A reference row `[eta_d, eta_d-dot, eta_d-ddot]` as a sample.
pub fn reference_row(r: &[f64; 9]) -> RefSample {
    RefSample {
        eta: Vector3::new(r[0], r[1], r[2]),
        eta_dot: Vector3::new(r[3], r[4], r[5]),
        eta_ddot: Vector3::new(r[6], r[7], r[8]),
    }
}

/// The mass (4), Coriolis (5) and damping (6) matrices of `vessel` at `nu`, which must be three
/// finite values.
pub fn vessel_matrices(vessel: &Vessel, nu: &[f64]) -> CoreResult<[Matrix3<f64>; 3]> {
    let &[u, v, r] = nu else {
        let (name, expected, got) = ("nu".into(), 3, nu.len());
        return Err(CoreError::WrongLength {
            name,
            expected,
            got,
        });
    };
    all_finite("nu", nu)?;
    let nu = Vector3::new(u, v, r);
    Ok([vessel.mass, vessel.coriolis(&nu), vessel.damping(&nu)])
}

/// The water-jet mapping (7) of finite `thrust`, `delta` and `x_delta`; a force that is not
/// finite is an error, not a value (only the yaw moment can be: `|X|, |Y| <= |T|`, and
/// `x_delta T sin(delta)` is finite whenever `x_delta T` is).
pub fn waterjet_tau(thrust: f64, delta: f64, x_delta: f64) -> CoreResult<Vector3<f64>> {
    finite("thrust", thrust)?;
    finite("delta", delta)?;
    finite("x_delta", x_delta)?;
    let tau = vessel::waterjet_tau(thrust, delta, x_delta);
    if !(x_delta * thrust).is_finite() || !tau.iter().all(|v| v.is_finite()) {
        return Err(CoreError::WaterJetOverflow {
            thrust,
            delta,
            x_delta,
        });
    }
    Ok(tau)
}

/// One evaluation of a controller's law at `(t, eta, nu)` with reference row `reference`
/// ([`reference_row`]) and internal state `state` (`None`: the law's initial state at this
/// measurement): that initial state and the law's output. Every value must be finite.
pub fn controller_output(
    spec: &ControllerSpec,
    t: f64,
    eta: [f64; 3],
    nu: [f64; 3],
    reference: &[f64; 9],
    state: Option<&[f64; 6]>,
) -> CoreResult<(CtrlState, ControlOutput)> {
    all_finite("eta", &eta)?;
    all_finite("nu", &nu)?;
    all_finite("reference", reference)?;
    all_finite("t", &[t])?;
    if let Some(x) = state {
        all_finite("state", x)?;
    }
    let sample = reference_row(reference);
    let m = Measurement::new(t, eta.into(), nu.into(), &sample);
    let state = state.map(|x| CtrlState::from(*x));
    Ok(spec.evaluate(&m, state.as_ref()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Pid;
    use crate::vessel::VesselParams;

    #[test]
    fn bad_values_are_named() {
        let v = Vessel::new(VesselParams::paper(), "vessel").unwrap();
        let e = vessel_matrices(&v, &[0.0, 1.0]).unwrap_err();
        assert_eq!(e.to_string(), "nu: expected 3 values, got 2");
        let e = vessel_matrices(&v, &[0.0, f64::NAN, 1.0]).unwrap_err();
        assert_eq!(e.to_string(), "nu[1] must be finite, got NaN");
        let e = waterjet_tau(1.0, f64::INFINITY, 0.0).unwrap_err();
        assert_eq!(e.to_string(), "delta must be finite, got inf");
        let e = waterjet_tau(1e308, 1.0, 1e308).unwrap_err();
        assert_eq!(
            e.to_string(),
            "x_delta: x_delta T in the water-jet's yaw moment x_delta T sin(delta) of (7) \
             overflows a float (x_delta = 1e308, thrust = 1e308, delta = 1)"
        );
        let pid = ControllerSpec::Pid(Pid::paper());
        let e = controller_output(&pid, f64::NAN, [0.0; 3], [0.0; 3], &[0.0; 9], None);
        assert_eq!(e.unwrap_err().to_string(), "t[0] must be finite, got NaN");
        let state = [0.0, 0.0, 0.0, 0.0, f64::INFINITY, 0.0];
        let e = controller_output(&pid, 0.0, [0.0; 3], [0.0; 3], &[0.0; 9], Some(&state));
        assert_eq!(
            e.unwrap_err().to_string(),
            "state[4] must be finite, got inf"
        );
    }

    #[test]
    fn the_values_are_those_of_the_model() {
        let v = Vessel::new(VesselParams::paper(), "vessel").unwrap();
        let nu = Vector3::new(0.5, -0.1, 0.2);
        let [m, c, d] = vessel_matrices(&v, nu.as_slice()).unwrap();
        assert_eq!((m, c, d), (v.mass, v.coriolis(&nu), v.damping(&nu)));
        let tau = waterjet_tau(2.0, 0.3, -0.4).unwrap();
        assert_eq!(tau, vessel::waterjet_tau(2.0, 0.3, -0.4));
    }
}
