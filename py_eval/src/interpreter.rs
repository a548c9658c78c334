//! The embedded interpreter: which venv's packages it sees, and what it reports.
//!
//! The binary links one libpython (the one `PYO3_PYTHON` named at build time; which
//! copy the loader finds at run time depends on `LD_LIBRARY_PATH`), and that
//! interpreter knows nothing of any venv. So the bridge chooses the venv explicitly —
//! `--python VENV`, else `PY_EVAL_PYTHON`, else the project's `.venv` when present —
//! takes the base interpreter's own site-packages off `sys.path`, puts the venv's
//! site-packages first (through `site.addsitedir`, so `.pth` files of editable installs
//! work) and the Python half of this crate (`py_eval/python`) before it, and reports
//! the interpreter version, prefix, loaded libpython, site-packages and the versions and
//! paths of numpy, jax, jaxlib and waymax.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Serialize;

use crate::error::{PyEvalError, Result};

/// Environment variable naming the venv when `--python` is not given.
pub const PYTHON_ENV_VAR: &str = "PY_EVAL_PYTHON";

/// The Python half of this crate, in the source tree this binary was built from.
pub const PYTHON_SOURCE_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/python");

/// Which venv the bridge uses, and who chose it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct PythonChoice {
    /// The venv folder (None: the embedded interpreter's own packages).
    pub venv: Option<PathBuf>,
    /// `--python`, `PY_EVAL_PYTHON`, `project .venv` or `none`.
    pub chosen_by: String,
}

impl PythonChoice {
    /// `flag` (from `--python`), else `PY_EVAL_PYTHON`, else `./.venv`, else the `.venv`
    /// of the source tree, else none.
    pub fn resolve(flag: Option<&Path>) -> Self {
        let pick = |venv: PathBuf, by: &str| Self {
            venv: Some(venv),
            chosen_by: by.to_string(),
        };
        if let Some(p) = flag {
            return pick(p.to_path_buf(), "--python");
        }
        if let Some(p) = std::env::var_os(PYTHON_ENV_VAR).filter(|v| !v.is_empty()) {
            return pick(PathBuf::from(p), PYTHON_ENV_VAR);
        }
        let candidates = [
            PathBuf::from(".venv"),
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv"),
        ];
        for c in candidates {
            if c.join("pyvenv.cfg").is_file() {
                return pick(c, "project .venv");
            }
        }
        Self {
            venv: None,
            chosen_by: "none".to_string(),
        }
    }

    fn key(&self) -> String {
        match &self.venv {
            Some(v) => format!("venv {}", v.display()),
            None => "no venv".to_string(),
        }
    }
}

/// Version and file of one imported package, or why it did not import.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct PackageInfo {
    /// Its `__version__`.
    pub version: Option<String>,
    /// Its `__file__`.
    pub file: Option<String>,
    /// Why it did not import.
    pub error: Option<String>,
}

/// What the embedded interpreter is and which packages it sees.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InterpreterReport {
    /// `sys.version`.
    pub python_version: String,
    /// `sys.prefix`.
    pub prefix: String,
    /// `sys.base_prefix`.
    pub base_prefix: String,
    /// The libpython the process loaded (from /proc/self/maps).
    pub libpython: Option<String>,
    /// The venv chosen, and by what.
    pub choice: PythonChoice,
    /// The venv site-packages folders put first on `sys.path`.
    pub site_packages: Vec<String>,
    /// `py_eval/__init__.py` as imported.
    pub py_eval_file: String,
    /// numpy, jax, jaxlib, waymax.
    pub packages: std::collections::BTreeMap<String, PackageInfo>,
}

impl InterpreterReport {
    /// One log line: interpreter, venv and package versions.
    pub fn line(&self) -> String {
        let pkg = |name: &str| match self.packages.get(name) {
            Some(PackageInfo {
                version: Some(v),
                file: Some(f),
                ..
            }) => format!("{name} {v} ({f})"),
            _ => format!("{name} not importable"),
        };
        format!(
            "python {} (prefix {}, {}), {} [{}], site-packages {}; {}, {}, {}",
            self.python_version.split_whitespace().next().unwrap_or(""),
            self.base_prefix,
            self.libpython
                .as_deref()
                .unwrap_or("libpython not found in maps"),
            self.choice.key(),
            self.choice.chosen_by,
            if self.site_packages.is_empty() {
                "(interpreter's own)".to_string()
            } else {
                self.site_packages.join(":")
            },
            pkg("numpy"),
            pkg("jax"),
            pkg("waymax"),
        )
    }
}

/// The started interpreter (one per process).
pub struct Bridge {
    /// What the interpreter is and sees.
    pub report: InterpreterReport,
    key: String,
}

static BRIDGE: OnceLock<Bridge> = OnceLock::new();
static STARTING: Mutex<()> = Mutex::new(());

/// Converts a Python exception into [`PyEvalError::Python`] with its traceback.
pub fn py_error(py: Python<'_>, context: &str, err: PyErr) -> PyEvalError {
    use pyo3::types::PyTracebackMethods;
    let traceback = err
        .traceback(py)
        .and_then(|tb| tb.format().ok())
        .unwrap_or_else(|| "(no Python traceback)".to_string());
    PyEvalError::Python {
        context: context.to_string(),
        message: err.to_string(),
        traceback: traceback.trim_end().to_string(),
    }
}

