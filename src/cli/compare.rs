//! `graspmap compare`: two maps, or a map and an empirical map.

use std::path::PathBuf;

use clap::Args;
use graspmap::map::folder::MapTable;
use graspmap::workflows::compare;

/// Arguments of `graspmap compare`.
#[derive(Debug, Args)]
pub(crate) struct CompareArgs {
    /// The first map folder (or its map.csv).
    pub map_a: PathBuf,
    /// A second map on the same pose grid, or an empirical map CSV (pose,quality, or the pose columns and quality).
    pub map_b: PathBuf,
    /// The measure compared.
    #[arg(long, default_value = "q_fs")]
    pub measure: String,
    /// The second map's column compared with --measure (held or stable of an empirical map
    /// folder, as graspmap-sim --poses all writes it) [default: --measure].
    #[arg(long, value_name = "MEASURE")]
    pub measure_b: Option<String>,
    /// Eq. 6's tolerance.
    #[arg(long, default_value_t = 0.1)]
    pub tolerance: f32,
    /// Write comparison.json and a side-by-side picture (comparison.png) here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Runs `graspmap compare`.
pub(super) fn run(args: CompareArgs, quiet: bool) -> anyhow::Result<()> {
    let a = MapTable::read(&args.map_a)?;
    let measure_b = args.measure_b.as_deref().unwrap_or(&args.measure);
    let b_is_map = args.map_b.is_dir()
        || MapTable::read(&args.map_b).is_ok_and(|t| t.column(measure_b).is_ok());
    let com = a.com()?;
    let (comparison, b_values) = if b_is_map {
        let b = MapTable::read(&args.map_b)?;
        let c = compare::compare_columns(&a, &b, &args.measure, measure_b, args.tolerance)?;
        let v = compare::values(&b, measure_b)?;
        (
            c,
            b.status
                .iter()
                .zip(v)
                .map(|(s, v)| (*s == graspmap::Status::Ok).then_some(v))
                .collect::<Vec<_>>(),
        )
    } else {
        let e = compare::read_empirical(&args.map_b, &a)?;
        let mut per_pose = vec![None; a.len()];
        for (i, q) in &e {
            per_pose[*i] = Some(*q);
        }
        (
            compare::compare_empirical(&a, &e, &args.measure, args.tolerance)?,
            per_pose,
        )
    };
    if !quiet {
        println!(
            "{} poses compared on {}{}",
            comparison.poses,
            comparison.measure,
            comparison
                .measure_b
                .as_ref()
                .map_or(String::new(), |b| format!(" against {b}"))
        );
        println!(
            "  Eq. 6 agreement (|a - b| <= {}): {:.1} %",
            comparison.tolerance, comparison.agreement_percent
        );
        println!("  Pearson r: {:.4}", comparison.pearson_r);
        println!("  mean |a - b|: {:.4}", comparison.mean_abs_difference);
        for (sa, row) in &comparison.confusion {
            println!("  {sa:<11} -> {row:?}");
        }
    }
    if let Some(out) = &args.out {
        std::fs::create_dir_all(out)?;
        graspmap::base::files::write_atomic(
            &out.join("comparison.json"),
            serde_json::to_string_pretty(&comparison)?.as_bytes(),
        )?;
        let va = compare::values(&a, &args.measure)?;
        let a_values: Vec<Option<f32>> = a
            .status
            .iter()
            .zip(va)
            .map(|(s, v)| (*s == graspmap::Status::Ok).then_some(v))
            .collect();
        let pa = compare::direction_values(&a, &a_values, com);
        let pb = compare::direction_values(&a, &b_values, com);
        let labels = [
            args.map_a.display().to_string(),
            args.map_b.display().to_string(),
        ];
        graspmap::render::side_by_side(
            &pa,
            &pb,
            [&labels[0], &labels[1]],
            &args.measure,
            graspmap::render::Colormap::Viridis,
        )
        .save_png(&out.join("comparison.png"))?;
        if !quiet {
            println!("wrote {}/comparison.json and comparison.png", out.display());
        }
    }
    Ok(())
}
