//! The scene a caller describes: table, objects on it (poses in the table frame), the camera
//! and the simulated human's hand. [`crate::mjcf`] turns it, with the robot model, into MJCF.

use crate::MujocoError;

/// The shape of an object, full sizes in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Edge lengths along x, y, z.
    Box { size: [f64; 3] },
    /// Upright cylinder.
    Cylinder { radius: f64, height: f64 },
}

impl Shape {
    /// Height of the shape standing on its base.
    pub fn height(&self) -> f64 {
        match *self {
            Shape::Box { size } => size[2],
            Shape::Cylinder { height, .. } => height,
        }
    }
}

/// One free object on the table.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSpec {
    pub name: String,
    pub shape: Shape,
    pub rgba: [f64; 4],
    /// Mass in kg.
    pub mass: f64,
    /// Centre of the object's base in the table frame (x, y on the table top; z above it,
    /// 0 = standing on the table).
    pub position: [f64; 3],
    /// Rotation about the table's z axis, radians.
    pub yaw: f64,
    /// The object's reference point: the point the twin reports as "where the object is"
    /// (`teamtree_sim::Twin::objects`, [`crate::MujocoTwin::object_point`]), as an offset from
    /// the shape's centre in the object's own frame, so it moves and turns with the body.
    /// Zero: the centre. A scenario whose poses name some other point of the object (say a
    /// fixed height above the table) sets it so that the point starts where the scenario says.
    pub reference: [f64; 3],
}

impl ObjectSpec {
    pub fn new(name: &str, shape: Shape, rgba: [f64; 4], position: [f64; 3]) -> ObjectSpec {
        ObjectSpec {
            name: name.to_string(),
            shape,
            rgba,
            mass: 0.1,
            position,
            yaw: 0.0,
            reference: [0.0; 3],
        }
    }
}

/// The table: its top's centre is the origin of the table frame (z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableSpec {
    /// Centre of the table top in the world (robot base) frame.
    pub top_center: [f64; 3],
    /// Rotation about world z, radians.
    pub yaw: f64,
    /// Top size along the table's x and y.
    pub size: [f64; 2],
    pub thickness: f64,
}

impl Default for TableSpec {
    /// In front of Baxter, top 0.2 m below the base frame's origin (which sits at the torso,
    /// 0.93 m above the floor): within reach of both arms (as the kinematic twin's default).
    fn default() -> Self {
        TableSpec {
            top_center: [0.65, 0.0, -0.20],
            yaw: 0.0,
            size: [0.8, 1.2],
            thickness: 0.04,
        }
    }
}

/// A camera: fixed in the world looking at a point (a Kinect-like camera), or fixed to a robot
/// link (Baxter's head and hand cameras).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraSpec {
    pub name: String,
    /// The robot link the camera is fixed to; its optical frame is the link's frame (z forward,
    /// x right, y down, as Baxter's camera frames). `None`: fixed in the world at `position`,
    /// looking at `look_at`.
    pub mount: Option<String>,
    /// Position in the world frame.
    pub position: [f64; 3],
    /// The point it looks at, world frame.
    pub look_at: [f64; 3],
    /// Vertical field of view, degrees (Kinect v1: 43).
    pub fovy_deg: f64,
    pub width: u32,
    pub height: u32,
}

impl Default for CameraSpec {
    /// Across the table from the robot, looking down at the table centre (Kinect v1 optics).
    fn default() -> Self {
        CameraSpec {
            name: "kinect".into(),
            mount: None,
            position: [1.6, 0.0, 0.6],
            look_at: [0.65, 0.0, -0.20],
            fovy_deg: 43.0,
            width: 320,
            height: 240,
        }
    }
}

impl CameraSpec {
    /// One of Baxter's own cameras (`head_camera`, `left_hand_camera`, `right_hand_camera`):
    /// fixed to the URDF link of that name, 320x200 (a quarter of its 1280x800 sensor).
    pub fn baxter(name: &str) -> CameraSpec {
        CameraSpec {
            name: name.into(),
            mount: Some(name.into()),
            fovy_deg: 40.0,
            width: 320,
            height: 200,
            ..CameraSpec::default()
        }
    }
}

