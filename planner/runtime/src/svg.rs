//! Timing diagrams like the seed's Fig. 4.5: one panel per agent, one row per behavior, the
//! state (inactive, active, working, done) as colored bars over simulated time.

use std::fmt::Write;

use teamtree_hal::Time;
use teamtree_tree::FlatTree;

use crate::sim::AgentTimeline;
use crate::Timeline;

fn color(t: Timeline) -> &'static str {
    match t {
        Timeline::Inactive => "#d9d9d9",
        Timeline::Active => "#f6c945",
        Timeline::Working => "#3b7dd8",
        Timeline::Done => "#4caf50",
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Draw the timelines (per agent: time-ordered changes) up to `end`.
pub fn timing_diagram(tree: &FlatTree, timelines: &[AgentTimeline], end: Time) -> String {
    let rows = tree.behaviors.len();
    let (label_w, plot_w, row_h, gap, top) = (170.0, 760.0, 16.0, 34.0, 40.0);
    let panel_h = rows as f64 * row_h + gap;
    let height = top + panel_h * timelines.len() as f64 + 40.0;
    let width = label_w + plot_w + 20.0;
    // A little past the end, so states that change at the very end still show.
    let span = (end.as_secs_f64() * 1.03).max(1e-3);
    let x = |t: f64| label_w + plot_w * (t / span).clamp(0.0, 1.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let legend = [
        Timeline::Inactive,
        Timeline::Active,
        Timeline::Working,
        Timeline::Done,
    ];
    for (i, t) in legend.iter().enumerate() {
        let lx = label_w + i as f64 * 110.0;
        let _ = writeln!(
            s,
            r#"<rect x="{lx}" y="10" width="14" height="12" fill="{}"/><text x="{}" y="20">{}</text>"#,
            color(*t),
            lx + 18.0,
            t.name()
        );
    }
    for (p, (agent, changes)) in timelines.iter().enumerate() {
        let y0 = top + p as f64 * panel_h;
        let _ = writeln!(
            s,
            r#"<text x="4" y="{}" font-weight="bold" font-size="13">{}</text>"#,
            y0 + 12.0,
            esc(agent.as_str())
        );
        for (r, b) in tree.behaviors.iter().enumerate() {
            let y = y0 + 18.0 + r as f64 * row_h;
            let _ = writeln!(
                s,
                r#"<text x="8" y="{}">{}</text>"#,
                y + 11.0,
                esc(&tree.label(*b))
            );
            let mut state = Timeline::Inactive;
            let mut since = 0.0;
            for (t, n, st) in changes.iter().filter(|(_, n, _)| n == b) {
                let _ = n;
                let ts = t.as_secs_f64();
                if ts > since {
                    let _ = writeln!(
                        s,
                        r#"<rect x="{:.2}" y="{y}" width="{:.2}" height="{}" fill="{}"/>"#,
                        x(since),
                        x(ts) - x(since),
                        row_h - 3.0,
                        color(state)
                    );
                }
                state = *st;
                since = ts;
            }
            if span > since {
                let _ = writeln!(
                    s,
                    r#"<rect x="{:.2}" y="{y}" width="{:.2}" height="{}" fill="{}"/>"#,
                    x(since),
                    x(span) - x(since),
                    row_h - 3.0,
                    color(state)
                );
            }
        }
    }
    // Time axis.
    let ay = top + panel_h * timelines.len() as f64;
    let _ = writeln!(
        s,
        r#"<line x1="{label_w}" y1="{ay}" x2="{}" y2="{ay}" stroke="black"/>"#,
        label_w + plot_w
    );
    let step = [1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 60.0, 120.0, 300.0, 600.0]
        .into_iter()
        .find(|s| span / s <= 12.0)
        .unwrap_or(1200.0);
    let mut t = 0.0;
    while t <= span + 1e-9 {
        let _ = writeln!(
            s,
            r#"<line x1="{0:.2}" y1="{ay}" x2="{0:.2}" y2="{1}" stroke="black"/><text x="{0:.2}" y="{2}" text-anchor="middle">{t}s</text>"#,
            x(t),
            ay + 4.0,
            ay + 16.0
        );
        t += step;
    }
    s.push_str("</svg>\n");
    s
}
