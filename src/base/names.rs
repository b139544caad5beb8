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
