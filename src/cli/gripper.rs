//! `graspmap gripper`: show a preset or a TOML file.

use clap::Args;
use graspmap::Gripper;

/// Arguments of `graspmap gripper`.
#[derive(Debug, Args)]
pub(crate) struct GripperArgs {
    /// Print this preset (or TOML file) as TOML.
    #[arg(long, value_name = "PRESET|FILE.toml", default_value = "jaw-100")]
    pub show: String,
    /// List the preset names.
    #[arg(long)]
    pub list: bool,
}

/// Runs `graspmap gripper`.
pub(super) fn run(args: GripperArgs) -> anyhow::Result<()> {
    if args.list {
        for (name, _) in graspmap::gripper::PRESETS {
            println!("{name}");
        }
        return Ok(());
    }
    print!("{}", Gripper::resolve(&args.show)?.to_toml());
    Ok(())
}
