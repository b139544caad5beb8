//! Command-line arguments built from the library's table of options
//! (`graspmap::options::OPTIONS`): each group of the table becomes a set of clap arguments,
//! checked by the library's own reader, so the flags, their help, defaults and messages are
//! the library's. The parsed arguments keep the values given; [`Settings`] gives them
//! meaning.

use clap::builder::PossibleValue;
use clap::parser::ValueSource;
use clap::{Arg, ArgAction, ArgMatches, Command};
use graspmap::options::{OptionDef, Settings};

/// The clap argument of one option.
pub(crate) fn arg(o: &'static OptionDef) -> Arg {
    let long: &'static str = Box::leak(o.flag()[2..].to_string().into_boxed_str());
    let mut a = Arg::new(o.name).long(long).help(o.help);
    let Some(value_name) = o.value_name else {
        return a.action(ArgAction::SetTrue);
    };
    a = a
        .value_name(value_name)
        .action(if o.repeated {
            ArgAction::Append
        } else {
            ArgAction::Set
        })
        .allow_hyphen_values(o.negative);
    if let Some(d) = o.default {
        a = a.default_value(d);
    }
    if let Some(r) = o.requires {
        a = a.requires(r);
    }
    a.value_parser(TableParser(o))
}

/// The value parser of a table option: the library checks the text (so the command line's
/// message is the library's, as Python's is), and a choice lists its values in `--help`.
#[derive(Clone)]
struct TableParser(&'static OptionDef);

impl clap::builder::TypedValueParser for TableParser {
    type Value = String;

    fn parse_ref(
        &self,
        cmd: &Command,
        arg: Option<&Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<String, clap::Error> {
        let arg = arg.map_or_else(|| self.0.flag(), ToString::to_string);
        let fail = |message: String| {
            clap::Error::raw(
                clap::error::ErrorKind::ValueValidation,
                format!(
                    "invalid value '{}' for '{arg}': {message}\n",
                    value.to_string_lossy()
                ),
            )
            .with_cmd(cmd)
        };
        let text = value
            .to_str()
            .ok_or_else(|| fail("not valid UTF-8".into()))?;
        self.0.check(text).map_err(fail)?;
        Ok(text.to_string())
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        (!self.0.choices.is_empty()).then(|| {
            Box::new(
                self.0
                    .choices
                    .iter()
                    .map(|(name, help)| PossibleValue::new(*name).help(*help)),
            ) as Box<dyn Iterator<Item = PossibleValue>>
        })
    }
}

/// `cmd` with the arguments of the options `set` (a group, or the page's options).
pub(crate) fn add(cmd: Command, set: impl Iterator<Item = &'static OptionDef>) -> Command {
    set.fold(cmd, |c, o| c.arg(arg(o)))
}

/// The values of the options `set` given on the command line (defaults are the table's,
/// applied by [`Settings::new`]), in the table's order, each as its text.
pub(crate) fn given(
    m: &ArgMatches,
    set: impl Iterator<Item = &'static OptionDef>,
) -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    for o in set {
        if o.is_switch() {
            if m.get_flag(o.name) {
                out.push((o.name, "true".to_string()));
            }
        } else if m.value_source(o.name) == Some(ValueSource::CommandLine) {
            for v in m.get_many::<String>(o.name).into_iter().flatten() {
                out.push((o.name, v.clone()));
            }
        }
    }
    out
}

/// Applies `values` to `settings`; every value was checked by clap, so a failure here is a
/// value that only fails beside another.
pub(crate) fn apply(
    settings: &mut Settings,
    values: &[(&'static str, String)],
) -> anyhow::Result<()> {
    for (name, text) in values {
        settings.set(name, text)?;
    }
    Ok(())
}

/// Implements clap's `Args` for a struct `$t { values }` holding the given values of the
/// options `$set` (an iterator over the table: a group, or the page's options).
macro_rules! group_args {
    ($t:ident, $set:expr) => {
        impl clap::FromArgMatches for $t {
            fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
                Ok($t {
                    values: $crate::cli::options::given(m, $set),
                })
            }
            fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
                *self = Self::from_arg_matches(m)?;
                Ok(())
            }
        }
        impl clap::Args for $t {
            fn augment_args(cmd: clap::Command) -> clap::Command {
                $crate::cli::options::add(cmd, $set)
            }
            fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
                $crate::cli::options::add(cmd, $set)
            }
        }
    };
}
pub(crate) use group_args;
