//! Learning curves as SVG: evaluation success against exploration frames, one thin line per
//! seed, their mean, and a 95% confidence band (Student's t over seeds); and the comparison of
//! several experiments, their means and bands in one chart.

use std::fmt::Write as _;

/// One seed's curve: (exploration frames, evaluation success) per round.
pub type Curve = Vec<(f64, f64)>;

/// Student's t quantile t(0.975, df) for df = 1..=30 (larger df use 1.96).
fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    T.get(df.wrapping_sub(1)).copied().unwrap_or(1.96)
}

/// Mean and 95% half-width per round index, over the seeds that reached it.
pub fn mean_and_ci(curves: &[Curve]) -> Vec<(f64, f64, f64)> {
    let rounds = curves.iter().map(Vec::len).max().unwrap_or(0);
    (0..rounds)
        .map(|r| {
            let pts: Vec<(f64, f64)> = curves.iter().filter_map(|c| c.get(r).copied()).collect();
            let n = pts.len() as f64;
            let x = pts.iter().map(|p| p.0).sum::<f64>() / n;
            let mean = pts.iter().map(|p| p.1).sum::<f64>() / n;
            let half = if pts.len() > 1 {
                let var = pts.iter().map(|p| (p.1 - mean).powi(2)).sum::<f64>() / (n - 1.0);
                t975(pts.len() - 1) * (var / n).sqrt()
            } else {
                0.0
            };
            (x, mean, half)
        })
        .collect()
}

/// The plot area of a success-against-frames chart: its size, margins and x range.
struct Frame {
    w: f64,
    h: f64,
    left: f64,
    right: f64,
    top: f64,
    bottom: f64,
    x_max: f64,
}

impl Frame {
    /// A 720 × 440 chart whose x axis ends at the largest frame count of `curves`.
    fn new<'a>(curves: impl IntoIterator<Item = &'a Curve>) -> Self {
        let x_max = curves
            .into_iter()
            .flat_map(|c| c.iter().map(|p| p.0))
            .fold(1.0f64, f64::max);
        Self {
            w: 720.0,
            h: 440.0,
            left: 70.0,
            right: 20.0,
            top: 40.0,
            bottom: 55.0,
            x_max,
        }
    }

    fn sx(&self, x: f64) -> f64 {
        self.left + (self.w - self.left - self.right) * x / self.x_max
    }

    fn sy(&self, y: f64) -> f64 {
        self.top + (self.h - self.top - self.bottom) * (1.0 - y.clamp(0.0, 1.0))
    }

    /// The points of a polyline through `pts`.
    fn points(&self, pts: impl Iterator<Item = (f64, f64)>) -> String {
        pts.map(|(x, y)| format!("{:.1},{:.1} ", self.sx(x), self.sy(y)))
            .collect()
    }

    /// The opening of the SVG: background, title, grid, ticks and axis labels.
    fn open(&self, title: &str) -> String {
        let Self {
            w,
            h,
            left,
            right,
            bottom,
            x_max,
            ..
        } = *self;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
            w / 2.0,
            escape(title)
        );
        for i in 0..=5 {
            let y = f64::from(i) / 5.0;
            let _ = writeln!(
                s,
                r##"<line x1="{left}" x2="{}" y1="{:.1}" y2="{:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{y:.1}</text>"##,
                w - right,
                self.sy(y),
                self.sy(y),
                left - 6.0,
                self.sy(y) + 4.0
            );
        }
        for i in 0..=5 {
            let x = x_max * f64::from(i) / 5.0;
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{}" text-anchor="middle">{:.0}</text>"#,
                self.sx(x),
                h - bottom + 18.0,
                x
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">exploration frames</text><text x="18" y="{}" text-anchor="middle" transform="rotate(-90 18 {})">eval success</text>"#,
            (left + w - right) / 2.0,
            h - 12.0,
            h / 2.0,
            h / 2.0
        );
        s
    }

    /// The 95% band (at `opacity`) and the mean line of `curves`, in `colour`.
    fn mean_and_band(&self, curves: &[Curve], colour: &str, opacity: f64) -> String {
        let stats = mean_and_ci(curves);
        let mut s = String::new();
        if !stats.is_empty() {
            let upper = stats.iter().map(|&(x, m, hw)| (x, m + hw));
            let lower = stats.iter().rev().map(|&(x, m, hw)| (x, m - hw));
            let band = self.points(upper.chain(lower));
            let _ = writeln!(
                s,
                r#"<polygon points="{band}" fill="{colour}" fill-opacity="{opacity}" stroke="none"/>"#
            );
        }
        let mean = self.points(stats.iter().map(|&(x, m, _)| (x, m)));
        let _ = writeln!(
            s,
            r#"<polyline points="{mean}" fill="none" stroke="{colour}" stroke-width="2.5"/>"#
        );
        s
    }
}

