//! Library enums chosen by name: the command line's flag values and Python's strings come
//! from one list per enum, so the library itself knows nothing of either.

/// An enum whose values have names (and a line of help each).
pub trait Named: Sized + Copy + PartialEq + 'static {
    /// Every value, its name and its help, in order.
    const CHOICES: &'static [(Self, &'static str, &'static str)];

    /// The value's name.
    fn name(self) -> &'static str {
        Self::CHOICES
            .iter()
            .find(|(v, _, _)| *v == self)
            .map_or("", |(_, n, _)| n)
    }

    /// The value of `name`, or an error listing the names.
    fn from_name(name: &str) -> Result<Self, String> {
        Self::CHOICES
            .iter()
            .find(|(_, n, _)| *n == name)
            .map(|(v, _, _)| *v)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::CHOICES.iter().map(|(_, n, _)| *n).collect();
                format!("'{name}' is not one of {}", names.join(", "))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::Named;
    use crate::cloud::{NormalsMode, Units};
    use crate::render::{colormap::Colormap, Projection};
    use crate::score::Backend;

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
}
