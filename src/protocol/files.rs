//! Lab, Grid and Parameters XML files (spec §8) (owner: files work).
