//! `heliodon.render` and `heliodon.Scene`'s compiled half: scenes from files, TOML text or
//! Python dicts (through TOML, so every key gets the scene file's checks and messages), frames
//! rendered on a worker thread while the calling thread keeps the GIL free, reports progress
//! and watches for Ctrl-C.
//!
//! Cancelling: the caller returns `KeyboardInterrupt` at its next poll (20 ms) and leaves the
//! render thread behind, detached. The facade's progress callback runs after each finished
//! row on the renderer's workers; once cancelled it unwinds with a private payload
//! (`resume_unwind`, which skips the panic hook, so nothing is printed) and the thread
//! catches it. The renderer skips the rows it has not started once a progress callback
//! unwinds, so the abandoned thread ends after the rows in flight; the scene is owned by
//! that thread, its poisoned lock dies with it.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::time::Duration;

use heliodon::{Frame, RenderOptions, RenderSettings, Scene};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArray3};
use pyo3::exceptions::{PyOSError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::{facade_error, image_array, value_error};

/// How often the waiting thread checks for signals and reports progress.
const POLL: Duration = Duration::from_millis(20);

/// The unwinding payload of a cancelled render.
struct Cancelled;

/// A Python value (the scene file's vocabulary: tables, arrays, strings, numbers, booleans)
/// as TOML; `key` names it in errors.
fn to_toml(key: &str, value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(value.extract()?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(value.extract()?));
    }
    if let Ok(dict) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in dict.iter() {
            let name: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{key}: table keys must be strings")))?;
            let path = if key.is_empty() {
                name.clone()
            } else {
                format!("{key}.{name}")
            };
            if !v.is_none() {
                table.insert(name, to_toml(&path, &v)?);
            }
        }
        return Ok(toml::Value::Table(table));
    }
    if value.is_instance_of::<PyList>()
        || value.is_instance_of::<PyTuple>()
        || value.hasattr("tolist")?
    {
        let items = if value.hasattr("tolist")? {
            value.call_method0("tolist")?
        } else {
            value.clone()
        };
        if !(items.is_instance_of::<PyList>() || items.is_instance_of::<PyTuple>()) {
            return to_toml(key, &items);
        }
        let array = items
            .try_iter()?
            .enumerate()
            .map(|(i, v)| to_toml(&format!("{key}[{i}]"), &v?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(array));
    }
    Err(PyTypeError::new_err(format!(
        "{key}: a {} is not a scene value (table, list, string, number or bool)",
        value.get_type().name()?
    )))
}

/// TOML text of a scene given as a dict with the scene file's keys.
#[pyfunction]
fn scene_dict_to_toml(scene: &Bound<'_, PyDict>) -> PyResult<String> {
    let value = to_toml("", scene.as_any())?;
    toml::to_string(&value).map_err(value_error)
}

/// A TOML value as Python (tables → dicts, arrays → lists, datetimes → strings).
fn to_python<'py>(py: Python<'py>, value: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let list = PyList::empty(py);
            for v in a {
                list.append(to_python(py, v)?)?;
            }
            list.into_any()
        }
        toml::Value::Table(t) => {
            let dict = PyDict::new(py);
            for (k, v) in t {
                dict.set_item(k, to_python(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

/// Parses scene TOML text into a dict (the syntax only; the keys are checked on render), with
/// the scene file's one-line syntax error.
#[pyfunction]
fn scene_toml_to_dict<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    let value: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| value_error(e.message().to_string()))?;
    to_python(py, &toml::Value::Table(value))
}

/// Loads a scene (a file, or TOML text with relative paths resolved against `base`).
fn load(scene: &str, is_path: bool, base: &str) -> heliodon::Result<Scene> {
    if is_path {
        Scene::load(scene)
    } else {
        Scene::from_toml_str(scene, base)
    }
}

/// The frame count and each frame's time (ISO 8601 or None) of a scene.
#[pyfunction]
fn scene_frames(
    py: Python<'_>,
    scene: &str,
    is_path: bool,
    base: &str,
) -> PyResult<Vec<Option<String>>> {
    let scene = py
        .detach(|| load(scene, is_path, base))
        .map_err(facade_error)?;
    Ok(scene
        .frames()
        .iter()
        .map(|f| f.time.map(|t| t.to_rfc3339()))
        .collect())
}

/// One rendered frame as Python: (radiance (H, W, 3), alpha (H, W), shadow (H, W, 3) or None,
/// metadata dict).
type PyFrame<'py> = (
    Bound<'py, PyArray3<f32>>,
    Bound<'py, PyArray2<f32>>,
    Option<Bound<'py, PyArray3<f32>>>,
    Bound<'py, PyDict>,
);

fn frame_to_python<'py>(
    py: Python<'py>,
    frame: Frame,
    settings: &RenderSettings,
) -> PyResult<PyFrame<'py>> {
    let metadata = PyDict::new(py);
    metadata.set_item("frame", frame.info.index)?;
    metadata.set_item("time", frame.info.time.map(|t| t.to_rfc3339()))?;
    metadata.set_item("sun_direction", frame.sun_direction)?;
    metadata.set_item("spp", settings.spp)?;
    metadata.set_item("mean_spp", frame.mean_spp)?;
    metadata.set_item("seed", settings.seed)?;
    metadata.set_item("splits", settings.splits)?;
    metadata.set_item("light_samples", settings.light_samples)?;
    metadata.set_item("discarded_samples", frame.discarded_samples)?;
    let (w, h) = (frame.alpha.width() as usize, frame.alpha.height() as usize);
    let alpha: Vec<f32> = frame.alpha.data().iter().step_by(3).copied().collect();
    let alpha = Array2::from_shape_vec((h, w), alpha).map_err(value_error)?;
    let shadow = frame.shadow.map(|s| image_array(py, s)).transpose()?;
    Ok((
        image_array(py, frame.radiance)?,
        alpha.into_pyarray(py),
        shadow,
        metadata,
    ))
}

