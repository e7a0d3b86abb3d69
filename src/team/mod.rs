//! The team supervisor (owner: team work).
