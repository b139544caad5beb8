//! Library enums keep the names the command line always took, in both directions.

use graspmap::base::names::Named;
use graspmap::cloud::{NormalsMode, Units};
use graspmap::render::{colormap::Colormap, Projection};
use graspmap::score::Backend;

fn round_trips<T: Named + std::fmt::Debug>(names: &[&str]) {
    let listed: Vec<&str> = T::CHOICES.iter().map(|(_, n, _)| *n).collect();
    assert_eq!(listed, names);
    for (v, n, help) in T::CHOICES {
        assert_eq!(T::from_name(n), Ok(*v));
        assert_eq!(v.name(), *n);
        assert!(!help.is_empty());
    }
    let e = T::from_name("nonsense").unwrap_err();
    assert!(names.iter().all(|n| e.contains(n)), "{e}");
}

#[test]
fn every_named_enum_keeps_the_names_the_cli_always_took() {
    round_trips::<Backend>(&["auto", "cpu", "gpu"]);
    round_trips::<Units>(&["m", "mm"]);
    round_trips::<NormalsMode>(&["auto", "file", "estimate"]);
    round_trips::<Colormap>(&["viridis", "turbo", "gray"]);
    round_trips::<Projection>(&["sphere", "equirect", "mollweide"]);
}
