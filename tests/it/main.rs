//! All integration tests compile into this one binary (one link, not one per file).

mod allocation;
mod api;
mod bad_input;
mod batching;
mod flight;
mod flyable;
mod ground;
mod hardening;
mod helpers;
mod improve;
mod learning;
mod load;
mod package;
mod policy;
mod render;
mod search;
mod sim;
mod strike;
mod train;
mod unchanged;
mod unchanged_answers;
