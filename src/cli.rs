//! placeholder
#[derive(clap::Parser)]
pub struct Cli {
    #[arg(long, value_enum, default_value = "human")]
    pub log_format: LogFormat,
}
pub fn init_tracing(_f: LogFormat) {}
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum LogFormat {
    Human,
}
pub fn run(_c: Cli) -> anyhow::Result<()> {
    Ok(())
}
