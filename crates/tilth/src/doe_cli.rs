//! `tilth doe` (placeholder until its owner fills it in).

#[derive(clap::Args)]
pub struct DoeArgs {}

pub fn run(_args: DoeArgs) -> anyhow::Result<()> {
    Err(crate::error::input("`tilth doe` is not implemented yet"))
}
