//! `teamtree bench render`: MuJoCo's offscreen rendering per frame (colour + depth) on the
//! twin's scene, at each size and quality, with where the time goes (scene sync, draw and
//! read-back, buffer copy and depth conversion), and optionally MuJoCo's own Python renderer on
//! the very same MJCF for comparison.

use super::CliError;
use std::process::{Command, ExitCode};
use std::time::{Duration, Instant};

use indicatif::ProgressBar;
use teamtree_mujoco::{
    CameraMode, CameraSpec, MujocoTwin, ObjectSpec, RenderQuality, RenderTiming, SceneSpec, Shape,
};

#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Example:\n  teamtree bench render --sizes 320x240,640x480 --frames 60 --python"
)]
pub struct BenchRenderArgs {
    /// Image sizes, WIDTHxHEIGHT, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "320x240,640x480", value_parser = parse_size)]
    pub sizes: Vec<(u32, u32)>,
    /// Frames measured per size and quality (after 3 warm-up frames).
    #[arg(long, default_value_t = 60)]
    pub frames: usize,
    /// Qualities: fast (no shadows, no multisampling: the twin's default), mujoco (MuJoCo's
    /// defaults: 4096 shadow map, 4x multisampling), shadows or msaa (one of the two).
    #[arg(long, value_delimiter = ',', default_value = "fast,mujoco")]
    pub quality: Vec<QualityName>,
    /// Also time MuJoCo's Python renderer (pip mujoco, scripts/render_bench.py) on the same MJCF.
    #[arg(long)]
    pub python: bool,
    /// One JSON object per line instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum QualityName {
    Fast,
    Mujoco,
    /// MuJoCo's shadow map only (no multisampling).
    Shadows,
    /// MuJoCo's 4x multisampling only (no shadows).
    Msaa,
}

impl QualityName {
    fn quality(self) -> RenderQuality {
        match self {
            QualityName::Fast => RenderQuality::FAST,
            QualityName::Mujoco => RenderQuality::MUJOCO,
            QualityName::Shadows => RenderQuality {
                offscreen_samples: 0,
                ..RenderQuality::MUJOCO
            },
            QualityName::Msaa => RenderQuality {
                shadow_size: 0,
                ..RenderQuality::MUJOCO
            },
        }
    }
    fn label(self) -> &'static str {
        match self {
            QualityName::Fast => "fast",
            QualityName::Mujoco => "mujoco",
            QualityName::Shadows => "shadows",
            QualityName::Msaa => "msaa",
        }
    }
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("'{s}': expected WIDTHxHEIGHT, e.g. 320x240"))?;
    let n = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|n| (16..=4096).contains(n))
            .ok_or_else(|| format!("'{s}': sizes are 16..4096 pixels"))
    };
    Ok((n(w)?, n(h)?))
}

/// The twin's table with four boxes, both arms at their start pose, one Kinect-like camera.
fn scene(width: u32, height: u32, render: RenderQuality) -> SceneSpec {
    let mut s = SceneSpec {
        cameras: vec![CameraSpec {
            width,
            height,
            ..CameraSpec::default()
        }],
        render,
        ..SceneSpec::default()
    };
    for (i, y) in [-0.3, -0.1, 0.1, 0.3].into_iter().enumerate() {
        s.objects.push(ObjectSpec::new(
            &format!("obj{i}"),
            Shape::Box {
                size: [0.04, 0.04, 0.06],
            },
            [0.2 * i as f64, 0.5, 0.8, 1.0],
            [0.0, y, 0.0],
        ));
    }
    s
}

/// Mean timing of `frames` frames (the scene steps 1/30 s of simulated time between frames).
struct Measured {
    mean: RenderTiming,
    wall_per_frame: Duration,
    mjcf: String,
}

