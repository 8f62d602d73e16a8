//! Numeric columns of a CSV file by name, with errors that give the file, line and column.

use std::path::Path;

/// The columns `names` of the CSV file at `path`, as numbers.
pub fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>, String> {
    let file = path.display().to_string();
    let mut rdr = csv::Reader::from_path(path).map_err(|e| format!("{file}: {e}"))?;
    let header = rdr.headers().map_err(|e| format!("{file}: {e}"))?.clone();
    let index: Vec<usize> = names
        .iter()
        .map(|name| {
            header
                .iter()
                .position(|h| h.trim() == *name)
                .ok_or_else(|| {
                    let cols: Vec<&str> = header.iter().collect();
                    let help = locodyn::text::nearest(name, cols.iter().copied(), 3)
                        .map(|s| format!(" (did you mean `{s}`?)"))
                        .unwrap_or_default();
                    format!("{file}: no column `{name}`{help}")
                })
        })
        .collect::<Result<_, _>>()?;
    let mut out = vec![Vec::new(); names.len()];
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| format!("{file}:{}: {e}", row + 2))?;
        for ((col, &i), name) in out.iter_mut().zip(&index).zip(names) {
            // A gap written as NaN would turn every deviation and spectrum into NaN.
            let cell = rec.get(i).unwrap_or("").trim();
            let v = cell
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "{file}:{}:{}: `{cell}` is not a finite number ({name})",
                        row + 2,
                        i + 1,
                    )
                })?;
            col.push(v);
        }
    }
    Ok(out)
}
