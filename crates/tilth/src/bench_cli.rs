//! `tilth bench` (placeholder until its owner fills it in).

#[derive(clap::Args)]
pub struct BenchArgs {}

pub fn run(_args: BenchArgs) -> anyhow::Result<()> {
    Err(crate::error::input("`tilth bench` is not implemented yet"))
}
