//! The `stochray` Python package's extension module, `stochray._stochray`.
//!
//! A thin layer: scenes are loaded and rendered by the library's render job
//! (`stochray::job`), films and images read and written by `stochray::image_io`;
//! this crate only converts arguments, arrays and errors, and keeps Python
//! responsive while the library works (the interpreter is released, Ctrl-C is
//! checked every 100 ms, progress is reported from the calling thread).

mod errors;
mod film;
mod image;
mod scene;
mod wait;

use pyo3::prelude::*;

#[pymodule]
fn _stochray(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SceneError", m.py().get_type::<errors::SceneError>())?;
    m.add_class::<film::Film>()?;
    m.add_class::<scene::Scene>()?;
    m.add_function(wrap_pyfunction!(scene::load, m)?)?;
    m.add_function(wrap_pyfunction!(scene::render, m)?)?;
    m.add_function(wrap_pyfunction!(scene::render_film, m)?)?;
    m.add_function(wrap_pyfunction!(film::merge, m)?)?;
    m.add_function(wrap_pyfunction!(film::read_film, m)?)?;
    m.add_function(wrap_pyfunction!(image::read_image, m)?)?;
    m.add_function(wrap_pyfunction!(image::write_image, m)?)?;
    m.add_function(wrap_pyfunction!(image::denoise, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
