//! [`MjCamera`]: a Kinect-like camera in the twin. `Rendered` mode draws colour (RGB8) and
//! registered depth (16UC1, millimetres) offscreen with MuJoCo's renderer on EGL (Mesa's
//! software rasteriser works without a GPU); `Oracle` mode renders nothing and reports where
//! the hands and objects truly are, in the world, in the camera's optical frame and in pixels.

use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Mutex;
use std::thread::JoinHandle;
use std::time::Duration;

use mujoco_rs::prelude::MjvCamera;
use mujoco_rs::renderer::MjRenderer;
use teamtree_hal::{
    Camera, CameraIntrinsics, Clock, ColorEncoding, ColorImage, DepthImage, Frame, HalError,
    SimClock, Time,
};
use teamtree_urdf::nalgebra::{
    Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3,
};

use crate::scene::{CameraSpec, TableSpec};
use crate::world::{lock, Shared};

/// How a camera produces its output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraMode {
    /// Offscreen rendering: `next_frame` gives colour and depth.
    Rendered,
    /// No rendering: `next_frame` is unsupported, `oracle` gives true positions.
    Oracle,
}

/// Where one thing is, as the camera would see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen {
    /// World (robot base) frame.
    pub world: [f64; 3],
    /// The camera's optical frame (x right, y down, z forward).
    pub optical: [f64; 3],
    /// Pixel (u, v), when in front of the camera and inside the image.
    pub pixel: Option<(f64, f64)>,
}

/// The oracle's answer: every hand and object at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct OracleView {
    pub stamp: Time,
    pub frame_id: String,
    pub hands: Vec<(String, Seen)>,
    pub objects: Vec<(String, Seen)>,
}

/// Where the time of one rendered frame went.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RenderTiming {
    /// Copying the simulation state into MuJoCo's scene (under the world lock).
    pub sync: Duration,
    /// Drawing, reading the pixels back, flipping them and linearising depth (MuJoCo + GL).
    pub draw_read: Duration,
    /// Copying the buffers out and converting depth to millimetres.
    pub convert: Duration,
}

impl RenderTiming {
    pub fn total(&self) -> Duration {
        self.sync + self.draw_read + self.convert
    }
}

type Rendered = Result<(Time, Vec<u8>, Vec<f32>, f64, RenderTiming), String>;

/// The thread that owns a camera's offscreen renderer (an EGL context is current on one
/// thread only).
struct RenderThread {
    request: Option<Sender<()>>,
    reply: Receiver<Rendered>,
    handle: Option<JoinHandle<()>>,
}