/// The simulated people's hands: skin-coloured mocap bodies. The model holds `slots` of them,
/// parked out of sight below the floor until [`crate::MujocoTwin::add_hand`] names one and
/// puts it in the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandSpec {
    /// How many hands the scene can hold.
    pub slots: usize,
    /// Half sizes of the palm box.
    pub half_size: [f64; 3],
}

impl Default for HandSpec {
    fn default() -> Self {
        HandSpec {
            slots: 2,
            half_size: [0.045, 0.04, 0.012],
        }
    }
}

/// A printed sheet lying flat on the table (a calibration board): seen by the cameras, touched
/// by nothing (a sheet of paper does not stop an object).
#[derive(Debug, Clone, PartialEq)]
pub struct SheetSpec {
    pub name: String,
    /// Centre of the sheet in the table frame; z is its height above the top (a hair, so the
    /// renderer draws it over the table).
    pub position: [f64; 3],
    /// Rotation about the table's z axis, radians: 0 = the image's rows along the table's x,
    /// its top toward the table's +y.
    pub yaw: f64,
    /// Width (along the image's rows) and height of the sheet, metres.
    pub size: [f64; 2],
    /// The printed image: 8-bit gray, `width` x `height`, rows top to bottom.
    pub width: u32,
    pub height: u32,
    pub gray: Vec<u8>,
}

/// How the offscreen renderer trades fidelity for speed (MJCF `<visual><quality>`). Without a
/// GPU (Mesa's llvmpipe) MuJoCo's default 4096-pixel shadow map and 4x multisampling cost
/// most of a frame; `teamtree bench render` measures each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderQuality {
    /// Shadow map size in pixels (0: no shadows).
    pub shadow_size: u32,
    /// Offscreen multisampling (0: none).
    pub offscreen_samples: u32,
}

impl RenderQuality {
    /// No shadows, no multisampling: the default, fast enough for a camera at 30 Hz in
    /// software. Objects keep their colours and edges; the floor under them has no shadow.
    pub const FAST: RenderQuality = RenderQuality {
        shadow_size: 0,
        offscreen_samples: 0,
    };
    /// MuJoCo's own defaults.
    pub const MUJOCO: RenderQuality = RenderQuality {
        shadow_size: 4096,
        offscreen_samples: 4,
    };
}

impl Default for RenderQuality {
    fn default() -> Self {
        RenderQuality::FAST
    }
}

/// Everything the twin's world holds besides the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSpec {
    pub table: TableSpec,
    pub objects: Vec<ObjectSpec>,
    pub cameras: Vec<CameraSpec>,
    /// Sheets lying on the table (calibration boards).
    pub sheets: Vec<SheetSpec>,
    /// The finger pads stop on the table top (touching it for a calibration). Off by default:
    /// grasps of objects under 5 cm tall put the 7 cm pads' ends below the top (the planner
    /// does not know the fingers' length), and the twin lets them pass through the table.
    pub solid_table: bool,
    pub hands: HandSpec,
    /// Offscreen rendering quality of every camera.
    pub render: RenderQuality,
    /// Physics timestep, seconds.
    pub timestep: f64,
    /// Joint positions an arm starts at, by arm name (others start at zero).
    pub arm_start: Vec<(String, Vec<f64>)>,
}

impl Default for SceneSpec {
    fn default() -> Self {
        SceneSpec {
            table: TableSpec::default(),
            objects: Vec::new(),
            cameras: vec![CameraSpec::default()],
            sheets: Vec::new(),
            solid_table: false,
            hands: HandSpec::default(),
            render: RenderQuality::default(),
            timestep: 0.002,
            arm_start: vec![
                (
                    "left".into(),
                    vec![-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.5],
                ),
                (
                    "right".into(),
                    vec![0.08, -1.0, 1.19, 1.94, -0.67, 1.03, 0.5],
                ),
            ],
        }
    }
}

