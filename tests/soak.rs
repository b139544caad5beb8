//! A short soak of the persistent GPU scorer: 150 calls with clouds and pose sets of
//! varying sizes; resident memory at call 150 within 10 % of call 50 (RELIABILITY.md has
//! the 1 000-call run). Alone in its file, so that no other test shares the process.

mod common;

#[test]
fn the_persistent_gpu_scorer_keeps_its_memory_flat() {
    if !common::gpu_or_skip("the soak test") {
        return;
    }
    let marks = graspmap::workflows::bench::soak(150, 50, &mut |_| {}).expect("the soak runs");
    let at = |c: usize| marks.iter().find(|m| m.call == c).unwrap().resident_kib as f64;
    let (early, late) = (at(50), at(150));
    assert!(early > 0.0, "no /proc/self/statm");
    assert!(
        (late - early).abs() <= 0.1 * early,
        "resident memory went from {early} KiB at call 50 to {late} KiB at call 150"
    );
}
