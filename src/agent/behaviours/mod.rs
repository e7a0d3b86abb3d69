//! The behaviour library: one file per behaviour.
