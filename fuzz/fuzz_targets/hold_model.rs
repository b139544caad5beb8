#![no_main]
//! The p_hold model reader (SPEC §16) on arbitrary text: an error or a model whose every
//! probability is a number in [0, 1].

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(model) = graspmap::score::HoldModel::parse(text, "m.json") {
            let p = graspmap::score::hold::hold_probability(&model, &[0.01; 9]);
            assert!((0.0..=1.0).contains(&p), "{p}");
        }
    }
});
