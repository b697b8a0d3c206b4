//! A run's balance residuals summarised for a reader: the largest and the RMS momentum
//! residual relative to |ρg| and mass residual relative to ρ (per unit time), separately in
//! the bulk and within one kernel radius of a wall, where the boundary terms matter (the
//! residuals are defined in docs/method.md §9).

use crate::field::{Field, FieldTable, FieldTableExt};
use crate::{Averager, TimeKernel};

/// One line per (residual, region) that has probes, plus a note when the d/dt terms are
/// absent; a single explanatory line when the table lacks `rho` or the residuals.
pub fn balance_summary(table: &FieldTable, averager: &Averager) -> Vec<String> {
    let col = |name: &str| table.column(name);
    let mom = table
        .typed_fields()
        .into_iter()
        .find(|(f, _)| *f == Field::ResMom)
        .map(|(_, start)| start);
    let (Some(rho), Some(mass), Some(mx)) = (col("rho"), col("res_mass"), mom) else {
        return vec!["balance residuals need the field rho in output.fields".into()];
    };
    let g = averager.options().gravity.length();
    let c = averager.space_kernel().support_radius();
    let probes = averager.probes();
    let n = probes.len().max(1);
    // [momentum, mass] × [bulk, near wall] × (sum of squares, max, count).
    let mut stats = [[(0.0f64, 0.0f64, 0usize); 2]; 2];
    for (r, row) in table.rows.iter().enumerate() {
        let p = probes.samples(r % n)[0].point;
        let near = usize::from(averager.options().boundary.wall_distance(p) < c);
        if row[rho].is_nan() || row[rho] <= 0.0 {
            continue;
        }
        let mom = (row[mx].powi(2) + row[mx + 1].powi(2) + row[mx + 2].powi(2)).sqrt() / (row[rho] * g);
        let ms = row[mass].abs() / row[rho];
        for (k, v) in [mom, ms].into_iter().enumerate() {
            let s = &mut stats[k][near];
            s.0 += v * v;
            s.1 = s.1.max(v);
            s.2 += 1;
        }
    }
    let mut out = Vec::new();
    for (k, what) in ["momentum residual / |rho g|", "mass residual / rho"]
        .iter()
        .enumerate()
    {
        for (w, region) in ["bulk", "within one kernel radius of a wall"].iter().enumerate() {
            let (ss, max, count) = stats[k][w];
            if count > 0 {
                out.push(format!(
                    "{what}, {region} ({count} probe-times): max {max:.3e}, rms {:.3e}",
                    (ss / count as f64).sqrt()
                ));
            }
        }
    }
    if matches!(averager.time_kernel(), TimeKernel::None) {
        out.push("time kernel 'none': the d/dt terms are omitted (static balance)".into());
    }
    out
}