fn finite(field: &str, v: &[f64]) -> Result<(), MujocoError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(MujocoError::BadScene {
            field: field.into(),
            reason: format!("non-finite value in {v:?}"),
        })
    }
}

fn positive(field: &str, v: &[f64]) -> Result<(), MujocoError> {
    finite(field, v)?;
    if v.iter().all(|x| *x > 0.0) {
        Ok(())
    } else {
        Err(MujocoError::BadScene {
            field: field.into(),
            reason: format!("sizes must be positive, got {v:?}"),
        })
    }
}

/// Names end up in MJCF attributes and MuJoCo's name tables.
fn name_ok(field: &str, name: &str) -> Result<(), MujocoError> {
    if !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        Ok(())
    } else {
        Err(MujocoError::BadScene {
            field: field.into(),
            reason: format!("name '{name}' must be non-empty ASCII letters, digits, '_' or '-'"),
        })
    }
}

impl SceneSpec {
    /// Every size positive, every number finite, names unique and usable.
    pub fn validate(&self) -> Result<(), MujocoError> {
        if !(self.timestep > 0.0 && self.timestep <= 0.01) {
            return Err(MujocoError::BadScene {
                field: "timestep".into(),
                reason: format!("{} s is outside (0, 0.01]", self.timestep),
            });
        }
        finite("table.top_center", &self.table.top_center)?;
        finite("table.yaw", &[self.table.yaw])?;
        positive("table.size", &self.table.size)?;
        positive("table.thickness", &[self.table.thickness])?;
        let mut seen = std::collections::HashSet::new();
        for (i, o) in self.objects.iter().enumerate() {
            let f = |s: &str| format!("objects[{i}].{s}");
            name_ok(&f("name"), &o.name)?;
            if !seen.insert(o.name.as_str()) {
                return Err(MujocoError::BadScene {
                    field: f("name"),
                    reason: format!("'{}' is used twice", o.name),
                });
            }
            match o.shape {
                Shape::Box { size } => positive(&f("shape.size"), &size)?,
                Shape::Cylinder { radius, height } => positive(&f("shape"), &[radius, height])?,
            }
            positive(&f("mass"), &[o.mass])?;
            finite(&f("position"), &o.position)?;
            finite(&f("yaw"), &[o.yaw])?;
            finite(&f("reference"), &o.reference)?;
            if o.rgba.iter().any(|c| !(0.0..=1.0).contains(c)) {
                return Err(MujocoError::BadScene {
                    field: f("rgba"),
                    reason: format!("components must be in [0, 1], got {:?}", o.rgba),
                });
            }
        }
        for (i, c) in self.cameras.iter().enumerate() {
            let f = |s: &str| format!("cameras[{i}].{s}");
            name_ok(&f("name"), &c.name)?;
            finite(&f("position"), &c.position)?;
            finite(&f("look_at"), &c.look_at)?;
            let d: f64 = (0..3).map(|k| (c.look_at[k] - c.position[k]).powi(2)).sum();
            if d < 1e-6 {
                return Err(MujocoError::BadScene {
                    field: f("look_at"),
                    reason: "the camera looks at its own position".into(),
                });
            }
            if !(c.fovy_deg > 1.0 && c.fovy_deg < 170.0) {
                return Err(MujocoError::BadScene {
                    field: f("fovy_deg"),
                    reason: format!("{} is outside (1, 170)", c.fovy_deg),
                });
            }
            if c.width == 0 || c.height == 0 || c.width > 4096 || c.height > 4096 {
                return Err(MujocoError::BadScene {
                    field: f("width/height"),
                    reason: format!("{}x{} is outside 1..=4096", c.width, c.height),
                });
            }
        }
        for (i, sh) in self.sheets.iter().enumerate() {
            let f = |s: &str| format!("sheets[{i}].{s}");
            name_ok(&f("name"), &sh.name)?;
            if !seen.insert(sh.name.as_str()) {
                return Err(MujocoError::BadScene {
                    field: f("name"),
                    reason: format!("'{}' is used twice", sh.name),
                });
            }
            finite(&f("position"), &sh.position)?;
            finite(&f("yaw"), &[sh.yaw])?;
            positive(&f("size"), &sh.size)?;
            let pixels = sh.width as usize * sh.height as usize;
            if sh.width == 0 || sh.height == 0 || sh.width > 8192 || sh.height > 8192 {
                return Err(MujocoError::BadScene {
                    field: f("width/height"),
                    reason: format!("{}x{} is outside 1..=8192", sh.width, sh.height),
                });
            }
            if sh.gray.len() != pixels {
                return Err(MujocoError::BadScene {
                    field: f("gray"),
                    reason: format!(
                        "{}x{} needs {pixels} bytes, has {}",
                        sh.width,
                        sh.height,
                        sh.gray.len()
                    ),
                });
            }
        }
        positive("hands.half_size", &self.hands.half_size)?;
        for (name, q) in &self.arm_start {
            finite(&format!("arm_start.{name}"), q)?;
        }
        if self.hands.slots > 16 {
            return Err(MujocoError::BadScene {
                field: "hands.slots".into(),
                reason: format!("{} is more than 16", self.hands.slots),
            });
        }
        Ok(())
    }

