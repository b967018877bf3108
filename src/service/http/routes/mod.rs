//! The handlers, one file per resource. Each turns its request into the domain's terms
//! (a [`crate::service::app::plan_job::PlanJob`] for planning), calls the application layer and answers
//! in the negotiated form; errors are [`crate::service::error::ApiError`]s throughout.

pub mod health;
pub mod models;
pub mod page;
pub mod plan;
pub mod scenarios;
