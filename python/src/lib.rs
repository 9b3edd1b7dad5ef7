//! `gearopt._gearopt`: the native half of the Python module `gearopt`.
//!
//! Each function calls the library's front door (`gearopt::Design`,
//! `gearopt::recommend`) with the GIL released and returns what the CLI
//! prints with `--json`, converted to Python objects (dicts, lists,
//! numbers; `null` is `None`, as in the JSON), with numpy arrays for the
//! columns of sweeps and curves. Errors raise `InputError` (what the CLI
//! exits 2 for) or `RunError` (exit 1), with the CLI's message and, for a
//! value out of range, its `field`, `value` and `expected` as attributes.
//! The Python half (`python/gearopt/__init__.py`) wraps these in the
//! documented API.

use std::path::PathBuf;

use numpy::IntoPyArray;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;

create_exception!(
    _gearopt,
    GearoptError,
    PyException,
    "Every error gearopt raises."
);
create_exception!(
    _gearopt,
    InputError,
    GearoptError,
    "Bad input (what the CLI exits 2 for): a value out of range, an unknown key, a file that \
     cannot be read. `field`, `value` and `expected` name the value when it is one."
);
create_exception!(
    _gearopt,
    RunError,
    GearoptError,
    "A run that failed (what the CLI exits 1 for): a diverging integration, a file that cannot \
     be written."
);

/// The error and its causes, as the CLI prints them (`a: b: c`).
fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// The Python exception of a library error.
fn py_err(e: gearopt::Error) -> PyErr {
    let message = chain(&e);
    let input = e.is_input_error();
    Python::attach(|py| {
        let err = if input {
            InputError::new_err(message)
        } else {
            RunError::new_err(message)
        };
        let (field, value, expected) = match &e {
            gearopt::Error::Invalid {
                field,
                value,
                expected,
            } => (
                Some(field.clone()),
                Some(value.clone()),
                Some(expected.clone()),
            ),
            _ => (None, None, None),
        };
        let v = err.value(py);
        // Setting attributes on a fresh exception instance cannot fail.
        let _ = v.setattr("field", field);
        let _ = v.setattr("value", value);
        let _ = v.setattr("expected", expected);
        err
    })
}

/// `value` as Python objects, through its JSON form (the CLI's `--json`:
/// non-finite numbers become `None`, as `null` there).
fn to_py<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_value(value)
        .map_err(|e| RunError::new_err(format!("serialising the result: {e}")))?;
    pythonize::pythonize(py, &json)
        .map_err(|e| RunError::new_err(format!("converting the result: {e}")))
}

/// A Python callable as a progress callback: called with the number of
/// simulations just finished, from the worker threads (each call takes the
/// GIL); an exception it raises is reported as unraisable and the run goes
/// on.
fn progress_fn(cb: Option<Py<PyAny>>) -> Option<gearopt::ProgressFn> {
    let cb = cb?;
    Some(std::sync::Arc::new(move |n: u64| {
        Python::attach(|py| {
            if let Err(e) = cb.call1(py, (n,)) {
                e.write_unraisable(py, Some(cb.bind(py)));
            }
        })
    }))
}

/// A checked design and its train (`gearopt::Design`).
#[pyclass(name = "Design", module = "gearopt._gearopt", frozen)]
struct PyDesign {
    inner: gearopt::Design,
}

fn wrap(r: gearopt::Result<gearopt::Design>) -> PyResult<PyDesign> {
    r.map(|inner| PyDesign { inner }).map_err(py_err)
}