    /// World -> table frame.
    pub fn world_to_table(&self, p: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.table.yaw.sin_cos();
        let t = self.table.top_center;
        let (dx, dy) = (p[0] - t[0], p[1] - t[1]);
        [c * dx + s * dy, -s * dx + c * dy, p[2] - t[2]]
    }

    /// Table frame -> world: the position of a table-frame point in the world.
    pub fn table_to_world(&self, p: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.table.yaw.sin_cos();
        let t = self.table.top_center;
        [
            t[0] + c * p[0] - s * p[1],
            t[1] + s * p[0] + c * p[1],
            t[2] + p[2],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cup() -> ObjectSpec {
        ObjectSpec::new(
            "cup",
            Shape::Cylinder {
                radius: 0.03,
                height: 0.1,
            },
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0],
        )
    }

    fn err(s: &SceneSpec) -> String {
        s.validate().unwrap_err().to_string()
    }

    #[test]
    fn bad_scenes_name_the_field() {
        let mut s = SceneSpec {
            objects: vec![cup(), cup()],
            ..SceneSpec::default()
        };
        assert!(err(&s).contains("objects[1].name"), "{}", err(&s));
        s.objects = vec![ObjectSpec {
            shape: Shape::Box {
                size: [0.1, -0.1, 0.1],
            },
            ..cup()
        }];
        assert!(err(&s).contains("objects[0].shape.size"), "{}", err(&s));
        s.objects = vec![ObjectSpec {
            name: "a b".into(),
            ..cup()
        }];
        assert!(err(&s).contains("objects[0].name"), "{}", err(&s));
        s.objects = vec![ObjectSpec {
            rgba: [2.0, 0.0, 0.0, 1.0],
            ..cup()
        }];
        assert!(err(&s).contains("objects[0].rgba"), "{}", err(&s));
        s.objects.clear();
        s.cameras[0].width = 0;
        assert!(err(&s).contains("cameras[0].width/height"), "{}", err(&s));
        s.cameras[0].width = 64;
        s.cameras[0].look_at = s.cameras[0].position;
        assert!(err(&s).contains("cameras[0].look_at"), "{}", err(&s));
        let s = SceneSpec {
            timestep: 0.5,
            ..SceneSpec::default()
        };
        assert!(err(&s).contains("timestep"), "{}", err(&s));
        assert!(SceneSpec::default().validate().is_ok());
    }

    #[test]
    fn table_frame_round_trips_through_the_world() {
        let mut s = SceneSpec::default();
        s.table.yaw = 0.3;
        let p = [0.1, -0.2, 0.05];
        let w = s.table_to_world(p);
        let back = s.world_to_table(w);
        for k in 0..3 {
            assert!((back[k] - p[k]).abs() < 1e-12);
        }
        assert_eq!(
            SceneSpec::default().table_to_world([0.0; 3]),
            [0.65, 0.0, -0.2]
        );
    }
}