fn measure(
    size: (u32, u32),
    q: RenderQuality,
    frames: usize,
    bar: &ProgressBar,
) -> Result<Measured, CliError> {
    let twin = MujocoTwin::new(
        scene(size.0, size.1, q),
        &teamtree_urdf::baxter(),
        &teamtree_urdf::BAXTER_ARMS,
        CameraMode::Rendered,
    )
    .map_err(CliError::runtime_in("building the twin"))?;
    let cam = twin
        .camera("kinect")
        .map_err(CliError::runtime_in("the twin's camera"))?;
    let steps = (1.0 / 30.0 / twin.timestep().as_secs_f64())
        .round()
        .max(1.0) as usize;
    for _ in 0..3 {
        cam.render_now().map_err(CliError::runtime)?;
    }
    let mut sum = RenderTiming::default();
    let mut wall = Duration::ZERO;
    for _ in 0..frames {
        for _ in 0..steps {
            twin.step();
        }
        let t = Instant::now();
        cam.render_now().map_err(CliError::runtime)?;
        wall += t.elapsed();
        let f = cam.last_timing().unwrap_or_default();
        sum.sync += f.sync;
        sum.draw_read += f.draw_read;
        sum.convert += f.convert;
        bar.inc(1);
    }
    let n = frames.max(1) as u32;
    Ok(Measured {
        mean: RenderTiming {
            sync: sum.sync / n,
            draw_read: sum.draw_read / n,
            convert: sum.convert / n,
        },
        wall_per_frame: wall / n,
        mjcf: twin.mjcf().to_string(),
    })
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// MuJoCo's Python renderer on `mjcf`: its JSON line, or why not.
fn python(mjcf: &str, size: (u32, u32), frames: usize) -> Result<serde_json::Value, CliError> {
    let dir = std::env::temp_dir().join(format!("teamtree-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(CliError::runtime_in(dir.display().to_string()))?;
    let file = dir.join("scene.xml");
    std::fs::write(&file, mjcf).map_err(CliError::runtime_in(file.display().to_string()))?;
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/render_bench.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(&file)
        .args([
            "--camera",
            "kinect",
            "--size",
            &format!("{}x{}", size.0, size.1),
            "--frames",
            &frames.to_string(),
        ])
        .output()
        .map_err(CliError::runtime_in("python3"))?;
    if !out.status.success() {
        return Err(format!("{script}: {}", String::from_utf8_lossy(&out.stderr).trim()).into());
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().last().unwrap_or_default();
    serde_json::from_str(line).map_err(CliError::runtime_in(format!("{script} printed {line:?}")))
}

/// Checks the arguments (2 when wrong), then measures; what fails then is the machine (3).
pub fn run(a: &BenchRenderArgs) -> Result<ExitCode, super::CliError> {
    if a.frames == 0 {
        return Err("--frames must be at least 1".into());
    }
    measure_all(a).map_err(CliError::runtime)
}

fn measure_all(a: &BenchRenderArgs) -> Result<ExitCode, CliError> {
    let bar = super::progress::bar(
        (a.sizes.len() * a.quality.len() * a.frames) as u64,
        "frames",
    );
    let mut lines = Vec::new();
    for &size in &a.sizes {
        for &q in &a.quality {
            bar.set_message(format!("{}x{} {}", size.0, size.1, q.label()));
            let m = measure(size, q.quality(), a.frames, &bar)?;
            let py = if a.python {
                Some(python(&m.mjcf, size, a.frames))
            } else {
                None
            };
            lines.push((size, q, m, py));
        }
    }
    bar.finish_and_clear();
    for (size, q, m, py) in lines {
        let fps = 1.0 / m.wall_per_frame.as_secs_f64();
        let py_json = match &py {
            Some(Ok(v)) => v.clone(),
            Some(Err(e)) => serde_json::json!({ "error": e.to_string() }),
            None => serde_json::Value::Null,
        };
        if a.json {
            println!(
                "{}",
                serde_json::json!({
                    "bench": "render",
                    "width": size.0,
                    "height": size.1,
                    "quality": q.label(),
                    "ms_per_frame": ms(m.wall_per_frame),
                    "fps": fps,
                    "sync_ms": ms(m.mean.sync),
                    "draw_read_ms": ms(m.mean.draw_read),
                    "convert_ms": ms(m.mean.convert),
                    "python": py_json,
                })
            );
            continue;
        }
        println!(
            "render {}x{} rgb+depth, {:6}: {:7.2} ms/frame ({fps:6.1} fps): sync {:.2} ms, draw+read {:.2} ms, copy+depth {:.2} ms",
            size.0,
            size.1,
            q.label(),
            ms(m.wall_per_frame),
            ms(m.mean.sync),
            ms(m.mean.draw_read),
            ms(m.mean.convert),
        );
        match py {
            Some(Ok(v)) => println!(
                "  mujoco python ({}) on the same MJCF, rgb + depth renders: {:.2} ms/frame ({:.1} fps)",
                v["renderer"].as_str().unwrap_or("?"),
                v["ms_per_frame"].as_f64().unwrap_or(f64::NAN),
                v["fps"].as_f64().unwrap_or(f64::NAN)
            ),
            Some(Err(e)) => println!("  mujoco python: not measured: {e}"),
            None => {}
        }
    }
    Ok(ExitCode::SUCCESS)
}
