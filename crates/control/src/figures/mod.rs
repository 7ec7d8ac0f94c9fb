//! The paper's figures: what each one draws ([`data`], always built) and the
//! drawing into PNG files ([`draw`], behind the `figures` cargo feature, so
//! that a user of the library, such as the Python bindings, does not compile
//! plotters and the embedded font unless asked).

pub mod data;
#[cfg(feature = "figures")]
pub mod draw;

pub use data::{
    BandPoint, component_ellipses, ellipse_points, gmr_band, linspace, thick_path, velocity_series,
};
#[cfg(feature = "figures")]
pub use draw::{
    Colour, Figure, Interval, Mark, OBSTACLE, Panel, Series, demonstrations, eval_overview,
    outcome_colour, tracking_paths, variable_figure, velocities,
};
