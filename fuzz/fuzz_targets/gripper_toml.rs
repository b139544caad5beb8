#![no_main]
//! The gripper TOML reader on arbitrary text.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = graspmap::Gripper::from_toml_str(std::path::Path::new("g.toml"), text);
    }
});
