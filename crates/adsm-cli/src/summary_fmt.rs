//! How the command line prints a solution's summary (J, J_w, J_f, T_DS, T_stance, the
//! peak vGRF and the peaks; [`adsm_core::Summary`]): as columns of the sweep and
//! best-fit tables, as the labelled lines of `adsm solve`, and on one line for each
//! optimum of a multi-start solve.

use adsm_core::Summary;

/// The header of the summary's columns in a table ([`table_cells`]).
pub(crate) const TABLE_HEADER: &str =
    "J            J_w (J)      J_f          T_DS (s) T_st (s) peak  pk";

/// The summary's cells in a table row, under [`TABLE_HEADER`].
pub(crate) fn table_cells(s: &Summary) -> String {
    format!(
        "{:<12.6} {:<12.6} {:<12.4} {:<8.4} {:<8.4} {:<5.3} {:>2}",
        s.j, s.j_w, s.j_f, s.t_ds, s.t_stance, s.peak_vgrf, s.n_peaks
    )
}

/// The summary as labelled lines (label, value with its unit), in column order.
pub(crate) fn lines(s: &Summary) -> [(&'static str, String); Summary::LEN] {
    [
        ("J", format!("{:.6}", s.j)),
        ("J_w", format!("{:.6} J", s.j_w)),
        ("J_f", format!("{:.6} N/s^1.5", s.j_f)),
        ("T_DS", format!("{:.4} s", s.t_ds)),
        ("T_stance", format!("{:.4} s", s.t_stance)),
        ("peak vGRF", format!("{:.4} BW", s.peak_vgrf)),
        ("peaks", format!("{}", s.n_peaks)),
    ]
}

/// The summary on one line, without the two costs J_w and J_f (an optimum of a
/// multi-start solve): `J …, T_DS … s, T_stance … s, peak … BW, N peaks`.
pub(crate) fn brief(s: &Summary) -> String {
    format!(
        "J {:.6}, T_DS {:.4} s, T_stance {:.4} s, peak {:.3} BW, {} peaks",
        s.j, s.t_ds, s.t_stance, s.peak_vgrf, s.n_peaks
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_line_up_with_the_header() {
        let s = Summary {
            j: 1.234567891,
            j_w: 1.1,
            j_f: 12345.6789,
            t_ds: 0.1234,
            t_stance: 0.6543,
            peak_vgrf: 1.234,
            n_peaks: 2,
        };
        let cells = table_cells(&s);
        assert_eq!(cells.len(), TABLE_HEADER.len());
        for name in ["J_w", "J_f", "T_DS", "T_st", "peak", "pk"] {
            let at = TABLE_HEADER.find(name).unwrap();
            assert_eq!(&cells[at - 1..at], " ", "{name} starts a cell");
        }
        assert_eq!(lines(&s)[2], ("J_f", "12345.678900 N/s^1.5".to_string()));
        assert!(brief(&s).starts_with("J 1.234568, T_DS 0.1234 s"));
    }
}
