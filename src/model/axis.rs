//! Axis compensation (in progress).