#[pymethods]
impl PyDesign {
    /// The design file at `path`, checked.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyDesign> {
        wrap(py.detach(|| gearopt::Design::load(&path)))
    }

    /// The design written in `text` (TOML), checked.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<PyDesign> {
        wrap(py.detach(|| gearopt::Design::from_toml(text)))
    }

    /// The design with `key` set to `value` (TOML text), as `--set`.
    fn with_value(&self, py: Python<'_>, key: &str, value: &str) -> PyResult<PyDesign> {
        wrap(py.detach(|| self.inner.with(key, value)))
    }

    /// The design as it runs in its load case `name`.
    fn load_case(&self, py: Python<'_>, name: &str) -> PyResult<PyDesign> {
        wrap(py.detach(|| self.inner.load_case(name)))
    }

    /// The design's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.spec().name.clone()
    }

    /// Plausibility warnings (valid but unlikely values), as sentences.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner
            .warnings()
            .iter()
            .map(|w| w.to_string())
            .collect()
    }

    /// The names of the design's load cases (`[[load_case]]`).
    #[getter]
    fn load_cases(&self) -> Vec<String> {
        self.inner
            .spec()
            .load_cases
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    /// `gearopt check --json`; `progress(n)` as simulations finish.
    #[pyo3(signature = (progress=None))]
    fn check<'py>(
        &self,
        py: Python<'py>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let opts = gearopt::CheckOptions {
            progress: progress_fn(progress),
            ..Default::default()
        };
        let r = py.detach(|| self.inner.check(&opts)).map_err(py_err)?;
        to_py(py, &r)
    }

    /// The phasing phi_2 a mounting angle (deg) gives (the inverse of the
    /// check's `mounting`).
    fn phi2_of_mounting(&self, mounting_angle_deg: f64) -> PyResult<f64> {
        self.inner
            .phi2_of_mounting(mounting_angle_deg)
            .map_err(py_err)
    }

    /// `gearopt check --dry-run --json`'s estimate: simulations, RK4 steps
    /// (expected, at most), memory and output bytes, and `seconds` and
    /// `seconds_max` (wall time on this machine's threads for the expected
    /// and the largest step count, every step on the scalar path).
    fn check_work<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let w = py
            .detach(|| self.inner.check_work(&gearopt::CheckOptions::default()))
            .map_err(py_err)?;
        let out = to_py(py, &w)?;
        let threads = rayon::current_num_threads();
        out.set_item("seconds", w.seconds(threads))?;
        out.set_item("seconds_max", w.seconds_max(threads))?;
        Ok(out)
    }

    /// `gearopt simulate --json`, without the time series.
    #[pyo3(signature = (speed_rpm=None, omega1=None, phi2=None, orders=3))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        speed_rpm: Option<f64>,
        omega1: Option<f64>,
        phi2: Option<f64>,
        orders: u32,
    ) -> PyResult<Bound<'py, PyAny>> {
        let spec = gearopt::SimulateSpec {
            speed_rpm,
            omega1,
            phi2,
            orders,
        };
        let r = py.detach(|| self.inner.simulate(&spec)).map_err(py_err)?;
        to_py(py, &r)
    }

    /// `gearopt sweep --json`, and `columns`: the CSV's columns, numbers
    /// as float64 arrays (NaN for an empty cell), words as lists.
    #[pyo3(signature = (speed_rpm=None, omega1=None, phi2=None, direction=None, orders=3, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        speed_rpm: Option<Vec<f64>>,
        omega1: Option<Vec<f64>>,
        phi2: Option<Vec<f64>>,
        direction: Option<&str>,
        orders: u32,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        use gearopt::analysis::sweep::Sweep;
        let direction = match direction {
            None | Some("independent") => None,
            Some("up") => Some(Sweep::Up),
            Some("down") => Some(Sweep::Down),
            Some("both") => Some(Sweep::Both),
            Some(other) => {
                return Err(py_err(gearopt::Error::invalid(
                    "direction",
                    other,
                    "None, \"up\", \"down\" or \"both\"",
                )));
            }
        };
        let spec = gearopt::SweepSpec {
            speed_rpm,
            omega1,
            phi2,
            direction,
            orders: Some(orders),
            progress: progress_fn(progress),
            ..Default::default()
        };
        let (report, columns) = py
            .detach(|| {
                let r = self.inner.sweep(&spec)?;
                let c = r.columns(self.inner.train());
                Ok((r, c))
            })
            .map_err(py_err)?;
        let out = to_py(py, &report)?;
        let cols = PyDict::new(py);
        for c in columns {
            match c.values {
                gearopt::front::ColumnValues::Numbers(v) => {
                    cols.set_item(c.name, v.into_pyarray(py))?
                }
                gearopt::front::ColumnValues::Words(v) => cols.set_item(c.name, v)?,
            }
        }
        out.set_item("columns", cols)?;
        Ok(out)
    }

    /// `gearopt stiffness --json`, and `curve`: the CSV's columns (stage,
    /// psi, g_exact, g_fourier, k_exact_n_per_m, k_fourier_n_per_m) as
    /// float64 arrays.
    fn stiffness<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let r = py.detach(|| self.inner.stiffness()).map_err(py_err)?;
        let out = to_py(py, &r)?;
        let rows = r.curve_rows();
        let curve = PyDict::new(py);
        let names = gearopt::StiffnessReport::CURVE_COLUMNS;
        for (j, name) in names.iter().enumerate() {
            let col: Vec<f64> = rows.iter().map(|r| r[j]).collect();
            curve.set_item(name, col.into_pyarray(py))?;
        }
        out.set_item("curve", curve)?;
        Ok(out)
    }

    /// `gearopt te --json`.
    #[pyo3(signature = (torques_nm=None, relief_over_range=false))]
    fn loaded_te<'py>(
        &self,
        py: Python<'py>,
        torques_nm: Option<Vec<f64>>,
        relief_over_range: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        use gearopt::design::te::{TeSettings, Torques};
        let s = TeSettings {
            torques: torques_nm.map_or(Torques::Design, Torques::List),
            relief_over_range,
            ..TeSettings::default()
        };
        let r = py.detach(|| self.inner.loaded_te(&s)).map_err(py_err)?;
        to_py(py, &r)
    }

    /// `gearopt report --json`: the review written to `out` (`.md`).
    #[pyo3(signature = (out, command=None, progress=None))]
    fn report<'py>(
        &self,
        py: Python<'py>,
        out: PathBuf,
        command: Option<String>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let spec = gearopt::ReportSpec {
            out,
            command,
            progress: progress_fn(progress),
            ..Default::default()
        };
        let r = py.detach(|| self.inner.report(&spec)).map_err(py_err)?;
        to_py(py, &r)
    }
}

