//! The embedded simulator (owner: simulator work).
