//! Per-frame timing of hand detection, color-blob tracking and ArUco detection on synthetic
//! frames at 640×480 and 1920×1080, with OpenCV on one thread.
//!
//! `cargo run --release -p teamtree-perception --example bench_perception [frames] [threads]`

use teamtree_perception::bench::{bench_all, set_opencv_threads};
use teamtree_perception::HandConfig;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, what: &str, default: i64| -> i64 {
        match args.get(i) {
            None => default,
            Some(s) => s.parse().unwrap_or_else(|_| {
                eprintln!("argument {} ({what}): '{s}' is not an integer", i + 1);
                std::process::exit(2)
            }),
        }
    };
    let frames = arg(0, "frames", 200).max(1) as usize;
    let threads = arg(1, "threads", 1) as i32;
    if let Err(e) = set_opencv_threads(threads) {
        eprintln!("error: {e}");
        std::process::exit(1)
    }
    println!("OpenCV threads: {threads}, {frames} frames each");
    println!("pipeline   size        median_ms  p90_ms  mean_ms");
    for (w, h) in [(640, 480), (1920, 1080)] {
        match bench_all(w, h, frames, HandConfig::default()) {
            Ok(figs) => {
                for f in figs {
                    println!(
                        "{:<10} {:<11} {:<10.3} {:<7.3} {:.3}",
                        f.pipeline,
                        format!("{}x{}", f.width, f.height),
                        f.median_ms,
                        f.p90_ms,
                        f.mean_ms
                    );
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1)
            }
        }
    }
}
