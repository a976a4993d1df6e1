//! Drawing over a frame for people to look at (calibration checks): polylines, points and
//! text, encoded as PNG.

use opencv::core::{Mat, MatTraitConst, Point, Scalar, Size, Vector};
use opencv::imgcodecs;
use opencv::imgproc;
use teamtree_hal::Frame;

use crate::error::Stage;
use crate::image::{bgr_to_color, frame_to_bgr};
use crate::{BlobObservation, HandDetection, MarkerPose, PerceptionError};

/// What to draw, in pixels; colours RGB.
#[derive(Debug, Clone, Default)]
pub struct Overlay {
    pub lines: Vec<(Vec<[f64; 2]>, bool, [u8; 3])>,
    pub points: Vec<([f64; 2], [u8; 3])>,
    pub text: Vec<String>,
}

/// Frames narrower than this are enlarged (by a whole factor) before drawing, so text reads.
const MIN_WIDTH: u32 = 640;

fn px(p: &[f64; 2], scale: f64) -> Point {
    // Pixel centres are at integers: (u + 0.5) * scale - 0.5 in the enlarged image.
    Point::new(
        ((p[0] + 0.5) * scale - 0.5).round() as i32,
        ((p[1] + 0.5) * scale - 0.5).round() as i32,
    )
}

fn bgr(c: [u8; 3]) -> Scalar {
    Scalar::new(c[2] as f64, c[1] as f64, c[0] as f64, 0.0)
}

/// The frame with `overlay` drawn on it, as PNG bytes. Lines are drawn through points in
/// order (closed when their flag says), points as small circles, text top left. A frame
/// narrower than 640 pixels is enlarged by a whole factor first.
pub fn overlay_png(frame: &Frame, overlay: &Overlay) -> Result<Vec<u8>, PerceptionError> {
    let small = frame_to_bgr(frame)?;
    let factor = (MIN_WIDTH / frame.color.width.max(1)).max(1) as i32;
    let scale = factor as f64;
    let mut img = Mat::default();
    imgproc::resize(
        &small,
        &mut img,
        Size::new(small.cols() * factor, small.rows() * factor),
        0.0,
        0.0,
        imgproc::INTER_NEAREST,
    )
    .at("enlarge")?;
    for (pts, closed, colour) in &overlay.lines {
        let v: Vector<Point> = pts.iter().map(|p| px(p, scale)).collect();
        let all: Vector<Vector<Point>> = Vector::from_iter([v]);
        imgproc::polylines(
            &mut img,
            &all,
            *closed,
            bgr(*colour),
            1,
            imgproc::LINE_AA,
            0,
        )
        .at("draw lines")?;
    }
    for (p, colour) in &overlay.points {
        imgproc::circle(
            &mut img,
            px(p, scale),
            3,
            bgr(*colour),
            1,
            imgproc::LINE_AA,
            0,
        )
        .at("draw points")?;
    }
    for (i, t) in overlay.text.iter().enumerate() {
        let at = Point::new(6, 18 + 18 * i as i32);
        for (colour, thickness) in [([0, 0, 0], 3), ([255, 255, 255], 1)] {
            imgproc::put_text(
                &mut img,
                t,
                at,
                imgproc::FONT_HERSHEY_PLAIN,
                1.2,
                bgr(colour),
                thickness,
                imgproc::LINE_AA,
                false,
            )
            .at("draw text")?;
        }
    }
    let mut buf: Vector<u8> = Vector::new();
    imgcodecs::imencode(".png", &img, &mut buf, &Vector::new()).at("encode png")?;
    Ok(buf.as_slice().to_vec())
}

/// A PNG (as [`overlay_png`] writes it) read back into an image (BGR), to check what was drawn.
pub fn decode_png(png: &[u8]) -> Result<teamtree_hal::ColorImage, PerceptionError> {
    let buf: Vector<u8> = Vector::from_slice(png);
    let img = imgcodecs::imdecode(&buf, imgcodecs::IMREAD_COLOR).at("decode png")?;
    if img.empty() {
        return Err(PerceptionError::BadConfig {
            field: "png".into(),
            reason: format!("{} bytes that are not an image", png.len()),
        });
    }
    bgr_to_color(&img)
}

/// Colours of what perception found, on a picture (RGB): the hand's box and centre, a
/// coloured object's centroid, an ArUco marker's outline. None of them is an object's colour.
pub const HAND_BOX: [u8; 3] = [255, 0, 255];
pub const HAND_CENTRE: [u8; 3] = [0, 255, 255];
pub const BLOB_CENTRE: [u8; 3] = [0, 255, 0];
pub const MARKER_OUTLINE: [u8; 3] = [255, 128, 0];

/// What a camera's look found, drawn for a person (the live view's camera picture): the
/// hand's box and centre, each seen object's blob centroid, each marker's outline, and a
/// line of text per finding under `title`.
pub fn sightings_overlay(
    title: &str,
    hand: Option<&HandDetection>,
    blobs: &[BlobObservation],
    markers: &[(MarkerPose, Option<String>)],
) -> Overlay {
    let mut o = Overlay {
        text: vec![title.to_string()],
        ..Overlay::default()
    };
    match hand {
        Some(h) => {
            let (x, y, w, hgt) = h.bbox;
            let (x0, y0, x1, y1) = (x as f64, y as f64, (x + w) as f64, (y + hgt) as f64);
            o.lines
                .push((vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]], true, HAND_BOX));
            o.points.push(([h.pixel.0, h.pixel.1], HAND_CENTRE));
            o.text.push(format!(
                "hand at ({:.0}, {:.0}) px, {:.0} px^2",
                h.pixel.0, h.pixel.1, h.area_px
            ));
        }
        None => o.text.push("no hand".into()),
    }
    for b in blobs {
        if let Some((u, v)) = b.pixel {
            o.points.push(([u, v], BLOB_CENTRE));
            o.text.push(format!("{} at ({u:.0}, {v:.0}) px", b.object));
        }
    }
    for (m, object) in markers {
        let outline = m.corners.iter().map(|(u, v)| [*u, *v]).collect();
        o.lines.push((outline, true, MARKER_OUTLINE));
        o.text.push(match object {
            Some(name) => format!("{name}: marker {}", m.id),
            None => format!("marker {}", m.id),
        });
    }
    o
}
