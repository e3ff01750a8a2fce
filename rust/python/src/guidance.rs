//! Path geometry for many vessels in one call (`usvcore._core.PathBatchCore`), for the vector
//! environment `usvcore/PathFollowing-v0`: `n` paths (`usvcore_core::guidance::Path`), one per
//! environment, and per call the `n` positions and held legs in, the switching rule
//! (`Path::advance`) and the geometry (`Path::locate`) of each out, as numpy arrays. Only
//! conversion and checks of the arguments live here; the geometry is the core's.
//!
//! Conventions are the core's (NED, `x` north, `y` east, angles from north, clockwise positive;
//! `e > 0` to starboard of the path): see `rust/core/src/guidance/path.rs`.

use crate::convert::{self, type_err};
use crate::error::BindResult;
use crate::guarded;
use numpy::ndarray::ArrayView2;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use usvcore_core::guidance::{Path, PathSettings};
use usvcore_core::kinematics::wrap_angle;
use usvcore_core::schema;
use usvcore_core::CoreError;

/// One path and the along-track distance (from the path's start) where each leg ends.
#[derive(Clone)]
struct Entry {
    path: Path,
    ends: Vec<f64>,
}

impl Entry {
    /// The path of the settings `obj` (a dict, `WaypointPath.to_core()`), checked by the core;
    /// `what` names it in the errors (`"paths[3]"`).
    fn read(obj: &Bound<'_, PyAny>, what: &str) -> BindResult<Self> {
        let value = crate::schema::value_of(obj)?;
        let settings: PathSettings = schema::read(&value, what, &[])?;
        let path = Path::from_settings(&settings, what)?;
        // The start of leg k + 1 is the end of leg k: `s_total - s` of any point located on it.
        let n = path.legs();
        let mut ends: Vec<f64> = (1..n)
            .map(|k| {
                let p = path.locate(k, 0.0, 0.0);
                p.s_total - p.s
            })
            .collect();
        ends.push(path.length());
        Ok(Self { path, ends })
    }
}

/// The geometry of each vessel relative to its path (`PathBatchCore.locate`'s dict).
#[derive(IntoPyObject)]
struct Located<'py> {
    /// The leg held (after the switching rule when asked for); `legs` of the path: finished.
    leg: Bound<'py, PyArray1<i64>>,
    /// Whether the path's last leg has been passed.
    finished: Bound<'py, PyArray1<bool>>,
    /// Signed cross-track error (m), > 0 to starboard.
    e: Bound<'py, PyArray1<f64>>,
    /// Along-track distance from the leg's start (m).
    s: Bound<'py, PyArray1<f64>>,
    /// Along-track distance from the path's start (m).
    s_total: Bound<'py, PyArray1<f64>>,
    /// Path-tangential angle at the closest point (rad, in (-pi, pi]).
    pi_p: Bound<'py, PyArray1<f64>>,
    /// Signed curvature `d pi_p / ds` (1/m).
    curvature: Bound<'py, PyArray1<f64>>,
    /// The leg's desired speed (m/s).
    speed: Bound<'py, PyArray1<f64>>,
    /// Along-track distance left on the leg, its end's `s_total` minus `s_total` (m; < 0 past
    /// the end of the last leg).
    to_go: Bound<'py, PyArray1<f64>>,
    /// `wrap(pi_p(next leg) - pi_p)` at the same point (rad): the turn at the end of the leg;
    /// 0 on the last leg and once finished.
    turn: Bound<'py, PyArray1<f64>>,
}

/// `n` paths located for `n` positions per call (`usvcore.envs`' path-following task).
#[pyclass(module = "usvcore._core", name = "PathBatchCore")]
pub struct PyPathBatch {
    entries: Vec<Entry>,
}

impl PyPathBatch {
    fn check_index(&self, i: &Bound<'_, PyAny>) -> BindResult<usize> {
        let k = convert::index(i, "i", 0)?;
        let n = self.entries.len();
        if k >= n {
            return Err(convert::err(CoreError::BadSetting {
                name: "i".into(),
                expected: format!("a path index in 0..{n}"),
                got: k.to_string(),
            }));
        }
        Ok(k)
    }
}

#[pymethods]
impl PyPathBatch {
    /// The paths of the settings `paths` (dicts, as `WaypointPath.to_core()` gives them), at
    /// least one; errors name them `paths[i]`.
    #[new]
    fn new(paths: &Bound<'_, PyAny>) -> BindResult<Self> {
        let list: Vec<Bound<'_, PyAny>> = paths
            .extract()
            .map_err(|_| type_err("paths", "a list of path settings (dicts)", paths))?;
        if list.is_empty() {
            return Err(convert::err(CoreError::BadSetting {
                name: "paths".into(),
                expected: "at least 1 path".into(),
                got: "0".into(),
            }));
        }
        let entries = list
            .iter()
            .enumerate()
            .map(|(i, p)| Entry::read(p, &format!("paths[{i}]")))
            .collect::<BindResult<_>>()?;
        Ok(Self { entries })
    }

    fn __len__(&self) -> usize {
        self.entries.len()
    }

