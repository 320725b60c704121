//! Learning curves as SVG: evaluation success against exploration frames, one thin line per
//! seed, their mean, and a 95% confidence band (Student's t over seeds).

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

/// The SVG of `curves` (labelled by `seeds`), titled `title`.
pub fn learning_curve_svg(title: &str, seeds: &[u64], curves: &[Curve]) -> String {
    let (w, h, left, right, top, bottom) = (720.0, 440.0, 70.0, 20.0, 40.0, 55.0);
    let x_max = curves
        .iter()
        .flat_map(|c| c.iter().map(|p| p.0))
        .fold(1.0f64, f64::max);
    let sx = |x: f64| left + (w - left - right) * x / x_max;
    let sy = |y: f64| top + (h - top - bottom) * (1.0 - y.clamp(0.0, 1.0));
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
    // Axes and grid.
    for i in 0..=5 {
        let y = f64::from(i) / 5.0;
        let _ = writeln!(
            s,
            r##"<line x1="{left}" x2="{}" y1="{:.1}" y2="{:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{y:.1}</text>"##,
            w - right,
            sy(y),
            sy(y),
            left - 6.0,
            sy(y) + 4.0
        );
    }
    for i in 0..=5 {
        let x = x_max * f64::from(i) / 5.0;
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{}" text-anchor="middle">{:.0}</text>"#,
            sx(x),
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
    let stats = mean_and_ci(curves);
    if !stats.is_empty() {
        // The 95% band.
        let mut band = String::new();
        for &(x, m, hw) in &stats {
            let _ = write!(band, "{:.1},{:.1} ", sx(x), sy(m + hw));
        }
        for &(x, m, hw) in stats.iter().rev() {
            let _ = write!(band, "{:.1},{:.1} ", sx(x), sy(m - hw));
        }
        let _ = writeln!(
            s,
            r##"<polygon points="{band}" fill="#1f77b4" fill-opacity="0.2" stroke="none"/>"##
        );
    }
    for (curve, seed) in curves.iter().zip(seeds) {
        let pts: String = curve
            .iter()
            .map(|&(x, y)| format!("{:.1},{:.1} ", sx(x), sy(y)))
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline points="{pts}" fill="none" stroke="#1f77b4" stroke-opacity="0.35" stroke-width="1"><title>seed {seed}</title></polyline>"##
        );
    }
    let mean: String = stats
        .iter()
        .map(|&(x, m, _)| format!("{:.1},{:.1} ", sx(x), sy(m)))
        .collect();
    let _ = writeln!(
        s,
        r##"<polyline points="{mean}" fill="none" stroke="#1f77b4" stroke-width="2.5"/>"##
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="end">mean of {} seeds, band: 95% CI</text>"#,
        w - right,
        top + 14.0,
        curves.len()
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
}
