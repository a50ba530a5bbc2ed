//! The Python module `constrained_servo`: the control law of Kermorgant & Chaumette (T-RO 2014),
//! its weights, feature groups built from numpy arrays and the 2D toy robot of §III-C4 and §IV,
//! over the `constrained-servo` crate without ViSP. Errors are Python exceptions carrying the
//! crate's messages unchanged.

mod arrays;
mod campaign;
mod control;
mod toy;
mod weights;

use pyo3::prelude::*;

#[pymodule]
fn constrained_servo(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    control::register(module)?;
    weights::register(module)?;
    toy::register(module)?;
    campaign::register(module)?;
    Ok(())
}
