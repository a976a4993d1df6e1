//! Renders the default Baxter scene (two objects, a hand) from the Kinect and writes the
//! colour image as a binary PPM and the depth as a 16-bit PGM: `cargo run -p teamtree-mujoco
//! --example snapshot -- out_prefix [width height]`.

use std::io::Write;
use std::time::Duration;

use teamtree_hal::Camera;
use teamtree_mujoco::{CameraSpec, MujocoTwin, ObjectSpec, SceneSpec, Shape};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let prefix = args.first().cloned().unwrap_or_else(|| "snapshot".into());
    let width: u32 = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(640);
    let height: u32 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(480);
    let mut scene = SceneSpec {
        cameras: vec![CameraSpec {
            width,
            height,
            ..CameraSpec::default()
        }],
        ..SceneSpec::default()
    };
    scene.objects.push(ObjectSpec::new(
        "cup",
        Shape::Cylinder {
            radius: 0.04,
            height: 0.1,
        },
        [0.9, 0.1, 0.1, 1.0],
        [0.1, -0.2, 0.0],
    ));
    scene.objects.push(ObjectSpec::new(
        "tea",
        Shape::Box {
            size: [0.06, 0.1, 0.04],
        },
        [0.1, 0.6, 0.2, 1.0],
        [0.0, 0.25, 0.0],
    ));
    let twin = MujocoTwin::baxter(scene)?;
    twin.add_hand("human", [1.0, -0.1, -0.05])?;
    twin.advance(Duration::from_millis(200));
    let f = twin.camera("kinect")?.next_frame(Duration::from_secs(1))?;
    let mut ppm = std::fs::File::create(format!("{prefix}.ppm"))?;
    write!(ppm, "P6\n{} {}\n255\n", f.color.width, f.color.height)?;
    ppm.write_all(&f.color.data)?;
    if let Some(d) = &f.depth {
        let mut pgm = std::fs::File::create(format!("{prefix}_depth.pgm"))?;
        write!(pgm, "P5\n{} {}\n65535\n", d.width, d.height)?;
        for v in &d.data {
            pgm.write_all(&v.to_be_bytes())?;
        }
    }
    println!(
        "wrote {prefix}.ppm and {prefix}_depth.pgm ({}x{})",
        f.color.width, f.color.height
    );
    Ok(())
}
