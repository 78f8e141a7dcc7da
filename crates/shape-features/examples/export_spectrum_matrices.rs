//! Writes the stiffness matrices and lumped masses of the spectrum benchmark
//! meshes (`benches/spectrum.rs`) as Matrix Market files, so that
//! `bench/eigsh_scipy.py` times scipy's `eigsh` on exactly the same matrices.
//!
//! `cargo run -p shape-features --example export_spectrum_matrices -- <dir>`
//! writes `<dir>/<mesh>_L.mtx` (symmetric, lower triangle, coordinate real)
//! and `<dir>/<mesh>_M.mtx` (dense column of masses), for the meshes
//! `torus_125x100` and `icosphere_5`, and `<dir>/<mesh>_eigenvalues.txt`
//! with the 100 smallest eigenvalues from [`generalized_spectrum`] for the
//! comparison. Without an argument it writes to `target/spectrum-matrices`.
//! It reads the files back and checks them.

use shape_features::{
    SpectrumParams, cotan_laplacian, generalized_spectrum, icosphere, lumped_mass, torus,
};
use std::fmt::Write as _;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("target/spectrum-matrices"), PathBuf::from);
    std::fs::create_dir_all(&dir)?;
    for (name, mesh) in [
        ("torus_125x100", torus(2.0, 0.5, 125, 100)),
        ("icosphere_5", icosphere(5)),
    ] {
        let l = cotan_laplacian(&mesh);
        let mass = lumped_mass(&mesh);
        let n = mass.len();
        let mut entries = Vec::new();
        for j in 0..n {
            for (&i, &v) in l.row_idx_of_col_raw(j).iter().zip(l.val_of_col(j)) {
                if i >= j {
                    entries.push((i, j, v));
                }
            }
        }
        let mut text = String::from("%%MatrixMarket matrix coordinate real symmetric\n");
        writeln!(text, "{n} {n} {}", entries.len())?;
        for (i, j, v) in &entries {
            writeln!(text, "{} {} {v:e}", i + 1, j + 1)?;
        }
        let l_path = dir.join(format!("{name}_L.mtx"));
        std::fs::write(&l_path, text)?;
        let mut text = String::from("%%MatrixMarket matrix array real general\n");
        writeln!(text, "{n} 1")?;
        for m in &mass {
            writeln!(text, "{m:e}")?;
        }
        let m_path = dir.join(format!("{name}_M.mtx"));
        std::fs::write(&m_path, text)?;

        // read back: same number of entries, values round-trip exactly
        let back = std::fs::read_to_string(&l_path)?;
        let last = back.lines().last().ok_or("empty file")?;
        let value: f64 = last.split_whitespace().nth(2).ok_or("bad line")?.parse()?;
        assert_eq!(value, entries[entries.len() - 1].2);
        assert_eq!(back.lines().count(), entries.len() + 2);
        let masses = std::fs::read_to_string(&m_path)?;
        let total: f64 = masses
            .lines()
            .skip(2)
            .map(|s| s.parse::<f64>().unwrap())
            .sum();
        assert!((total - mesh.area()).abs() < 1e-9 * mesh.area());
        let spectrum = generalized_spectrum(l.as_ref(), &mass, &SpectrumParams::default())?;
        assert!(spectrum.info.converged);
        let mut text = String::new();
        for value in &spectrum.eigenvalues {
            writeln!(text, "{value:e}")?;
        }
        std::fs::write(dir.join(format!("{name}_eigenvalues.txt")), text)?;
        println!(
            "{}: {n} vertices, {} stored entries",
            l_path.display(),
            entries.len()
        );
    }
    Ok(())
}
