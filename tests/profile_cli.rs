//! `shapematch profile` as a program: the per-stage table on a small
//! generated pair.

use std::process::Command;

#[test]
fn profile_prints_one_row_per_size_with_finite_stages() {
    let output = Command::new(env!("CARGO_BIN_EXE_shapematch"))
        .args(["profile", "--sizes", "1500,2500", "--repeats", "1"])
        .output()
        .expect("shapematch runs");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let table = String::from_utf8(output.stdout).expect("utf-8 table");
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 4, "{table}");
    assert!(lines[0].starts_with("| vertices | load | spectrum"));
    // 1500 and 2500 round to geodesic spheres of frequency 12 and 16.
    for (line, vertices) in lines[2..].iter().zip([1442, 2562]) {
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        assert_eq!(cells.len(), 16, "{line}");
        assert_eq!(cells[0], vertices.to_string());
        let values: Vec<f64> = cells[1..]
            .iter()
            .map(|c| c.split_whitespace().next().unwrap().parse().unwrap())
            .collect();
        assert!(values.iter().all(|v| v.is_finite() && *v >= 0.0), "{line}");
        // total covers load, preparation, matching and the dense map
        let (sparse, dense, total) = (values[10], values[11], values[12]);
        assert!(total >= 0.99 * (sparse + dense), "{line}");
        // two poses of an articulated figure: the dense map is accurate
        assert!(values[14] < 0.05, "dense error in {line}");
    }
}
