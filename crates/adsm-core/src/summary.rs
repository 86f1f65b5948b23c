//! A solution's summary: the few numbers a row of a sweep, a grid or a list of optima
//! keeps of it (J, J_w, J_f, T_DS, T_stance, the peak vGRF and the number of peaks),
//! with the names and the order of their columns.
//!
//! [`Solution::summary`](crate::solution::Solution::summary) makes one;
//! [`SweepRow`](crate::sweep::SweepRow), [`GridRow`](crate::grid::GridRow) and
//! [`Optimum`](crate::multistart::Optimum) hold it flattened (`#[serde(flatten)]`), so
//! their JSON has the fields at the top level, as before the struct existed.

use serde::{Deserialize, Serialize};

/// The summary of a solution.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Objective J = (1 − alpha)·J_w + alpha·J_f.
    pub j: f64,
    /// Positive/negative actuator work cost J_w (J).
    pub j_w: f64,
    /// Force-rate cost J_f (N/s^1.5).
    pub j_f: f64,
    /// Double-support time T_DS (s).
    pub t_ds: f64,
    /// Stance time T + T_DS (s).
    pub t_stance: f64,
    /// Maximal per-leg vertical GRF over the stance (BW).
    pub peak_vgrf: f64,
    /// Peaks of the 101-point vGRF with prominence ≥ 0.02 BW.
    pub n_peaks: usize,
}

/// The value of one summary column.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// A real number.
    Real(f64),
    /// A count.
    Count(usize),
}

impl Value {
    /// The value as a real number (a count converted).
    pub fn as_f64(self) -> f64 {
        match self {
            Value::Real(v) => v,
            Value::Count(n) => n as f64,
        }
    }

    /// The count (None for a real number).
    pub fn as_count(self) -> Option<usize> {
        match self {
            Value::Real(_) => None,
            Value::Count(n) => Some(n),
        }
    }
}

impl std::fmt::Display for Value {
    /// As `summary.csv` writes it (Rust's shortest round-trip form).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v}"),
            Value::Count(n) => write!(f, "{n}"),
        }
    }
}

impl Summary {
    /// Number of columns.
    pub const LEN: usize = 7;

    /// The columns' names in tables (a grid's Parquet columns, the Python rows'
    /// keys), in order.
    pub const COLUMNS: [&'static str; Summary::LEN] = [
        "J",
        "J_w",
        "J_f",
        "T_DS",
        "T_stance",
        "peak_vgrf",
        "n_peaks",
    ];

    /// The columns' names in `summary.csv` and in JSON (the field names), in order.
    pub const FIELDS: [&'static str; Summary::LEN] = [
        "j",
        "j_w",
        "j_f",
        "t_ds",
        "t_stance",
        "peak_vgrf",
        "n_peaks",
    ];

    /// The columns' values, in the order of [`Summary::COLUMNS`].
    pub fn values(&self) -> [Value; Summary::LEN] {
        [
            Value::Real(self.j),
            Value::Real(self.j_w),
            Value::Real(self.j_f),
            Value::Real(self.t_ds),
            Value::Real(self.t_stance),
            Value::Real(self.peak_vgrf),
            Value::Count(self.n_peaks),
        ]
    }

    /// The value of column `name` (a name of [`Summary::COLUMNS`]; None for another).
    pub fn get(&self, name: &str) -> Option<Value> {
        let i = Summary::COLUMNS.iter().position(|&c| c == name)?;
        Some(self.values()[i])
    }

    /// The header of the columns in `summary.csv`: `j,j_w,…,n_peaks`.
    pub fn csv_header() -> String {
        Summary::FIELDS.join(",")
    }

    /// The values as `summary.csv` writes them, comma separated (no line end).
    pub fn csv(&self) -> String {
        let cells: Vec<String> = self.values().iter().map(Value::to_string).collect();
        cells.join(",")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> Summary {
        Summary {
            j: 1.5,
            j_w: 1.25,
            j_f: 3e5,
            t_ds: 0.1,
            t_stance: 0.65,
            peak_vgrf: 1.2,
            n_peaks: 2,
        }
    }

    /// The JSON field names are the CSV names, in the order of the columns.
    #[test]
    fn fields_are_the_json_names_in_order() {
        let v = serde_json::to_value(example()).unwrap();
        let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let mut fields = Summary::FIELDS.to_vec();
        keys.sort();
        fields.sort();
        assert_eq!(keys, fields);
        let text = serde_json::to_string(&example()).unwrap();
        let at: Vec<usize> = Summary::FIELDS
            .iter()
            .map(|f| text.find(&format!("\"{f}\"")).unwrap())
            .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{text}");
    }

    #[test]
    fn csv_and_columns() {
        let s = example();
        assert_eq!(
            Summary::csv_header(),
            "j,j_w,j_f,t_ds,t_stance,peak_vgrf,n_peaks"
        );
        assert_eq!(s.csv(), "1.5,1.25,300000,0.1,0.65,1.2,2");
        assert_eq!(s.get("T_stance"), Some(Value::Real(0.65)));
        assert_eq!(s.get("n_peaks"), Some(Value::Count(2)));
        assert_eq!(s.get("r"), None);
    }
}

/// One distinct local optimum of a problem (see [`crate::multistart`] for what counts
/// as distinct). Its JSON has the summary's fields at the top level.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Optimum {
    /// J, J_w, J_f, T_DS, T_stance, peak vGRF and peaks of its lowest-J solve.
    #[serde(flatten)]
    pub summary: Summary,
    /// The start of its lowest-J solve (the first of equals; e.g. `default`,
    /// `shaped(…)`, `neighbour`).
    pub start: String,
    /// How many of the tried starts reached it.
    pub found: usize,
}
