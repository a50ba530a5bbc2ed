//! The simulated world of §V: the gantry robot ([`robot`]), the scene it works in ([`scene`]),
//! described by a TOML scenario ([`scenario`]) with the object's CAD model ([`cad`]) and the
//! landmark's layout ([`landmark`]).

pub mod cad;
pub mod landmark;
pub mod robot;
pub mod scenario;
pub mod scene;
