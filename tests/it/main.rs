//! All integration tests compile into this one binary (one link, not one per file).

mod api;
mod helpers;
mod policy;
mod sim;
mod train;
