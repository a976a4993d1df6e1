//! A calibration board: a grid of ArUco markers printed on one sheet ([`BoardSpec`]), its image
//! for printing or for the twin's texture ([`BoardSpec::image`]), and its detection in a frame
//! ([`BoardDetector`]): every marker corner found, paired with where that corner is on the board.
//!
//! Board frame: origin at the sheet's centre, x along the printed rows (to the right of the
//! image), y toward the top of the image, z out of the printed face. Marker `first_id` is at the
//! top left; ids increase along a row, then down the rows.

use opencv::aruco;
use opencv::core::{Mat, Rect, Scalar, CV_8UC1};
use opencv::prelude::*;
use serde::{Deserialize, Serialize};
use teamtree_hal::Frame;

use crate::error::Stage;
use crate::markers::{MarkerDetector, MarkerDictionary};
use crate::PerceptionError;

/// The printed board, as `lab.yaml` describes it (`board:`), lengths in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardSpec {
    #[serde(default = "default_dictionary")]
    pub dictionary: MarkerDictionary,
    /// Markers along x (a row) and along y (a column).
    pub markers: [u32; 2],
    /// Side of one marker's black square.
    pub marker_length: f64,
    /// White gap between neighbouring markers, and the white margin around the grid.
    pub separation: f64,
    /// The id of the top-left marker.
    #[serde(default)]
    pub first_id: i32,
}

fn default_dictionary() -> MarkerDictionary {
    MarkerDictionary::Dict4x4_50
}

impl Default for BoardSpec {
    /// 4 x 3 markers of 8 cm with 4 cm gaps: a 0.52 x 0.40 m sheet (fits A2), big enough for a
    /// 320x240 Kinect-like camera 1.3 m away to decode each marker and tell its corners from
    /// its neighbours'.
    fn default() -> Self {
        BoardSpec {
            dictionary: MarkerDictionary::Dict4x4_50,
            markers: [4, 3],
            marker_length: 0.08,
            separation: 0.04,
            first_id: 0,
        }
    }
}

impl BoardSpec {
    /// Sizes positive, the ids inside the dictionary.
    pub fn validate(&self) -> Result<(), PerceptionError> {
        let bad = |field: &str, reason: String| PerceptionError::BadConfig {
            field: format!("board.{field}"),
            reason,
        };
        if self.markers[0] == 0 || self.markers[1] == 0 || self.count() > 1000 {
            return Err(bad(
                "markers",
                format!("{:?}: need 1 to 1000 markers", self.markers),
            ));
        }
        for (field, v) in [
            ("marker_length", self.marker_length),
            ("separation", self.separation),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 2.0) {
                return Err(bad(field, format!("{v} m is not a length in (0, 2)")));
            }
        }
        let last = self.first_id as i64 + self.count() as i64 - 1;
        let size = self.dictionary.size() as i64;
        if self.first_id < 0 || last >= size {
            return Err(bad(
                "first_id",
                format!(
                    "ids {}..={last} do not fit {:?}, which has ids 0..{size}",
                    self.first_id, self.dictionary
                ),
            ));
        }
        Ok(())
    }

    /// How many markers the board has.
    pub fn count(&self) -> usize {
        self.markers[0] as usize * self.markers[1] as usize
    }

    /// The sheet's width (x) and height (y), margins included.
    pub fn size(&self) -> [f64; 2] {
        let side = |n: u32| n as f64 * self.marker_length + (n as f64 + 1.0) * self.separation;
        [side(self.markers[0]), side(self.markers[1])]
    }

    /// The marker with `id`, as (column, row) from the top left.
    fn cell(&self, id: i32) -> Option<(u32, u32)> {
        let k = id.checked_sub(self.first_id)?;
        (k >= 0 && (k as usize) < self.count())
            .then(|| (k as u32 % self.markers[0], k as u32 / self.markers[0]))
    }

    /// The four corners of marker `id` in the board frame, in the detector's order (top left,
    /// top right, bottom right, bottom left of the printed marker); `None` for an id not on
    /// the board.
    pub fn corners(&self, id: i32) -> Option<[[f64; 3]; 4]> {
        let (col, row) = self.cell(id)?;
        let [w, h] = self.size();
        let pitch = self.marker_length + self.separation;
        let left = -w / 2.0 + self.separation + col as f64 * pitch;
        let top = h / 2.0 - self.separation - row as f64 * pitch;
        let (right, bottom) = (left + self.marker_length, top - self.marker_length);
        Some([
            [left, top, 0.0],
            [right, top, 0.0],
            [right, bottom, 0.0],
            [left, bottom, 0.0],
        ])
    }

    /// The scale [`BoardSpec::image`] draws at when asked for about `px_per_m`: the nearest at
    /// which a marker's bit is a whole number of pixels (the white gaps are rounded to whole
    /// pixels at it).
    pub fn pixels_per_metre(&self, px_per_m: f64) -> f64 {
        let cells = (self.dictionary.bits() + 2) as f64;
        let bit = (self.marker_length * px_per_m / cells).round().max(1.0);
        bit * cells / self.marker_length
    }

    /// Every marker corner of the board (id order, then corner order).
    pub fn all_corners(&self) -> Vec<[f64; 3]> {
        (0..self.count() as i32)
            .filter_map(|k| self.corners(self.first_id + k))
            .flatten()
            .collect()
    }

    /// The printed sheet as 8-bit gray, about `px_per_m` pixels a metre (rounded so a marker
    /// bit is a whole number of pixels: [`BoardSpec::pixels_per_metre`] says the scale used):
    /// width, height and the rows top to bottom.
    pub fn image(&self, px_per_m: f64) -> Result<(u32, u32, Vec<u8>), PerceptionError> {
        self.validate()?;
        let cells = self.dictionary.bits() + 2;
        let bit = ((self.marker_length * px_per_m) / cells as f64)
            .round()
            .max(1.0) as i32;
        let marker = bit * cells;
        // Metres to pixels at exactly this scale, so the corners stay where `corners` says.
        let scale = marker as f64 / self.marker_length;
        let gap = (self.separation * scale).round() as i32;
        let pitch = marker + gap;
        let width = self.markers[0] as i32 * pitch + gap;
        let height = self.markers[1] as i32 * pitch + gap;
        let mut sheet = Mat::new_rows_cols_with_default(height, width, CV_8UC1, Scalar::all(255.0))
            .at("board sheet")?;
        let dictionary = self.dictionary.get()?;
        for k in 0..self.count() as i32 {
            let (col, row) = (k % self.markers[0] as i32, k / self.markers[0] as i32);
            let mut img = Mat::default();
            aruco::draw_marker(&dictionary, self.first_id + k, marker, &mut img, 1)
                .at("draw marker")?;
            let rect = Rect::new(gap + col * pitch, gap + row * pitch, marker, marker);
            let mut roi = Mat::roi_mut(&mut sheet, rect).at("board cell")?;
            img.copy_to(&mut roi).at("place marker")?;
        }
        let bytes = sheet.data_bytes().at("board bytes")?.to_vec();
        Ok((width as u32, height as u32, bytes))
    }
}

