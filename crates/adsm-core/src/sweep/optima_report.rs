//! `optima.csv`: what the search saw at each point, the distinct optima of every row
//! ([`SweepRow::optima`]) with their count and the spread of their J, so a reader
//! sees how multimodal each point is. Identical across runs and thread counts, as
//! the rows are.

use super::rows::{SweepResult, SweepRow};
use crate::multistart::same_optimum;

/// Header of `optima.csv`.
pub const OPTIMA_HEADER: &str = "param,value,distinct,j_min,j_max,j_spread,rank,j,j_w,j_f,\
t_ds,t_stance,peak_vgrf,n_peaks,start,found,kept";

/// The distinct optima of `row` (lowest J first), their J range (NaN without any).
pub fn optima_spread(row: &SweepRow) -> (usize, f64, f64) {
    let js = row.optima.iter().map(|o| o.summary.j);
    let lo = js.clone().fold(f64::NAN, f64::min);
    let hi = js.fold(f64::NAN, f64::max);
    (row.optima.len(), lo, hi)
}

/// Whether optimum J `j` of `row` is the row's kept solution.
pub fn is_kept(row: &SweepRow, j: f64) -> bool {
    row.is_success() && same_optimum(j, row.summary.j)
}

/// `optima.csv`: one line per distinct optimum of every row of every sweep (rank 0
/// the lowest J), with the row's count of distinct optima, their J range and spread
/// (j_max − j_min), and whether it is the kept solution; a row without any optimum
/// (a failed point) is one line with distinct 0 and the rest empty.
pub fn optima_csv(results: &[SweepResult]) -> String {
    let mut s = String::from(OPTIMA_HEADER);
    s.push('\n');
    for res in results {
        for r in &res.rows {
            let (n, lo, hi) = optima_spread(r);
            let head = format!("{},{},{n}", r.param, r.value);
            if n == 0 {
                s.push_str(&format!("{head},,,,,,,,,,,,,,\n"));
                continue;
            }
            for (rank, o) in r.optima.iter().enumerate() {
                let m = &o.summary;
                s.push_str(&format!(
                    "{head},{lo},{hi},{},{rank},{},{},{},{},{},{},{},{},{},{}\n",
                    hi - lo,
                    m.j,
                    m.j_w,
                    m.j_f,
                    m.t_ds,
                    m.t_stance,
                    m.peak_vgrf,
                    m.n_peaks,
                    o.start.replace(',', ";"),
                    o.found,
                    is_kept(r, m.j)
                ));
            }
        }
    }
    s
}
