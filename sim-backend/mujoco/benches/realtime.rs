//! Simulated seconds per wall-clock second of the Baxter twin: physics only (both arms
//! tracking trajectories, a grasp cycle), then with the Kinect rendering colour + depth at
//! 30 Hz of simulated time (320x240 and 640x480). Run: `cargo bench -p teamtree-mujoco`.

use std::time::{Duration, Instant};

use teamtree_hal::{Arm, Camera, JointTrajectory, TrajectoryPoint};
use teamtree_mujoco::{CameraSpec, MujocoTwin, ObjectSpec, SceneSpec, Shape};

fn scene(width: u32, height: u32) -> SceneSpec {
    let mut s = SceneSpec {
        cameras: vec![CameraSpec {
            width,
            height,
            ..CameraSpec::default()
        }],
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

/// A 2 s swing of the shoulder and elbow out and back, sampled at 100 Hz.
fn swing(arm: &dyn Arm) -> JointTrajectory {
    let q0 = arm.joint_state().map(|s| s.positions).unwrap_or_default();
    let points = (1..=200)
        .map(|k| {
            let s = (k as f64 / 200.0 * std::f64::consts::PI).sin();
            TrajectoryPoint {
                time_from_start: Duration::from_millis(10 * k),
                positions: q0
                    .iter()
                    .enumerate()
                    .map(|(j, q)| q + if j < 4 { 0.3 * s } else { 0.0 })
                    .collect(),
                velocities: vec![],
                accelerations: vec![],
            }
        })
        .collect();
    JointTrajectory {
        joint_names: arm.joint_names(),
        points,
    }
}

fn run(width: u32, height: u32, render: bool, sim_seconds: f64) -> (f64, usize) {
    let twin = match MujocoTwin::baxter(scene(width, height)) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("cannot build the twin: {e}");
            std::process::exit(1);
        }
    };
    let arms: Vec<_> = ["left", "right"]
        .iter()
        .filter_map(|n| twin.arm(n).ok())
        .collect();
    let cam = twin.camera("kinect").ok();
    let frame_every = Duration::from_secs_f64(1.0 / 30.0);
    let steps_per_frame =
        (frame_every.as_secs_f64() / twin.timestep().as_secs_f64()).round() as u64;
    let total = (sim_seconds / twin.timestep().as_secs_f64()).round() as u64;
    let mut frames = 0;
    let start = Instant::now();
    for step in 0..total {
        if step % 1000 == 0 {
            for a in &arms {
                let t = swing(a.as_ref());
                if let Err(e) = a.send_trajectory(t) {
                    eprintln!("trajectory refused: {e}");
                }
            }
        }
        twin.step();
        if render && step % steps_per_frame == 0 {
            if let Some(c) = &cam {
                match c.next_frame(Duration::from_secs(1)) {
                    Ok(_) => frames += 1,
                    Err(e) => {
                        eprintln!("rendering failed: {e}");
                        std::process::exit(1);
                    }
                }
            }
        }
    }
    (sim_seconds / start.elapsed().as_secs_f64(), frames)
}

fn main() {
    let (rate, _) = run(320, 240, false, 20.0);
    println!("physics only (2 arms tracking, 4 objects, dt 2 ms): {rate:.1} sim s per wall s");
    for (w, h) in [(320, 240), (640, 480)] {
        let (rate, frames) = run(w, h, true, 4.0);
        println!(
            "physics + {w}x{h} colour+depth at 30 Hz sim ({frames} frames): {rate:.2} sim s per wall s ({:.1} ms per frame incl. physics)",
            4000.0 / rate / frames.max(1) as f64
        );
    }
}