/// Renders `frames` (default: frame 0) of a scene on a worker thread. The calling thread
/// waits without the GIL, every 20 ms calls `progress(rows_done, rows_total)` when rows have
/// finished and checks for signals: Ctrl-C (or an exception from `progress`) stops the
/// render within about a row and raises.
#[pyfunction]
#[pyo3(signature = (scene, is_path, base, frames=None, spp=None, seed=None, threads=None, progress=None, spread=false, splits=None, light_samples=None))]
#[allow(clippy::too_many_arguments)]
fn render_frames<'py>(
    py: Python<'py>,
    scene: &str,
    is_path: bool,
    base: &str,
    frames: Option<Vec<usize>>,
    spp: Option<u32>,
    seed: Option<u64>,
    threads: Option<usize>,
    progress: Option<Bound<'py, PyAny>>,
    spread: bool,
    splits: Option<u32>,
    light_samples: Option<u32>,
) -> PyResult<Vec<PyFrame<'py>>> {
    if let Some(n) = threads {
        if n == 0 || n > 1024 {
            return Err(value_error(format!("threads {n} is outside [1, 1024]")));
        }
    }
    let scene = py
        .detach(|| load(scene, is_path, base))
        .map_err(facade_error)?;
    let count = scene.frames().len();
    let frames = frames.unwrap_or_else(|| vec![0]);
    if let Some(&index) = frames.iter().find(|&&i| i >= count) {
        return Err(value_error(format!(
            "frame {index} is outside the scene's {count} frame(s) [0, {}]",
            count.saturating_sub(1)
        )));
    }
    let options = RenderOptions {
        spp,
        seed,
        spread,
        splits,
        light_samples,
        ..RenderOptions::default()
    };
    let settings = scene.settings(&options).map_err(facade_error)?;
    let refinement = scene.refinement(&options).map_err(facade_error)?;
    let pool = {
        let builder = rayon::ThreadPoolBuilder::new();
        match threads {
            Some(n) => builder.num_threads(n),
            None => builder,
        }
        .build()
        .map_err(|e| PyOSError::new_err(format!("thread pool: {e}")))?
    };
    let total = settings.height.saturating_mul(frames.len() as u32);
    let done = Arc::new(AtomicU32::new(0));
    let cancel = Arc::new(AtomicBool::new(false));
    let (worker_done, worker_cancel) = (Arc::clone(&done), Arc::clone(&cancel));
    // A detached thread that owns the scene: on Ctrl-C the caller returns at once while the
    // render winds down behind it (it ends after the rows in flight).
    let worker = std::thread::spawn(move || {
        let row_done = |_: u32| {
            worker_done.fetch_add(1, Ordering::Relaxed);
            if worker_cancel.load(Ordering::Relaxed) {
                resume_unwind(Box::new(Cancelled));
            }
        };
        catch_unwind(AssertUnwindSafe(|| {
            pool.install(|| {
                frames
                    .iter()
                    .map(|&i| scene.render_with(i, &settings, &refinement, &row_done))
                    .collect::<heliodon::Result<Vec<Frame>>>()
            })
        }))
    });
    let mut reported = 0;
    while !worker.is_finished() {
        py.detach(|| std::thread::sleep(POLL));
        let now = done.load(Ordering::Relaxed).min(total);
        let reply = match &progress {
            Some(callback) if now != reported => callback.call1((now, total)).map(|_| ()),
            _ => Ok(()),
        };
        reported = now;
        if let Err(err) = reply.and_then(|()| py.check_signals()) {
            cancel.store(true, Ordering::Relaxed);
            return Err(err);
        }
    }
    let rendered = match py.detach(|| worker.join()) {
        Ok(Ok(result)) => result.map_err(facade_error)?,
        Ok(Err(payload)) | Err(payload) => resume_unwind(payload),
    };
    if let Some(callback) = &progress {
        callback.call1((total, total))?;
    }
    rendered
        .into_iter()
        .map(|f| frame_to_python(py, f, &settings))
        .collect()
}

/// Adds this module's functions to `heliodon._heliodon`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(render_frames, m)?)?;
    m.add_function(wrap_pyfunction!(scene_frames, m)?)?;
    m.add_function(wrap_pyfunction!(scene_dict_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(scene_toml_to_dict, m)?)?;
    Ok(())
}