impl BoardSpec {
    /// [`BoardSpec::image`] as PNG bytes (to print at 100 %).
    pub fn png(&self, px_per_m: f64) -> Result<Vec<u8>, PerceptionError> {
        let (w, h, gray) = self.image(px_per_m)?;
        let m = Mat::new_rows_cols_with_data(h as i32, w as i32, &gray).at("board image")?;
        let mut buf: opencv::core::Vector<u8> = opencv::core::Vector::new();
        opencv::imgcodecs::imencode(".png", &m, &mut buf, &opencv::core::Vector::new())
            .at("encode board png")?;
        Ok(buf.as_slice().to_vec())
    }
}

/// The board's marker corners found in one frame, each with its place on the board.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardView {
    /// Ids of the board's markers that were found, increasing.
    pub ids: Vec<i32>,
    /// Corner positions in the board frame (metres), four per id in `ids`.
    pub points: Vec<[f64; 3]>,
    /// Where each corner of `points` is in the image (pixels, u right, v down).
    pub pixels: Vec<[f64; 2]>,
}

/// Finds a [`BoardSpec`] in frames.
pub struct BoardDetector {
    spec: BoardSpec,
    markers: MarkerDetector,
}

impl BoardDetector {
    pub fn new(spec: BoardSpec) -> Result<BoardDetector, PerceptionError> {
        spec.validate()?;
        let mut markers = MarkerDetector::new(spec.dictionary, spec.marker_length)?;
        // Board markers are small in a wide view: search every frame at full size.
        markers.max_work_width = 0;
        markers.cell_sized_refinement = true;
        Ok(BoardDetector { spec, markers })
    }

    pub fn spec(&self) -> &BoardSpec {
        &self.spec
    }

    /// The board's corners in `frame`; markers of other ids (objects' markers) are ignored.
    /// Fewer than `min_markers` of the board's markers is an error that says how many were
    /// seen, in which camera.
    pub fn detect(&self, frame: &Frame, min_markers: usize) -> Result<BoardView, PerceptionError> {
        let mut view = BoardView {
            ids: Vec::new(),
            points: Vec::new(),
            pixels: Vec::new(),
        };
        for m in self.markers.detect(frame)? {
            let Some(corners) = self.spec.corners(m.id) else {
                continue;
            };
            view.ids.push(m.id);
            view.points.extend(corners);
            view.pixels.extend(m.corners.iter().map(|&(u, v)| [u, v]));
        }
        if view.ids.len() < min_markers.max(1) {
            return Err(PerceptionError::BoardNotSeen {
                camera: frame.frame_id.clone(),
                seen: view.ids.len(),
                needed: min_markers.max(1),
                of: self.spec.count(),
            });
        }
        Ok(view)
    }
}
