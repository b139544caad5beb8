//! The table of options (issue 19): every option defined once, with a help line and a
//! default that reads; the command line's scoring commands take exactly the table's options
//! besides their own few.

mod common;

use graspmap::options::{self, Group, Settings, OPTIONS};
use graspmap::render::PictureSpec;
use graspmap::Inputs;

fn help(command: &str) -> String {
    common::cli([command, "--help"]).ok()
}

/// The long flags a command's `--help` lists.
fn flags(command: &str) -> Vec<String> {
    help(command)
        .lines()
        .filter_map(|l| {
            let t = l.trim_start();
            let t = t.strip_prefix("-q, ").unwrap_or(t);
            t.strip_prefix("--")
                .map(|rest| rest.split([' ', '=']).next().unwrap_or("").to_string())
        })
        .collect()
}

#[test]
fn every_option_has_help_and_a_default_that_reads() {
    let mut names = std::collections::HashSet::new();
    for o in OPTIONS {
        assert!(names.insert(o.name), "{} twice", o.name);
        assert!(!o.help.trim().is_empty(), "{} has no help", o.name);
        assert!(
            o.name.chars().all(|c| c.is_ascii_lowercase() || c == '_'),
            "{}",
            o.name
        );
        if let Some(d) = o.default {
            o.check(d)
                .unwrap_or_else(|e| panic!("{}'s default {d}: {e}", o.name));
        }
        for (choice, _) in o.choices {
            o.check(choice)
                .unwrap_or_else(|e| panic!("{} choice {choice}: {e}", o.name));
        }
        if let Some(r) = o.requires {
            assert!(options::option(r).is_some(), "{} requires {r}", o.name);
        }
    }
    // The table's defaults are the library's: the inputs, the picture, the constants.
    let s = Settings::new("a.ply");
    assert_eq!(
        format!("{:?}", s.inputs()),
        format!("{:?}", Inputs::new("a.ply"))
    );
    assert_eq!(
        format!("{:?}", s.picture()),
        format!("{:?}", PictureSpec::default())
    );
    let default = |name: &str| options::option(name).unwrap().default.unwrap();
    assert_eq!(
        default("noise_samples").parse::<usize>().unwrap(),
        graspmap::score::robust::DEFAULT_NOISE_SAMPLES
    );
    assert_eq!(
        default("occlusion_margin").parse::<f32>().unwrap(),
        graspmap::map::pipeline::DEFAULT_OCCLUSION_MARGIN
    );
    assert_eq!(
        (s.directions(), s.rolls),
        (graspmap::Directions::Fibonacci(4096), 16)
    );
}

#[test]
fn a_bad_value_names_its_option() {
    let mut s = Settings::new("a.ply");
    let e = s.set("mu", "abc").unwrap_err().to_string();
    assert_eq!(e, "invalid mu: expected a number, got 'abc'");
    let e = s.set("knn", "2").unwrap_err().to_string();
    assert!(e.contains("knn") && e.contains("at least 3"), "{e}");
    assert!(s.set("thumb", "1").is_err());
    s.set("camera", "1,0,0").unwrap();
    s.set("camera", "0,1,0").unwrap();
    assert_eq!(s.inputs().cameras.len(), 2, "camera repeats");
    s.set("pose_noise", "0.005,3").unwrap();
    s.set("noise_samples", "8").unwrap();
    s.set("seed", "7").unwrap();
    let n = s.inputs().pose_noise.unwrap();
    assert_eq!((n.samples, n.seed), (8, 7));
}

#[test]
fn the_scoring_commands_take_the_table_and_their_own_flags() {
    let table = |groups: &[Group]| -> Vec<String> {
        OPTIONS
            .iter()
            .filter(|o| groups.contains(&o.group))
            .map(|o| o.flag()[2..].to_string())
            .collect()
    };
    use Group::{Grid, Load, Picture, Scoring};
    let cases: [(&str, &[Group], &[&str]); 5] = [
        (
            "map",
            &[Load, Scoring, Grid, Picture],
            &["quiet", "out", "no-render", "help"],
        ),
        (
            "score",
            &[Load, Scoring],
            &["quiet", "poses", "out", "help"],
        ),
        (
            "batch",
            &[Load, Scoring, Grid],
            &["quiet", "format", "shard", "shards", "force", "out", "help"],
        ),
        (
            "validate",
            &[Load, Scoring],
            &["quiet", "trials", "measure", "tolerance", "out", "help"],
        ),
        (
            "gripper-sweep",
            &[Load, Scoring],
            &[
                "quiet",
                "vary",
                "measure",
                "threshold",
                "directions",
                "rolls",
                "out",
                "help",
            ],
        ),
    ];
    for (command, groups, own) in cases {
        let expected = table(groups);
        let given = flags(command);
        for f in &expected {
            assert!(given.contains(f), "{command} lacks --{f}");
        }
        for f in &given {
            assert!(
                expected.contains(f) || own.contains(&f.as_str()),
                "{command} --{f} is neither in the table nor the command's own"
            );
        }
    }
    // Each option's help line is the table's.
    let text = help("map").split_whitespace().collect::<Vec<_>>().join(" ");
    for o in OPTIONS {
        let line = o.help.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(text.contains(&line), "map --help lacks {}'s help", o.name);
    }
}
