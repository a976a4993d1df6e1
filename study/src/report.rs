//! An analysis as a person reads it: Markdown tables laid out as the seed's (Table 5.4: t, df,
//! two-tailed p, mean difference, 95 % CI; Table 5.5: r, p and N per pair), and SVG charts:
//! a pie per counted answer (Fig. 5.3) and a scatter plot with its fitted line per pair
//! (Fig. 5.4).

use std::fmt::Write;

use crate::analysis::{Analysis, Counts, Scatter};
use crate::stats::TTest;

fn f(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "–".into()
    }
}

/// The p value as SPSS prints it (0.000 below 0.0005).
fn p(v: f64) -> String {
    f(v, 3)
}

/// `.631**` for p < .01, `.539*` for p < .05.
fn starred(r: f64, p: f64) -> String {
    let stars = if p < 0.01 {
        "**"
    } else if p < 0.05 {
        "*"
    } else {
        ""
    };
    format!("{}{stars}", f(r, 3))
}

/// A file name for a chart of `name`.
pub fn slug(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect()
}

pub fn markdown(a: &Analysis) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", a.study);
    let _ = writeln!(
        s,
        "{} participant(s), {} finished.\n",
        a.participants, a.finished
    );
    descriptives(&mut s, a);
    if !a.one_sample.is_empty() {
        let rows: Vec<(String, &TTest)> = a
            .one_sample
            .iter()
            .map(|t| (t.variable.clone(), &t.value))
            .collect();
        let title = format!("One-sample test (test value = {})", a.test_value);
        t_tests(&mut s, &title, "", &rows);
    }
    if !a.paired.is_empty() {
        let rows: Vec<(String, &TTest)> = a
            .paired
            .iter()
            .map(|t| (format!("{} − {}", t.a, t.b), &t.test))
            .collect();
        t_tests(&mut s, "Paired t-tests", "Pair", &rows);
    }
    correlations(&mut s, a);
    for c in &a.counts {
        let total: usize = c.counts.iter().map(|(_, n)| n).sum();
        let _ = writeln!(s, "## {} (N = {total})\n", c.of);
        let _ = writeln!(s, "| Answer | N | % |\n|---|---|---|");
        for (v, n) in &c.counts {
            let pct = if total > 0 {
                100.0 * *n as f64 / total as f64
            } else {
                0.0
            };
            let _ = writeln!(s, "| {v} | {n} | {pct:.1} |");
        }
        let _ = writeln!(s, "\n![{}](counts_{}.svg)\n", c.of, slug(&c.of));
    }
    for g in &a.agree {
        let total = g.same + g.different;
        let _ = writeln!(
            s,
            "## {} and {} agree\n\nthe same answer: {} of {total}; different: {}\n",
            g.a, g.b, g.same, g.different
        );
    }
    for sc in &a.scatter {
        let _ = writeln!(
            s,
            "## {} against {}\n\n{} = {} + {} × {} (r = {}, N = {})\n\n![{} against {}](scatter_{}_{}.svg)\n",
            sc.y,
            sc.x,
            sc.y,
            f(sc.intercept, 3),
            f(sc.slope, 3),
            sc.x,
            f(sc.r, 3),
            sc.points.len(),
            sc.y,
            sc.x,
            slug(&sc.x),
            slug(&sc.y)
        );
    }
    s
}

/// Table 5.4's layout: N, t, df, two-tailed p, mean difference, 95 % CI.
fn t_tests(s: &mut String, title: &str, first: &str, rows: &[(String, &TTest)]) {
    let _ = writeln!(s, "## {title}\n");
    let _ = writeln!(
        s,
        "| {first} | N | t | df | Sig. (2-tailed) | Mean difference | 95 % CI lower | 95 % CI upper |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for (name, v) in rows {
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} | {} | {} | {} |",
            v.n,
            f(v.t, 3),
            v.df,
            p(v.p),
            f(v.mean_difference, 3),
            f(v.ci_low, 2),
            f(v.ci_high, 2)
        );
    }
    s.push('\n');
}

fn descriptives(s: &mut String, a: &Analysis) {
    let _ = writeln!(s, "## Subscales\n");
    let _ = writeln!(
        s,
        "| Subscale | N | Mean | SD | Min | Max | Items | Cronbach's α |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for d in &a.descriptives {
        let r = a.reliability.iter().find(|r| {
            let name = match &r.condition {
                Some(c) => format!("{}@{c}", r.subscale),
                None => r.subscale.clone(),
            };
            name == d.variable
        });
        let v = &d.value;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            d.variable,
            v.n,
            f(v.mean, 3),
            f(v.sd, 3),
            f(v.min, 2),
            f(v.max, 2),
            r.map(|r| r.items).unwrap_or(0),
            r.map(|r| f(r.alpha, 3)).unwrap_or_else(|| "–".into())
        );
    }
    s.push('\n');
}

fn correlations(s: &mut String, a: &Analysis) {
    let m = &a.correlations;
    if m.variables.is_empty() {
        return;
    }
    let _ = writeln!(s, "## Correlations (Pearson)\n");
    let _ = writeln!(s, "| | | {} |", m.variables.join(" | "));
    let _ = writeln!(s, "|---|---|{}", "---|".repeat(m.variables.len()));
    for (i, name) in m.variables.iter().enumerate() {
        let row = &m.cells[i];
        let cells =
            |g: &dyn Fn(usize) -> String| (0..row.len()).map(g).collect::<Vec<_>>().join(" | ");
        let r = cells(&|j| {
            if i == j {
                "1".into()
            } else {
                starred(row[j].r, row[j].p)
            }
        });
        let sig = cells(&|j| if i == j { String::new() } else { p(row[j].p) });
        let n = cells(&|j| row[j].n.to_string());
        let _ = writeln!(s, "| {name} | Pearson correlation | {r} |");
        let _ = writeln!(s, "| | Sig. (2-tailed) | {sig} |");
        let _ = writeln!(s, "| | N | {n} |");
    }
    let _ = writeln!(
        s,
        "\n\\*\\* significant at the 0.01 level (2-tailed); \\* at the 0.05 level.\n"
    );
}