/// `a, a + step, ..` up to `b`, as the CLI reads `A:B:STEP`.
#[pyfunction]
fn range(field: &str, a: f64, b: f64, step: f64) -> PyResult<Vec<f64>> {
    gearopt::range(field, a, b, step).map_err(py_err)
}

/// `gearopt recommend --json`.
#[pyfunction]
#[pyo3(signature = (ratio, base=None, allow_implausible=false, tolerance="0.01".to_string(),
    teeth=(17, 150), stage_ratio=(1.0, 7.0), allow_undercut=false, min_contact_ratio=1.2,
    pool=12, references=3, top=3, out=None, command=None, progress=None))]
#[allow(clippy::too_many_arguments)]
fn recommend<'py>(
    py: Python<'py>,
    ratio: String,
    base: Option<PyRef<'py, PyDesign>>,
    allow_implausible: bool,
    tolerance: String,
    teeth: (u32, u32),
    stage_ratio: (f64, f64),
    allow_undercut: bool,
    min_contact_ratio: f64,
    pool: usize,
    references: usize,
    top: usize,
    out: Option<PathBuf>,
    command: Option<String>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let spec = gearopt::RecommendSpec {
        base: base.map(|d| d.inner.clone()),
        allow_implausible,
        ratio,
        tolerance,
        teeth,
        stage_ratio,
        allow_undercut,
        min_contact_ratio,
        pool,
        references,
        top,
        out,
        command,
        progress: progress_fn(progress),
    };
    let r = py.detach(|| gearopt::recommend(&spec)).map_err(py_err)?;
    to_py(py, &r)
}

/// The native module.
#[pymodule]
fn _gearopt(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDesign>()?;
    m.add_function(wrap_pyfunction!(range, m)?)?;
    m.add_function(wrap_pyfunction!(recommend, m)?)?;
    m.add("GearoptError", m.py().get_type::<GearoptError>())?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("RunError", m.py().get_type::<RunError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
