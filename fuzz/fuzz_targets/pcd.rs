#![no_main]
//! The PCD reader on arbitrary bytes: an error, never a panic or a hang.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = graspmap::cloud::read_bytes(std::path::Path::new("x.pcd"), data);
});
