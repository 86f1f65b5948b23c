//! [`OptimaFigure`]: J of every distinct optimum a multi-start sweep found at each
//! point (`adsm plot --sweep DIR --kind optima`), the kept branch highlighted.

use super::{
    clean, finite_points, line, mesh, num, panel, param_value, select_rows, side_legend, span,
    DrawResult, Figure, Key, SweepAxis, DESC, FONT, PALETTE,
};
use adsm_core::sweep::{SweepParam, SweepResult};
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

/// J of every distinct optimum of every point of a sweep, the kept one highlighted.
#[derive(Clone, Debug)]
pub struct OptimaFigure {
    /// Title.
    pub title: String,
    /// The swept parameter.
    pub param: SweepParam,
    /// Parameter values, ascending.
    pub values: Vec<f64>,
    /// Per point the J of its distinct optima (lowest first; empty for a point
    /// without any).
    pub optima: Vec<Vec<f64>>,
    /// Per point the kept J (NaN where the point failed).
    pub kept: Vec<f64>,
    /// Whether J is drawn as log10 J (its range spans more than a decade).
    pub log_j: bool,
}

impl OptimaFigure {
    /// From the rows of the sweeps over `param` (see [`select_rows`]).
    pub fn new(results: &[SweepResult], param: Option<SweepParam>) -> Result<OptimaFigure> {
        let (p, mut rows) = select_rows(results, param)?;
        rows.sort_by(|a, b| a.value.total_cmp(&b.value));
        let optima: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| r.optima.iter().map(|o| o.summary.j).collect())
            .collect();
        let kept: Vec<f64> = rows
            .iter()
            .map(|r| {
                if r.is_success() {
                    r.summary.j
                } else {
                    f64::NAN
                }
            })
            .collect();
        let all = optima.iter().flatten().chain(&kept).copied();
        let pos = all.filter(|j| j.is_finite() && *j > 0.0);
        let (lo, hi) = pos.fold((f64::INFINITY, 0.0f64), |(l, h), j| (l.min(j), h.max(j)));
        let distinct: usize = optima.iter().map(Vec::len).sum();
        let b = &rows[0].solution.params;
        let held: Vec<String> = SweepParam::ALL
            .iter()
            .filter(|&&q| q != p)
            .map(|&q| param_value(q, q.get(b)))
            .collect();
        Ok(OptimaFigure {
            title: format!(
                "{} sweep, the distinct optima found ({distinct} over {} points): v = {} m/s, {}",
                p.sweep_name(),
                rows.len(),
                num(b.speed),
                held.join(", ")
            ),
            param: p,
            values: rows.iter().map(|r| r.value).collect(),
            optima,
            kept,
            log_j: lo.is_finite() && hi > 10.0 * lo,
        })
    }

    /// Where J `j` is drawn on the y axis.
    fn y(&self, j: f64) -> f64 {
        if self.log_j {
            j.log10()
        } else {
            j
        }
    }
}

impl Figure for OptimaFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 700)
    }

    fn series(&self) -> usize {
        1
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (title_area, body) = root.split_vertically(44);
        title_area.titled(&clean(&self.title), (FONT, DESC))?;
        let (plot, side) = body.split_horizontally(900);
        // the x axis as in the summary figure (alpha on a log axis, 0 at a tick of its own)
        let axis = SweepAxis {
            param: self.param,
            values: &self.values,
        };
        let (xs, zero) = axis.x_positions();
        let x = axis.x_range(&xs);
        let dots: Vec<(f64, f64)> = xs
            .iter()
            .zip(&self.optima)
            .flat_map(|(&x, js)| js.iter().map(move |&j| (x, j)))
            .map(|(x, j)| (x, self.y(j)))
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let kept: Vec<f64> = self.kept.iter().map(|&j| self.y(j)).collect();
        let y = span(dots.iter().map(|d| d.1).chain(kept.iter().copied()), 0.06);
        let mut chart = panel(&plot, "", x, y)?;
        let fmt = axis.tick_format(zero);
        let x_desc = axis.x_desc(zero);
        let y_desc = if self.log_j { "log10 J (J)" } else { "J (J)" };
        mesh(&mut chart, &x_desc, y_desc, Some(&*fmt))?;
        let grey = PALETTE[0].mix(0.55);
        chart.draw_series(
            dots.iter()
                .map(|&(x, y)| Circle::new((x, y), 4, ShapeStyle::from(grey).stroke_width(2))),
        )?;
        let hot = PALETTE[1];
        line(&mut chart, finite_points(&xs, &kept), hot, 2)?;
        chart.draw_series(
            finite_points(&xs, &kept)
                .into_iter()
                .map(|(x, y)| Circle::new((x, y), 5, hot.filled())),
        )?;
        let keys = [
            Key {
                label: "a distinct optimum the search found (open circle)".into(),
                color: grey,
                width: Some(3),
            },
            Key::line("the kept optimum (the row's J)", hot, 3),
        ];
        side_legend(&side, &keys, 60, 26)
    }
}
