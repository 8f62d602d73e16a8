//! `locodyn irregularity --class 5 --length 5km --seed 1 --out FILE.csv`.

use std::path::PathBuf;

use clap::Args;
use locodyn::irregularity::{generate, Kind, FRA_CLASSES};
use locodyn::units::Expect;

use crate::adhesion::positive;

#[derive(Args)]
pub struct IrregularityArgs {
    /// FRA track class, 1 to 6 (seed 002 uses 5).
    #[arg(long)]
    class: usize,
    /// Length of the record, e.g. "5 km".
    #[arg(long, allow_hyphen_values = true)]
    length: String,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Spacing of the samples.
    #[arg(long, default_value = "0.25 m", allow_hyphen_values = true)]
    spacing: String,
    #[arg(long, default_value = "1.524 m", allow_hyphen_values = true)]
    min_wavelength: String,
    #[arg(long, default_value = "304.8 m", allow_hyphen_values = true)]
    max_wavelength: String,
    /// The CSV to write (columns x_m, vertical_m, alignment_m, cross_level_m).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: &IrregularityArgs) -> Result<(), String> {
    if !(1..=6).contains(&a.class) {
        return Err(format!("--class {}: FRA classes are 1 to 6", a.class));
    }
    let class = FRA_CLASSES[a.class - 1];
    let length = positive("length", &a.length, Expect::LENGTH, false)?;
    let spacing = positive("spacing", &a.spacing, Expect::LENGTH, false)?;
    let lmin = positive("min-wavelength", &a.min_wavelength, Expect::LENGTH, false)?;
    let lmax = positive("max-wavelength", &a.max_wavelength, Expect::LENGTH, false)?;
    let r = generate(class, length, spacing, lmin, lmax, a.seed).map_err(|e| e.to_string())?;
    let mut w = csv::Writer::from_path(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?;
    let io = |e: csv::Error| e.to_string();
    w.write_record(["x_m", "vertical_m", "alignment_m", "cross_level_m"])
        .map_err(io)?;
    for i in 0..r.x_m.len() {
        w.write_record([
            r.x_m[i].to_string(),
            r.vertical_m[i].to_string(),
            r.alignment_m[i].to_string(),
            r.cross_level_m[i].to_string(),
        ])
        .map_err(io)?;
    }
    w.flush().map_err(|e| e.to_string())?;
    let (b1, b2) = r.band_rad_per_m;
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    println!(
        "FRA class {}, {} samples over {length} m, band {:.4}-{:.4} rad/m:",
        a.class,
        r.x_m.len(),
        b1,
        b2
    );
    for (name, kind, rec) in [
        ("vertical", Kind::Vertical, &r.vertical_m),
        ("alignment", Kind::Alignment, &r.alignment_m),
        ("cross-level", Kind::CrossLevel, &r.cross_level_m),
    ] {
        println!(
            "  {name:<12} rms {:.3} mm (PSD integral over the band {:.3} mm)",
            rms(rec) * 1e3,
            class.variance(kind, b1, b2).sqrt() * 1e3
        );
    }
    println!("  written to {}", a.out.display());
    Ok(())
}