    /// Put the path of the settings `path` in place of path `i` (checked first: a refused path
    /// changes nothing).
    fn replace(&mut self, i: &Bound<'_, PyAny>, path: &Bound<'_, PyAny>) -> BindResult<()> {
        let k = self.check_index(i)?;
        self.entries[k] = Entry::read(path, "path")?;
        Ok(())
    }

    /// `(n,)` the number of legs of each path (the leg index of a finished path).
    fn legs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self.entries.iter().map(|e| e.path.legs() as i64).collect();
        v.into_pyarray(py)
    }

    /// `(n,)` the length of each path (m).
    fn lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.entries.iter().map(|e| e.path.length()).collect();
        v.into_pyarray(py)
    }

    /// Where vessel `i` at `positions[i] = [x, y]` is relative to path `i` on leg `legs[i]`
    /// (`0 <= legs[i] <= legs()[i]`); with `advance`, the switching rule is applied first
    /// (`Path::advance`, as the loop does once at the start of each step). Returns a dict of
    /// `(n,)` arrays: `leg`, `finished`, `e`, `s`, `s_total`, `pi_p`, `curvature`, `speed`,
    /// `to_go`, `turn`.
    #[pyo3(signature = (positions, legs, advance = true))]
    fn locate<'py>(
        &self,
        py: Python<'py>,
        positions: &Bound<'py, PyAny>,
        legs: &Bound<'py, PyAny>,
        advance: bool,
    ) -> BindResult<Located<'py>> {
        let n = self.entries.len();
        let positions: PyReadonlyArray2<'py, f64> = positions
            .extract()
            .map_err(|_| type_err("positions", &format!("a ({n}, 2) float64 array"), positions))?;
        let legs_arr: PyReadonlyArray1<'py, i64> = legs
            .extract()
            .map_err(|_| type_err("legs", &format!("a ({n},) int64 array"), legs))?;
        if positions.shape() != [n, 2] {
            return Err(convert::err(CoreError::WrongShape {
                name: "positions".into(),
                expected: format!("({n}, 2)"),
                got: positions.shape().to_vec(),
            }));
        }
        if legs_arr.shape() != [n] {
            return Err(convert::err(CoreError::WrongShape {
                name: "legs".into(),
                expected: format!("({n},)"),
                got: legs_arr.shape().to_vec(),
            }));
        }
        let xy = positions.as_array();
        let held = legs_arr.as_array();
        let out = guarded("PathBatchCore.locate", || {
            let mut legs_in = Vec::with_capacity(n);
            for (i, entry) in self.entries.iter().enumerate() {
                let k = held[i];
                let last = entry.path.legs();
                if k < 0 || k as u64 > last as u64 {
                    return Err(convert::err(CoreError::BadSetting {
                        name: format!("legs[{i}]"),
                        expected: format!("a leg index in 0..={last} ({last}: finished)"),
                        got: k.to_string(),
                    }));
                }
                for j in 0..2 {
                    usvcore_core::error::finite(format_args!("positions[{i}, {j}]"), xy[[i, j]])?;
                }
                legs_in.push(k as usize);
            }
            Ok(self.geometry(&xy, &legs_in, advance))
        })?;
        let [e, s, s_total, pi_p, curvature, speed, to_go, turn] = out.columns;
        Ok(Located {
            leg: out.legs.into_pyarray(py),
            finished: out.finished.into_pyarray(py),
            e: e.into_pyarray(py),
            s: s.into_pyarray(py),
            s_total: s_total.into_pyarray(py),
            pi_p: pi_p.into_pyarray(py),
            curvature: curvature.into_pyarray(py),
            speed: speed.into_pyarray(py),
            to_go: to_go.into_pyarray(py),
            turn: turn.into_pyarray(py),
        })
    }
}

/// [`PyPathBatch::locate`]'s values before they become arrays.
struct Geometry {
    legs: Vec<i64>,
    finished: Vec<bool>,
    /// `e, s, s_total, pi_p, curvature, speed, to_go, turn`.
    columns: [Vec<f64>; 8],
}

impl PyPathBatch {
    /// The geometry of checked arguments.
    fn geometry(&self, xy: &ArrayView2<'_, f64>, held: &[usize], advance: bool) -> Geometry {
        let n = self.entries.len();
        let mut legs = Vec::with_capacity(n);
        let mut finished = Vec::with_capacity(n);
        let mut columns: [Vec<f64>; 8] = std::array::from_fn(|_| Vec::with_capacity(n));
        for (i, entry) in self.entries.iter().enumerate() {
            let (x, y) = (xy[[i, 0]], xy[[i, 1]]);
            let path = &entry.path;
            let k = if advance {
                path.advance(held[i], x, y)
            } else {
                held[i]
            };
            let p = path.locate(k, x, y);
            let last = path.legs();
            let turn = if k + 1 < last {
                wrap_angle(path.locate(k + 1, x, y).pi_p - p.pi_p)
            } else {
                0.0
            };
            let to_go = entry.ends[p.leg] - p.s_total;
            legs.push(k as i64);
            finished.push(p.finished);
            let values = [
                p.e,
                p.s,
                p.s_total,
                p.pi_p,
                p.curvature,
                p.speed,
                to_go,
                turn,
            ];
            for (c, v) in columns.iter_mut().zip(values) {
                c.push(v);
            }
        }
        Geometry {
            legs,
            finished,
            columns,
        }
    }
}