const COLORS: &[&str] = &[
    "#4e79a7", "#e15759", "#59a14f", "#f28e2b", "#b07aa1", "#76b7b2", "#edc948", "#ff9da7",
    "#9c755f", "#bab0ac",
];

fn esc(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A pie of the answers' counts, with a legend (Fig. 5.3).
pub fn pie_svg(c: &Counts) -> String {
    let total: usize = c.counts.iter().map(|(_, n)| n).sum();
    let (cx, cy, r) = (120.0, 130.0, 100.0);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"460\" height=\"260\" font-family=\"sans-serif\" font-size=\"13\">\n<text x=\"10\" y=\"20\" font-size=\"15\">{} (N = {total})</text>\n",
        esc(&c.of)
    );
    let mut angle = -std::f64::consts::FRAC_PI_2;
    for (k, (v, n)) in c.counts.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let share = if total > 0 {
            *n as f64 / total as f64
        } else {
            0.0
        };
        if share >= 0.9999 {
            let _ = writeln!(
                s,
                "<circle cx=\"{cx}\" cy=\"{cy}\" r=\"{r}\" fill=\"{color}\"/>"
            );
        } else if share > 0.0 {
            let end = angle + share * std::f64::consts::TAU;
            let (x0, y0) = (cx + r * angle.cos(), cy + r * angle.sin());
            let (x1, y1) = (cx + r * end.cos(), cy + r * end.sin());
            let large = if share > 0.5 { 1 } else { 0 };
            let _ = writeln!(
                s,
                "<path d=\"M{cx},{cy} L{x0:.2},{y0:.2} A{r},{r} 0 {large} 1 {x1:.2},{y1:.2} Z\" fill=\"{color}\" stroke=\"white\"/>"
            );
            angle = end;
        }
        let ly = 50.0 + 20.0 * k as f64;
        let _ = writeln!(
            s,
            "<rect x=\"250\" y=\"{}\" width=\"12\" height=\"12\" fill=\"{color}\"/><text x=\"268\" y=\"{ly}\">{} — {n} ({:.1} %)</text>",
            ly - 11.0,
            esc(v),
            100.0 * share
        );
    }
    s.push_str("</svg>\n");
    s
}

/// A scatter plot with the least-squares line (Fig. 5.4).
pub fn scatter_svg(sc: &Scatter) -> String {
    let (w, h, m) = (420.0, 320.0, 50.0);
    let xs: Vec<f64> = sc.points.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = sc.points.iter().map(|p| p.1).collect();
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo < 1e-9 {
            (lo - 0.5, hi + 0.5)
        } else {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
    };
    let ((x0, x1), (y0, y1)) = (range(&xs), range(&ys));
    let px = |x: f64| m + (x - x0) / (x1 - x0) * (w - 2.0 * m);
    let py = |y: f64| h - m - (y - y0) / (y1 - y0) * (h - 2.0 * m);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<text x=\"{m}\" y=\"20\" font-size=\"14\">{} against {} (r = {}, N = {})</text>\n<rect x=\"{m}\" y=\"{m}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#888\"/>\n",
        esc(&sc.y),
        esc(&sc.x),
        f(sc.r, 3),
        sc.points.len(),
        w - 2.0 * m,
        h - 2.0 * m
    );
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text><text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">{}</text>",
        w / 2.0,
        h - 12.0,
        esc(&sc.x),
        h / 2.0,
        h / 2.0,
        esc(&sc.y)
    );
    for (lo, hi, at) in [(x0, x1, true), (y0, y1, false)] {
        for k in 0..=4 {
            let v = lo + (hi - lo) * k as f64 / 4.0;
            let _ = if at {
                writeln!(
                    s,
                    "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{v:.2}</text>",
                    px(v),
                    h - m + 15.0
                )
            } else {
                writeln!(
                    s,
                    "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{v:.2}</text>",
                    m - 5.0,
                    py(v) + 4.0
                )
            };
        }
    }
    for (x, y) in &sc.points {
        let _ = writeln!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"4\" fill=\"#4e79a7\" fill-opacity=\"0.7\"/>",
            px(*x),
            py(*y)
        );
    }
    if sc.slope.is_finite() {
        let line = |x: f64| sc.intercept + sc.slope * x;
        let _ = writeln!(
            s,
            "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#e15759\" stroke-width=\"2\"/>",
            px(x0),
            py(line(x0)).clamp(0.0, h),
            px(x1),
            py(line(x1)).clamp(0.0, h)
        );
    }
    s.push_str("</svg>\n");
    s
}

/// Every chart, as (file name, SVG).
pub fn charts(a: &Analysis) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = a
        .counts
        .iter()
        .map(|c| (format!("counts_{}.svg", slug(&c.of)), pie_svg(c)))
        .collect();
    out.extend(a.scatter.iter().map(|sc| {
        (
            format!("scatter_{}_{}.svg", slug(&sc.x), slug(&sc.y)),
            scatter_svg(sc),
        )
    }));
    out
}
