//! The interactive page (`graspmap view`): what it carries, read back as the page reads it
//! (base64, zlib, byte planes) and checked against the map folder's own text; and the
//! page's f32 text against Rust's, through node.

mod common;

use std::collections::BTreeMap;
use std::io::Read as _;
use std::path::Path;

use base64::Engine as _;
use serde_json::Value;

/// A page read back: its manifest, its data bytes and its text.
struct Page {
    meta: Value,
    bytes: Vec<u8>,
    html: String,
}

/// The text of the `<script>` element whose id is `id`.
fn element<'a>(html: &'a str, id: &str) -> &'a str {
    let open = html.find(&format!("id=\"{id}\">")).expect("element") + id.len() + 6;
    &html[open..open + html[open..].find("</script>").unwrap()]
}

fn read_page(path: &Path) -> Page {
    let html = std::fs::read_to_string(path).unwrap();
    let meta: Value = serde_json::from_str(element(&html, "meta")).unwrap();
    let packed = base64::engine::general_purpose::STANDARD
        .decode(element(&html, "data").trim())
        .unwrap();
    let mut bytes = Vec::new();
    flate2::read::ZlibDecoder::new(&packed[..])
        .read_to_end(&mut bytes)
        .unwrap();
    Page { meta, bytes, html }
}

impl Page {
    /// Array `name`'s elements, each its `size` bytes put back from the byte planes.
    fn elements(&self, name: &str, size: usize) -> Vec<Vec<u8>> {
        let a = &self.meta["arrays"][name];
        let (offset, n) = (
            a["offset"].as_u64().unwrap() as usize,
            a["count"].as_u64().unwrap() as usize,
        );
        (0..n)
            .map(|i| (0..size).map(|b| self.bytes[offset + b * n + i]).collect())
            .collect()
    }

    fn f32s(&self, name: &str) -> Vec<f32> {
        assert_eq!(self.meta["arrays"][name]["type"], "f32");
        self.elements(name, 4)
            .iter()
            .map(|e| f32::from_le_bytes(e[..].try_into().unwrap()))
            .collect()
    }

    fn u32s(&self, name: &str) -> Vec<usize> {
        assert_eq!(self.meta["arrays"][name]["type"], "u32");
        self.elements(name, 4)
            .iter()
            .map(|e| u32::from_le_bytes(e[..].try_into().unwrap()) as usize)
            .collect()
    }

    fn u8s(&self, name: &str) -> Vec<u8> {
        self.elements(name, 1).into_iter().map(|e| e[0]).collect()
    }
}