/// The SVG of `curves` (labelled by `seeds`), titled `title`.
pub fn learning_curve_svg(title: &str, seeds: &[u64], curves: &[Curve]) -> String {
    let frame = Frame::new(curves);
    let colour = PALETTE[0];
    let mut s = frame.open(title);
    s.push_str(&frame.mean_and_band(curves, colour, 0.2));
    for (curve, seed) in curves.iter().zip(seeds) {
        let pts = frame.points(curve.iter().copied());
        let _ = writeln!(
            s,
            r#"<polyline points="{pts}" fill="none" stroke="{colour}" stroke-opacity="0.35" stroke-width="1"><title>seed {seed}</title></polyline>"#
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="end">mean of {} seeds, band: 95% CI</text>"#,
        frame.w - frame.right,
        frame.top + 14.0,
        curves.len()
    );
    s.push_str("</svg>\n");
    s
}

/// Line colours, one per series.
const PALETTE: [&str; 10] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// The SVG comparing several experiments, titled `title`: per series (a label and its seeds'
/// curves), the mean over its seeds and the 95% band, with a legend.
pub fn comparison_svg(title: &str, series: &[(String, Vec<Curve>)]) -> String {
    comparison_with(title, series, |_| String::new())
}

/// The SVG of a transfer experiment: the from-scratch and the fine-tuned curves (mean and
/// 95% band over seeds), the fine-tuned run's zero-shot success at frame 0 marked with a dot
/// and its value.
pub fn transfer_svg(title: &str, scratch: &[Curve], fine: &[Curve], zero_shot: f64) -> String {
    let series = [
        ("from scratch".to_owned(), scratch.to_vec()),
        ("pre-trained, fine-tuned".to_owned(), fine.to_vec()),
    ];
    comparison_with(title, &series, |frame| {
        let (x, y) = (frame.sx(0.0), frame.sy(zero_shot));
        format!(
            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"5\" fill=\"{}\"/><text x=\"{:.1}\" y=\"{:.1}\">zero-shot {zero_shot:.2}</text>\n",
            PALETTE[1],
            x + 8.0,
            y - 6.0
        )
    })
}

/// [`comparison_svg`], with `extra` drawn over the lines (before the legend).
fn comparison_with(
    title: &str,
    series: &[(String, Vec<Curve>)],
    extra: impl Fn(&Frame) -> String,
) -> String {
    let frame = Frame::new(series.iter().flat_map(|(_, curves)| curves));
    let mut s = frame.open(title);
    // Fainter bands when many overlap.
    let opacity = if series.len() > 3 { 0.08 } else { 0.2 };
    for (i, (_, curves)) in series.iter().enumerate() {
        s.push_str(&frame.mean_and_band(curves, PALETTE[i % PALETTE.len()], opacity));
    }
    s.push_str(&extra(&frame));
    // The legend, on a white ground over the lines, bottom left.
    let rows = series.len() as f64;
    let _ = writeln!(
        s,
        r#"<rect x="{}" y="{:.1}" width="300" height="{:.1}" fill="white" fill-opacity="0.85"/>"#,
        frame.left + 6.0,
        frame.h - frame.bottom - 24.0 - 16.0 * (rows - 1.0),
        16.0 * rows + 8.0
    );
    for (i, (label, curves)) in series.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let y = frame.h - frame.bottom - 12.0 - 16.0 * (series.len() - 1 - i) as f64;
        let x = frame.left + 12.0;
        let _ = writeln!(
            s,
            r#"<line x1="{x}" x2="{}" y1="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="2.5"/><text x="{}" y="{:.1}">{} ({} seeds)</text>"#,
            x + 18.0,
            y - 4.0,
            y - 4.0,
            x + 24.0,
            y,
            escape(label),
            curves.len()
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="end">means over seeds, bands: 95% CI</text>"#,
        frame.w - frame.right,
        frame.top + 14.0
    );
    s.push_str("</svg>\n");
    s
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_band_uses_students_t_over_seeds() {
        let curves = vec![vec![(100.0, 0.2)], vec![(110.0, 0.4)], vec![(90.0, 0.6)]];
        let s = mean_and_ci(&curves);
        assert!((s[0].0 - 100.0).abs() < 1e-9 && (s[0].1 - 0.4).abs() < 1e-9);
        // sd 0.2, n 3: 4.303 * 0.2 / sqrt(3).
        assert!((s[0].2 - 4.303 * 0.2 / 3f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn the_svg_has_one_line_per_seed_and_a_band() {
        let curves = vec![
            vec![(0.0, 0.0), (2500.0, 0.5)],
            vec![(0.0, 0.1), (2500.0, 0.7)],
        ];
        let svg = learning_curve_svg("t <1>", &[0, 1], &curves);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<polyline").count(), 3);
        assert_eq!(svg.matches("<polygon").count(), 1);
        assert!(svg.contains("t &lt;1&gt;"));
    }

    #[test]
    fn the_comparison_has_a_mean_a_band_and_a_legend_entry_per_series() {
        let a = vec![
            vec![(0.0, 0.0), (2500.0, 0.5)],
            vec![(0.0, 0.1), (2500.0, 0.7)],
        ];
        let b = vec![vec![(0.0, 0.2), (5000.0, 0.9)]];
        let svg = comparison_svg("cmp", &[("a".into(), a), ("b & c".into(), b)]);
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert_eq!(svg.matches("<polygon").count(), 2);
        assert!(svg.contains("a (2 seeds)") && svg.contains("b &amp; c (1 seeds)"));
        assert!(svg.contains(PALETTE[1]) && svg.contains(">5000<"));
    }
}
