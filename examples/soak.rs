//! The persistent GPU scorer over many calls with clouds and pose sets of varying sizes:
//! its resident memory must stay flat (RELIABILITY.md records a 1 000-call run).
//!
//!     cargo run --release --example soak -- [CALLS]

fn main() -> graspmap::Result<()> {
    let calls: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1000);
    let marks = graspmap::workflows::bench::soak(calls, 100, &mut |m| {
        println!(
            "call {:>5}: {:>5} points, {:>5} poses, resident {:>7} KiB, {:.1} s",
            m.call, m.points, m.poses, m.resident_kib, m.seconds
        );
    })?;
    let at = |c: usize| marks.iter().find(|m| m.call == c).map(|m| m.resident_kib);
    if let (Some(a), Some(b)) = (at(100), marks.last().map(|m| m.resident_kib)) {
        println!(
            "resident at call 100: {a} KiB, at call {calls}: {b} KiB ({:+.1} %)",
            100.0 * (b as f64 - a as f64) / a as f64
        );
    }
    Ok(())
}