fn libpython_in_maps() -> Option<String> {
    let maps = std::fs::read_to_string("/proc/self/maps").ok()?;
    maps.lines()
        .filter_map(|l| l.split_whitespace().nth(5))
        .find(|p| {
            Path::new(p)
                .file_name()
                .is_some_and(|f| f.to_string_lossy().starts_with("libpython"))
        })
        .map(str::to_string)
}

/// `VENV/lib/pythonX.Y/site-packages` for the embedded `X.Y`.
fn venv_site_packages(venv: &Path, embedded: &str) -> Result<PathBuf> {
    let wanted = format!("python{embedded}");
    let sp = venv.join("lib").join(&wanted).join("site-packages");
    if sp.is_dir() {
        return Ok(sp);
    }
    let found: Vec<String> = std::fs::read_dir(venv.join("lib"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with("python"))
                .collect()
        })
        .unwrap_or_default();
    Err(PyEvalError::Venv {
        venv: venv.to_path_buf(),
        wanted: format!("lib/{wanted}/site-packages"),
        found: if found.is_empty() {
            "no lib/python*".into()
        } else {
            found.join(", ")
        },
        embedded: embedded.to_string(),
    })
}

fn configure(
    py: Python<'_>,
    choice: &PythonChoice,
) -> PyResult<std::result::Result<InterpreterReport, PyEvalError>> {
    let sys = py.import("sys")?;
    let site = py.import("site")?;
    let vi = sys.getattr("version_info")?;
    let embedded = format!(
        "{}.{}",
        vi.getattr("major")?.extract::<u32>()?,
        vi.getattr("minor")?.extract::<u32>()?
    );
    let path = sys.getattr("path")?.cast_into::<PyList>()?;
    let mut site_packages = Vec::new();
    if let Some(venv) = &choice.venv {
        let sp = match venv_site_packages(venv, &embedded) {
            Ok(sp) => sp,
            Err(e) => return Ok(Err(e)),
        };
        // Isolate like a venv without system site-packages: drop the base interpreter's.
        let mut base: Vec<String> = site.call_method0("getsitepackages")?.extract()?;
        base.push(site.call_method0("getusersitepackages")?.extract()?);
        let kept: Vec<String> = path
            .extract::<Vec<String>>()?
            .into_iter()
            .filter(|p| !base.contains(p))
            .collect();
        let before = kept.len();
        sys.setattr("path", PyList::new(py, &kept)?)?;
        let sp_str = sp.to_string_lossy().into_owned();
        site.call_method1("addsitedir", (sp_str.as_str(),))?;
        // addsitedir appends; move what it added (the folder and its .pth entries) first.
        let now: Vec<String> = sys.getattr("path")?.extract()?;
        let added: Vec<String> = now[before..].to_vec();
        let reordered: Vec<String> = added.iter().chain(now[..before].iter()).cloned().collect();
        sys.setattr("path", PyList::new(py, &reordered)?)?;
        site_packages.push(sp_str);
    }
    if Path::new(PYTHON_SOURCE_DIR).join("py_eval").is_dir() {
        // The Rust and Python halves of the bridge are one versioned pair: the source
        // tree's Python half goes before any installed copy.
        let path = sys.getattr("path")?.cast_into::<PyList>()?;
        path.insert(0, PYTHON_SOURCE_DIR)?;
    }
    let py_eval = py.import("py_eval.environment")?;
    let described = py_eval.call_method0("describe")?;
    let packages: std::collections::BTreeMap<String, PackageInfo> = described
        .cast_into::<PyDict>()?
        .iter()
        .map(|(k, v)| -> PyResult<(String, PackageInfo)> {
            let get = |key: &str| -> PyResult<Option<String>> {
                v.get_item(key)?.extract::<Option<String>>()
            };
            Ok((
                k.extract()?,
                PackageInfo {
                    version: get("version")?,
                    file: get("file")?,
                    error: get("error")?,
                },
            ))
        })
        .collect::<PyResult<_>>()?;
    let py_eval_file: String = py.import("py_eval")?.getattr("__file__")?.extract()?;
    Ok(Ok(InterpreterReport {
        python_version: sys.getattr("version")?.extract()?,
        prefix: sys.getattr("prefix")?.extract()?,
        base_prefix: sys.getattr("base_prefix")?.extract()?,
        libpython: libpython_in_maps(),
        choice: choice.clone(),
        site_packages,
        py_eval_file,
        packages,
    }))
}

/// Starts the embedded interpreter with `choice` (once per process) and returns it; a
/// later call with the same choice returns the same bridge, another choice is an error.
pub fn start(choice: &PythonChoice) -> Result<&'static Bridge> {
    let _guard = STARTING.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(b) = BRIDGE.get() {
        return if b.key == choice.key() {
            Ok(b)
        } else {
            Err(PyEvalError::AlreadyStarted {
                started: b.key.clone(),
                wanted: choice.key(),
            })
        };
    }
    let report = Python::attach(|py| {
        configure(py, choice).map_err(|e| py_error(py, "starting the embedded interpreter", e))
    })??;
    Ok(BRIDGE.get_or_init(|| Bridge {
        report,
        key: choice.key(),
    }))
}
