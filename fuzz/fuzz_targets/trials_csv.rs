#![no_main]
//! The trials CSV reader (`validate --trials`) on arbitrary bytes.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ =
        graspmap::workflows::validate::read_trials_from(std::path::Path::new("trials.csv"), data);
});
