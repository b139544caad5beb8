#![no_main]
//! The poses CSV reader (`score --poses`) on arbitrary bytes.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = graspmap::map::poses_csv::read_poses_from(std::path::Path::new("poses.csv"), data);
});
