//! The simulated world of §V: the gantry robot ([`robot`]), the scene it works in ([`scene`]),
//! described by a TOML scenario ([`scenario`]) with the object's CAD model ([`cad`]) and the
//! landmark's layout ([`landmark`]); [`conditions`] makes a scenario harder from the command line.

pub mod cad;
pub mod conditions;
pub mod landmark;
pub mod robot;
pub mod scenario;
pub mod scene;
