//! One robot's async UDP link to a simulator (owner: link work).
