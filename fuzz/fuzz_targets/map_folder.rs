#![no_main]
//! The map-folder reader (`map.csv` as `render`, `compare`, `best` read it) on arbitrary
//! bytes, with and without a `map.json`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::path::Path::new("map.csv");
    let Ok(table) = graspmap::map::table::Table::read_csv_from(path, data) else {
        return;
    };
    let _ = graspmap::map::folder::MapTable::from_table(path, &table, serde_json::Value::Null);
    let json = serde_json::json!({"com": [0.0, 0.0, 0.0], "gripper": {"finger_length": 0.06}});
    if let Ok(map) = graspmap::map::folder::MapTable::from_table(path, &table, json) {
        let _ = map.com();
        for name in ["q_fs", "p_ok", "px"] {
            let _ = map.column(name);
        }
    }
});
