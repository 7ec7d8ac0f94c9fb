//! Trajectory preprocessing (to be written).