impl Drop for RenderThread {
    /// Stop the thread and wait until its renderer is gone: a thread still tearing down its
    /// EGL context while the process exits races Mesa's own exit handlers (seen as heap
    /// corruption, SIGABRT, after every test of a binary had passed).
    fn drop(&mut self) {
        drop(self.request.take());
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

pub struct MjCamera {
    pub(crate) world: Shared,
    pub(crate) clock: SimClock,
    pub(crate) spec: CameraSpec,
    pub(crate) cam_id: usize,
    pub(crate) mode: CameraMode,
    last: Mutex<Option<Time>>,
    thread: Mutex<Option<RenderThread>>,
    timing: Mutex<Option<RenderTiming>>,
}

impl MjCamera {
    pub(crate) fn new(
        world: Shared,
        clock: SimClock,
        spec: CameraSpec,
        cam_id: usize,
        mode: CameraMode,
    ) -> MjCamera {
        MjCamera {
            world,
            clock,
            spec,
            cam_id,
            mode,
            last: Mutex::new(None),
            thread: Mutex::new(None),
            timing: Mutex::new(None),
        }
    }

    pub fn mode(&self) -> CameraMode {
        self.mode
    }

    /// Pinhole intrinsics of MuJoCo's camera: square pixels, focal length from the vertical
    /// field of view, principal point at the image centre (pixel centres at integers).
    pub fn pinhole(&self) -> CameraIntrinsics {
        let (w, h) = (self.spec.width as f64, self.spec.height as f64);
        let f = (h / 2.0) / (self.spec.fovy_deg.to_radians() / 2.0).tan();
        CameraIntrinsics {
            width: self.spec.width,
            height: self.spec.height,
            fx: f,
            fy: f,
            cx: (w - 1.0) / 2.0,
            cy: (h - 1.0) / 2.0,
        }
    }

    /// The optical frame's pose now: origin and rotation (columns: optical x, y, z in world).
    pub fn optical_pose(&self) -> ([f64; 3], Matrix3<f64>) {
        let w = lock(&self.world);
        let p = w.data.cam_xpos()[self.cam_id];
        let m = w.data.cam_xmat()[self.cam_id];
        // MuJoCo's camera looks along -z with +y up; the optical frame has y down, z forward.
        let r = Matrix3::new(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]);
        let flip = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
        (p, r * flip)
    }

    /// table <- camera optical frame now: the camera's calibration against `table` (the
    /// scene's table), as `teamtree calibrate camera` would find it.
    pub fn table_from_camera(&self, table: &TableSpec) -> Isometry3<f64> {
        let (o, r) = self.optical_pose();
        let world_from_camera = Isometry3::from_parts(
            Translation3::new(o[0], o[1], o[2]),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
        );
        let t = table.top_center;
        let world_from_table = Isometry3::from_parts(
            Translation3::new(t[0], t[1], t[2]),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), table.yaw),
        );
        world_from_table.inverse() * world_from_camera
    }

    /// Where a world point appears to this camera.
    pub fn see(&self, world: [f64; 3]) -> Seen {
        let (origin, r) = self.optical_pose();
        let o = r.transpose() * (Vector3::from(world) - Vector3::from(origin));
        let k = self.pinhole();
        let pixel = k.project([o.x, o.y, o.z]).filter(|(u, v)| {
            *u >= -0.5 && *v >= -0.5 && *u < k.width as f64 - 0.5 && *v < k.height as f64 - 0.5
        });
        Seen {
            world,
            optical: [o.x, o.y, o.z],
            pixel,
        }
    }

    /// True positions of every hand in the scene and every object, without rendering.
    pub fn oracle(&self) -> OracleView {
        let (hands, objects) = {
            let w = lock(&self.world);
            let hands: Vec<(String, [f64; 3])> = (0..w.hands.len())
                .filter_map(|k| Some((w.hands[k].name.clone()?, w.hand_position(k))))
                .collect();
            let objects: Vec<(String, [f64; 3])> = w
                .objects
                .iter()
                .map(|o| (o.name.clone(), w.body_pose(o.body).0))
                .collect();
            (hands, objects)
        };
        OracleView {
            stamp: self.clock.now(),
            frame_id: self.frame_id(),
            hands: hands.into_iter().map(|(n, p)| (n, self.see(p))).collect(),
            objects: objects.into_iter().map(|(n, p)| (n, self.see(p))).collect(),
        }
    }

    fn spawn(&self) -> RenderThread {
        let (req_tx, req_rx) = channel::<()>();
        let (rep_tx, rep_rx) = channel::<Rendered>();
        let world = self.world.clone();
        let clock = self.clock.clone();
        let (width, height, cam) = (self.spec.width, self.spec.height, self.cam_id);
        let handle = std::thread::spawn(move || {
            let built = {
                let w = lock(&world);
                MjRenderer::builder()
                    .width(width)
                    .height(height)
                    .rgb(true)
                    .depth(true)
                    .camera(MjvCamera::new_fixed(cam))
                    .build(w.data.model())
            };
            let mut renderer = match built {
                Ok(r) => r,
                Err(e) => {
                    // Answer every request with the reason until the camera is dropped.
                    let reason = format!("creating the offscreen renderer: {e:?}");
                    while req_rx.recv().is_ok() {
                        if rep_tx.send(Err(reason.clone())).is_err() {
                            return;
                        }
                    }
                    return;
                }
            };
            while req_rx.recv().is_ok() {
                let out = (|| -> Rendered {
                    let t0 = std::time::Instant::now();
                    let (stamp, far) = {
                        let mut w = lock(&world);
                        renderer
                            .sync_data(&mut w.data)
                            .map_err(|e| format!("syncing the scene: {e:?}"))?;
                        let m = w.data.model();
                        let far = m.vis().map.zfar as f64 * m.stat().extent;
                        (clock.now(), far)
                    };
                    let t1 = std::time::Instant::now();
                    renderer.render().map_err(|e| format!("rendering: {e:?}"))?;
                    let t2 = std::time::Instant::now();
                    let rgb = renderer.rgb_flat().ok_or("no colour buffer")?.to_vec();
                    let depth = renderer.depth_flat().ok_or("no depth buffer")?.to_vec();
                    let timing = RenderTiming {
                        sync: t1 - t0,
                        draw_read: t2 - t1,
                        convert: t2.elapsed(),
                    };
                    Ok((stamp, rgb, depth, far, timing))
                })();
                if rep_tx.send(out).is_err() {
                    return;
                }
            }
        });
        RenderThread {
            request: Some(req_tx),
            reply: rep_rx,
            handle: Some(handle),
        }
    }

    /// Where the time of the last rendered frame went (the depth conversion included).
    pub fn last_timing(&self) -> Option<RenderTiming> {
        *self.timing.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Render the scene as it is now, whether or not the simulation moved (for benchmarks;
    /// [`Camera::next_frame`] waits for a new instant).
    pub fn render_now(&self) -> Result<Frame, HalError> {
        self.render()
    }

    fn render(&self) -> Result<Frame, HalError> {
        let bad = |reason: String| HalError::Device {
            device: self.spec.name.clone(),
            reason,
        };
        let mut t = self.thread.lock().unwrap_or_else(|p| p.into_inner());
        let th = t.get_or_insert_with(|| self.spawn());
        th.request
            .as_ref()
            .and_then(|r| r.send(()).ok())
            .ok_or_else(|| bad("the render thread has stopped".into()))?;
        let (stamp, rgb, depth, far, mut timing) = th
            .reply
            .recv()
            .map_err(|_| bad("the render thread has stopped".into()))?
            .map_err(bad)?;
        let converting = std::time::Instant::now();
        let k = self.pinhole();
        let depth_mm = depth
            .iter()
            .map(|&d| {
                let d = d as f64;
                if !d.is_finite() || d <= 0.0 || d >= far * 0.999 {
                    0
                } else {
                    (d * 1000.0).round().min(u16::MAX as f64) as u16
                }
            })
            .collect();
        let frame = Frame {
            stamp,
            frame_id: self.frame_id(),
            color: ColorImage {
                width: k.width,
                height: k.height,
                encoding: ColorEncoding::Rgb8,
                data: rgb,
            },
            depth: Some(DepthImage {
                width: k.width,
                height: k.height,
                data: depth_mm,
            }),
            intrinsics: k,
        };
        frame.validate(&self.spec.name)?;
        timing.convert += converting.elapsed();
        *self.timing.lock().unwrap_or_else(|p| p.into_inner()) = Some(timing);
        Ok(frame)
    }
}

impl Camera for MjCamera {
    fn name(&self) -> &str {
        &self.spec.name
    }

    fn frame_id(&self) -> String {
        format!("{}_rgb_optical_frame", self.spec.name)
    }

    fn intrinsics(&self) -> Result<CameraIntrinsics, HalError> {
        Ok(self.pinhole())
    }

    /// Renders the scene as it is now; when the simulation has not moved since the last frame,
    /// waits (on simulated time, at most `timeout`) for it to.
    fn next_frame(&self, timeout: Duration) -> Result<Frame, HalError> {
        if self.mode == CameraMode::Oracle {
            return Err(HalError::Unsupported {
                device: self.spec.name.clone(),
                what: "images in oracle mode (use MjCamera::oracle)".into(),
            });
        }
        let last = *self.last.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(last) = last {
            let now = self.clock.now();
            if now <= last {
                let dt = lock(&self.world).dt;
                let until = (last + Duration::from_secs_f64(dt)).min(now + timeout);
                self.clock.sleep_until(until)?;
                if self.clock.now() <= last {
                    return Err(HalError::Timeout {
                        what: format!("a new frame from '{}'", self.spec.name),
                        after: timeout,
                    });
                }
            }
        }
        let frame = self.render()?;
        *self.last.lock().unwrap_or_else(|p| p.into_inner()) = Some(frame.stamp);
        Ok(frame)
    }
}
