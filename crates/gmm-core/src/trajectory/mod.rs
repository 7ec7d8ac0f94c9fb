//! Trajectory preprocessing (docs/method.md §4): trim the still head and tail of a
//! run, filter noise (moving average or Savitzky–Golay), unwrap the heading
//! and resample to T points uniformly over the run's own duration.
//!
//! Series are slices (one value per sample) or `DMatrix<f64>` with one row
//! per sample, like every data set in gmm-core. Every function validates its
//! input (lengths, NaN, window sizes) and returns an error that names the
//! argument instead of producing NaN.

mod filter;
mod resample;
mod trim;
mod unwrap;

pub use filter::{moving_average, moving_average_columns, savitzky_golay, savitzky_golay_columns};
pub use resample::resample_uniform;
pub use trim::trim_still;
pub use unwrap::unwrap_angles;
