//! `tilth geometry` (placeholder until its owner fills it in).

#[derive(clap::Args)]
pub struct GeometryArgs {}

pub fn run(_args: GeometryArgs) -> anyhow::Result<()> {
    Err(crate::error::input("`tilth geometry` is not implemented yet"))
}