/// `map.csv` as text: the header and each row's fields.
fn csv_text(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(dir.join("map.csv")).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

/// An apple seen by one camera (so that poses are occluded), mapped on a small grid, and
/// its page with `--measure fca`.
fn view_map(dir: &Path, cloud_name: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let cloud = dir.join(cloud_name);
    std::fs::create_dir_all(cloud.parent().unwrap()).unwrap();
    let m = dir.join("m");
    let page = dir.join("map.html");
    let (c, ms, p) = (
        cloud.to_str().unwrap(),
        m.to_str().unwrap(),
        page.to_str().unwrap(),
    );
    common::graspmap(&["-q", "gen", "apple", "--points", "3000", "--out", c]);
    common::graspmap(&[
        "-q",
        "map",
        c,
        "--camera",
        "0,-0.4,0.2",
        "--directions",
        "300",
        "--rolls",
        "6",
        "--no-render",
        "--out",
        ms,
    ]);
    common::graspmap(&["-q", "view", ms, "--measure", "fca", "--out", p]);
    (m, page)
}

#[test]
fn the_page_carries_each_directions_best_row_the_statuses_and_the_rows_as_map_csv_has_them() {
    let dir = common::tempdir();
    let (m, path) = view_map(dir.path(), "apple.ply");
    let page = read_page(&path);
    let (header, rows) = csv_text(&m);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(m.join("map.json")).unwrap()).unwrap();

    // Every pose's status, counted as map.json counts them.
    let statuses: Vec<String> = page.meta["statuses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    let codes = page.u8s("pose_status");
    assert_eq!(codes.len(), rows.len());
    for (code, row) in codes.iter().zip(&rows) {
        assert_eq!(statuses[*code as usize], row[col("status")]);
    }
    let mut counts: BTreeMap<&str, u64> = BTreeMap::new();
    for c in &codes {
        *counts.entry(&statuses[*c as usize]).or_default() += 1;
    }
    for (status, n) in json["summary"]["counts"].as_object().unwrap() {
        assert_eq!(
            counts.get(status.as_str()).copied().unwrap_or(0),
            n.as_u64().unwrap()
        );
    }
    assert!(counts["occluded"] > 0 && counts["ok"] > 0);

    // The rows the page carries, column for column as map.csv writes them.
    let row_poses = page.u32s("rows");
    for (k, c) in page.meta["columns"].as_array().unwrap().iter().enumerate() {
        let name = c["name"].as_str().unwrap();
        assert_eq!(name, header[k]);
        let key = format!("col:{name}");
        let texts: Vec<String> = match c["type"].as_str().unwrap() {
            "f32" => page.f32s(&key).iter().map(|v| v.to_string()).collect(),
            "int" => page
                .elements(&key, 8)
                .iter()
                .map(|e| (f64::from_le_bytes(e[..].try_into().unwrap()) as i64).to_string())
                .collect(),
            _ => page
                .u32s(&key)
                .iter()
                .map(|&t| c["texts"][t].as_str().unwrap().to_string())
                .collect(),
        };
        for (t, &pose) in texts.iter().zip(&row_poses) {
            assert_eq!(t, &rows[pose][k], "pose {pose} column {name}");
        }
    }

    // Per measure and direction: the best ok roll of map.csv (the first of equals), its
    // value, and the measure's ten best ok poses.
    let mut by_dir: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (i, r) in rows.iter().enumerate() {
        by_dir
            .entry(r[col("dir")].parse().unwrap())
            .or_default()
            .push(i);
    }
    let group_dir = page.f32s("group_dir");
    let com: Vec<f32> = (0..3)
        .map(|k| json["com"][k].as_f64().unwrap() as f32)
        .collect();
    let measures = page.meta["measures"].as_array().unwrap();
    for m in ["q_fs", "fca", "theta_max"] {
        assert!(measures.iter().any(|x| x == m), "{m}");
    }
    for m in measures {
        let m = m.as_str().unwrap();
        // theta_max is the registry's max of theta1 and theta2, which map.csv writes.
        let figure = |i: usize, c: &str| rows[i][col(c)].parse::<f32>().unwrap();
        let value = |i: usize| match m {
            "theta_max" => figure(i, "theta1").max(figure(i, "theta2")),
            _ => figure(i, m),
        };
        let ok = |i: usize| rows[i][col("status")] == "ok";
        let best = page.u32s(&format!("best:{m}"));
        let values = page.f32s(&format!("value:{m}"));
        assert_eq!(best.len(), by_dir.len());
        for (g, poses) in by_dir.values().enumerate() {
            let p = &rows[poses[0]];
            let d: Vec<f32> = (0..3)
                .map(|k| p[col(["px", "py", "pz"][k])].parse::<f32>().unwrap() - com[k])
                .collect();
            let norm = d.iter().map(|x| x * x).sum::<f32>().sqrt();
            for k in 0..3 {
                assert!((group_dir[g * 3 + k] - d[k] / norm).abs() < 1e-5);
            }
            let mut want: Option<usize> = None;
            for &i in poses.iter().filter(|&&i| ok(i)) {
                if want.is_none_or(|w| value(i) > value(w)) {
                    want = Some(i);
                }
            }
            assert_eq!(
                row_poses[best[g]],
                want.unwrap_or(poses[0]),
                "{m} direction {g}"
            );
            match want {
                Some(w) => assert_eq!(values[g], value(w)),
                None => assert!(values[g].is_nan()),
            }
        }
        let mut order: Vec<usize> = (0..rows.len()).filter(|&i| ok(i)).collect();
        order.sort_by(|&a, &b| value(b).total_cmp(&value(a)).then(a.cmp(&b)));
        let top: Vec<usize> = page
            .u32s(&format!("top:{m}"))
            .iter()
            .map(|&r| row_poses[r])
            .collect();
        assert_eq!(top, order[..10.min(order.len())]);
        let top_value: Vec<f32> = top.iter().map(|&i| value(i)).collect();
        assert_eq!(page.f32s(&format!("top_value:{m}")), top_value);
        // The field's colours: grey (not valid) exactly where no direction near is ok.
        let valid = page.u8s(&format!("valid:{m}"));
        let field = page.u8s(&format!("field:{m}"));
        let vertices = 129 * 256;
        assert_eq!((valid.len(), field.len()), (vertices, vertices));
        assert!(valid.contains(&0) && valid.contains(&1));
    }
    // Each script element closes once: nothing the page carries closes one early.
    assert_eq!(page.html.matches("</script").count(), 6);
    assert_eq!(page.meta["measure"], "fca");
    assert_eq!(
        page.meta["title"],
        format!("apple, {} occluded", counts["occluded"])
    );
}

#[test]
fn names_that_look_like_markup_travel_as_json_text() {
    let dir = common::tempdir();
    let name = "x\"y'</script><script>window.pwned=1</script>&.ply";
    let (_, path) = view_map(dir.path(), name);
    let page = read_page(&path);
    let cloud = dir.path().join(name);
    assert_eq!(page.meta["cloud"], cloud.to_str().unwrap());
    assert!(!page.html.contains("<script>window.pwned"));
    assert_eq!(page.html.matches("</script").count(), 6);
}

/// Whether node runs here; without it the twin test is skipped loudly, and fails when
/// `GRASPMAP_REQUIRE_NODE=1` (as `.ci/run` sets).
fn node() -> bool {
    let here = std::process::Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !here {
        assert!(
            std::env::var("GRASPMAP_REQUIRE_NODE").as_deref() != Ok("1"),
            "node is missing and GRASPMAP_REQUIRE_NODE=1"
        );
        eprintln!("SKIP: node not found; the page's f32 text is not checked against Rust's");
    }
    here
}

#[test]
fn the_pages_f32_text_is_rusts_display_for_every_kind_of_value() {
    if !node() {
        return;
    }
    let mut values: Vec<u32> = [
        0.0f32,
        -0.0,
        1.0,
        0.5,
        0.1,
        1e-7,
        1e30,
        f32::MIN_POSITIVE,
        f32::MAX,
        f32::EPSILON,
        16_777_217.0,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
    ]
    .iter()
    .map(|v| v.to_bits())
    .collect();
    // Bit patterns across every exponent, the subnormals included (xorshift).
    let mut x: u32 = 0x9e37_79b9;
    for _ in 0..300_000 {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        values.push(x);
    }
    // Short decimals (where a tie between two shortest forms can arise), powers of two and
    // their neighbours, integers past 2^24.
    for k in 0..20_000u32 {
        values.push((k as f32 / 1000.0).to_bits());
        values.push((k as f32 * 0.000_37).to_bits());
        values.push(16_777_216 + 3 * k);
    }
    for e in 0..254u32 {
        let p = (e + 1) << 23;
        values.extend([p - 1, p, p + 1]);
    }
    let dir = common::tempdir();
    let input = dir.path().join("bits.txt");
    let text: Vec<String> = values.iter().map(|b| b.to_string()).collect();
    std::fs::write(&input, text.join("\n")).unwrap();
    let module = Path::new(env!("CARGO_MANIFEST_DIR")).join("viewer/f32text.js");
    let script = format!(
        "import {{ f32text }} from {module:?};
         import {{ readFileSync }} from 'node:fs';
         const view = new DataView(new ArrayBuffer(4));
         const out = readFileSync({input:?}, 'utf8').split('\\n').map((b) => {{
           view.setUint32(0, Number(b), true);
           return f32text(view.getFloat32(0, true));
         }});
         process.stdout.write(out.join('\\n'));",
        module = format!("file://{}", module.display()),
        input = input.display().to_string(),
    );
    let done = std::process::Command::new("node")
        .args(["--input-type=module", "-e", &script])
        .output()
        .unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let js = String::from_utf8(done.stdout).unwrap();
    let js: Vec<&str> = js.split('\n').collect();
    assert_eq!(js.len(), values.len());
    let wrong: Vec<String> = values
        .iter()
        .zip(&js)
        .filter_map(|(&b, &t)| {
            let rust = f32::from_bits(b).to_string();
            (rust != t).then(|| format!("{b:#010x}: Rust {rust}, page {t}"))
        })
        .collect();
    assert!(
        wrong.is_empty(),
        "{} differ: {:?}",
        wrong.len(),
        &wrong[..wrong.len().min(10)]
    );
}
