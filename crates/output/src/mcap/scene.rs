//! `/muscle/scene`: the three-element muscle drawn for a 3D panel, as Foxglove's published
//! `foxglove.SceneUpdate` (the message types, protobuf encoding and descriptor of the
//! `foxglove` crate; the JSON form in [`super::scene_json`]).
//!
//! What is drawn, in the frame `muscle` (z up; the muscle hangs from its fixed origin
//! end at `z = 0` along `-z`, as the mass of an inertial protocol does under gravity):
//!
//! * a grey plate: the fixed end;
//! * the active element (AE) from `z = 0` to `z = -l_AE`, a red cylinder whose opacity
//!   follows the activation `q`;
//! * the parallel damper (PDE) beside it over the same length (Fig. 1: in parallel with
//!   the AE), a thinner grey-blue cylinder;
//! * the serial element (SE) from `z = -l_AE` to `z = -l_M = -(l_AE + l_SE)` (Eq. 1), a
//!   thin green cylinder;
//! * for an inertial protocol, the mass: a dark-blue cube hanging at `z = -l_M`;
//! * labels `AE`, `PDE`, `SE`, `mass` and the force `F_M` as text.
//!
//! Widths are fixed per file (a tenth of the first drawn `l_M`), so only lengths move.
//! The scene is sampled, not logged at the output rate: a viewer needs 100-200 frames per
//! second, not 10 kHz. Every [`stride`]-th output sample (from `k = 0`) is drawn, so
//! scene messages are at output times and at most [`SCENE_RATE`] per second; when the
//! output rate is lower, every sample is drawn.

use foxglove::schemas::{
    Color, CubePrimitive, CylinderPrimitive, Pose, Quaternion, SceneEntity, SceneUpdate, TextPrimitive, Timestamp,
    Vector3,
};
use sedof_core::problem::Sample;

/// Most scene messages per second of simulated time.
pub const SCENE_RATE: f64 = 200.0;

/// Topic of the scene channel.
pub(crate) const TOPIC: &str = "/muscle/scene";

/// Coordinate frame of every entity.
pub const FRAME: &str = "muscle";

/// Output samples per scene message at output rate `rate`: the smallest whole number that
/// keeps the scene at or below [`SCENE_RATE`] (1 when the output rate is lower).
pub fn stride(rate: f64) -> u64 {
    let r = rate / SCENE_RATE;
    // Also a NaN rate: one scene message per sample.
    if r.is_nan() || r <= 1.0 {
        return 1;
    }
    // 10 kHz / 200 Hz is 50, not 51 by a rounding error.
    let n = r.round();
    let whole = if (r - n).abs() <= 1e-9 * r { n } else { r.ceil() };
    whole.min(u64::MAX as f64) as u64
}

/// What one scene message shows: the sample's lengths, activation and force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    pub t: f64,
    pub l_ae: f64,
    pub l_se: f64,
    pub q: f64,
    pub f_m: f64,
    /// Draw the mass (inertial protocols).
    pub mass: bool,
    /// Diameter of the active element in m (fixed per file).
    pub width: f64,
}

impl Frame {
    /// The frame of sample `s`; `width` from the file's first frame ([`Frame::width_for`]).
    pub fn of(s: &Sample, mass: bool, width: f64) -> Self {
        let st = &s.state;
        Frame { t: st.t, l_ae: st.l_ae, l_se: st.l_se, q: st.q, f_m: st.f_m, mass, width }
    }

    /// The drawing width for a file whose first sample is `s`: a tenth of `l_M`.
    pub fn width_for(s: &Sample) -> f64 {
        let w = 0.1 * s.state.l_m.abs();
        if w.is_finite() && w > 0.0 {
            w
        } else {
            0.005
        }
    }
}

/// A finite number (a non-finite length or force is drawn as 0).
fn fin(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

/// A pose at `(x, y, z)` with the frame's orientation.
fn at(x: f64, y: f64, z: f64) -> Option<Pose> {
    Some(Pose { position: Some(Vector3 { x, y, z }), orientation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }) })
}

fn cylinder(x: f64, top: f64, bottom: f64, d: f64, c: Option<Color>) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: at(x, 0.0, 0.5 * (top + bottom)),
        size: Some(Vector3 { x: d, y: d, z: (top - bottom).abs() }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: c,
    }
}

fn label(text: String, x: f64, z: f64) -> TextPrimitive {
    TextPrimitive {
        pose: at(x, 0.0, z),
        billboard: true,
        font_size: 14.0,
        scale_invariant: true,
        color: color(1.0, 1.0, 1.0, 1.0),
        text,
    }
}

/// Simulation time as a message time stamp (from 0, like the log times).
fn stamp(t: f64) -> Timestamp {
    let ns = (fin(t) * 1e9).round().max(0.0) as u64;
    Timestamp::new((ns / 1_000_000_000).min(u64::from(u32::MAX)) as u32, (ns % 1_000_000_000) as u32)
}

/// The scene message of `f`: one entity `muscle` that replaces the previous one.
pub(crate) fn update(f: &Frame) -> SceneUpdate {
    let d = f.width;
    let (l_ae, l_se) = (fin(f.l_ae), fin(f.l_se));
    let l_m = l_ae + l_se;
    let q = fin(f.q).clamp(0.0, 1.0);
    let mut cubes = vec![CubePrimitive {
        pose: at(0.0, 0.0, 0.1 * d),
        size: Some(Vector3 { x: 4.0 * d, y: 2.0 * d, z: 0.2 * d }),
        color: color(0.6, 0.6, 0.6, 1.0),
    }];
    // Labels stand clear of the elements and of each other (seen in Lichtblick, AE and
    // PDE, the mass and its cube, F_M and the plate ran into each other): AE and SE to the
    // left, PDE to the right at another height, F_M above the plate, the mass beside it.
    let mut texts = vec![
        label("AE".into(), -2.5 * d, -0.35 * l_ae),
        label("PDE".into(), 3.0 * d, -0.65 * l_ae),
        label("SE".into(), -2.5 * d, -(l_ae + 0.5 * l_se)),
        label(format!("F_M = {:.4} N", fin(f.f_m)), 0.0, 2.0 * d),
    ];
    if f.mass {
        cubes.push(CubePrimitive {
            pose: at(0.0, 0.0, -l_m - 0.75 * d),
            size: Some(Vector3 { x: 1.5 * d, y: 1.5 * d, z: 1.5 * d }),
            color: color(0.15, 0.25, 0.75, 1.0),
        });
        texts.push(label("mass".into(), 2.5 * d, -l_m - 0.75 * d));
    }
    let entity = SceneEntity {
        timestamp: Some(stamp(f.t)),
        frame_id: FRAME.to_string(),
        id: "muscle".to_string(),
        lifetime: None,
        frame_locked: true,
        metadata: Vec::new(),
        arrows: Vec::new(),
        cubes,
        spheres: Vec::new(),
        cylinders: vec![
            cylinder(0.0, 0.0, -l_ae, d, color(0.85, 0.2, 0.2, 0.3 + 0.7 * q)),
            cylinder(1.2 * d, 0.0, -l_ae, 0.4 * d, color(0.45, 0.55, 0.75, 0.9)),
            cylinder(0.0, -l_ae, -l_m, 0.35 * d, color(0.2, 0.75, 0.3, 1.0)),
        ],
        lines: Vec::new(),
        triangles: Vec::new(),
        texts,
        models: Vec::new(),
    };
    SceneUpdate { deletions: Vec::new(), entities: vec![entity] }
}

/// Appends the protobuf message of `f`.
pub(crate) fn encode_protobuf(out: &mut Vec<u8>, f: &Frame) {
    // Encoding into a growing Vec cannot run out of room.
    let _ = foxglove::Encode::encode(&update(f), out);
}

/// The protobuf schema: the `foxglove` crate's `FileDescriptorSet` of `foxglove.SceneUpdate`.
pub(crate) fn protobuf_schema() -> (String, Vec<u8>) {
    match <SceneUpdate as foxglove::Encode>::get_schema() {
        Some(s) => (s.name, s.data.into_owned()),
        None => ("foxglove.SceneUpdate".to_string(), Vec::new()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(mass: bool) -> Frame {
        Frame { t: 1.25, l_ae: 0.04, l_se: 0.02, q: 0.5, f_m: 4.905, mass, width: 0.006 }
    }

    #[test]
    fn the_stride_keeps_the_scene_at_most_at_its_rate_and_never_skips_a_slow_output() {
        assert_eq!(stride(10_000.0), 50);
        assert_eq!(stride(1000.0), 5);
        assert_eq!(stride(300.0), 2);
        assert_eq!(stride(200.0), 1);
        assert_eq!(stride(50.0), 1);
        assert_eq!(stride(f64::NAN), 1);
        for rate in [150.0, 201.0, 333.0, 999.0, 4096.0, 10_000.0, 1e5] {
            let hz = rate / stride(rate) as f64;
            assert!(hz <= SCENE_RATE * (1.0 + 1e-12) && (hz > SCENE_RATE / 2.0 || rate < SCENE_RATE), "{rate}: {hz}");
        }
    }

    #[test]
    fn the_elements_follow_l_ae_and_l_se_along_the_muscle_axis() {
        let u = update(&frame(true));
        assert!(u.deletions.is_empty());
        let e = &u.entities[0];
        assert_eq!((e.frame_id.as_str(), e.id.as_str()), (FRAME, "muscle"));
        assert_eq!(e.timestamp.unwrap(), Timestamp::new(1, 250_000_000));
        let [ae, pde, se] = [0, 1, 2].map(|i| e.cylinders[i]);
        let span = |c: CylinderPrimitive| {
            let (z, h) = (c.pose.unwrap().position.unwrap().z, c.size.unwrap().z);
            (z + 0.5 * h, z - 0.5 * h)
        };
        let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-15 && (a.1 - b.1).abs() < 1e-15;
        assert!(close(span(ae), (0.0, -0.04)), "{:?}", span(ae));
        assert!(close(span(pde), (0.0, -0.04)));
        assert!(close(span(se), (-0.04, -0.06)), "{:?}", span(se));
        // The AE's opacity is its activation's.
        assert!((ae.color.unwrap().a - (0.3 + 0.7 * 0.5)).abs() < 1e-12);
        // The mass hangs below the SE's end; without it there is only the plate.
        let mass = e.cubes[1].pose.unwrap().position.unwrap().z + 0.5 * e.cubes[1].size.unwrap().z;
        assert!((mass + 0.06).abs() < 1e-15, "{mass}");
        assert_eq!(update(&frame(false)).entities[0].cubes.len(), 1);
        let texts: Vec<&str> = e.texts.iter().map(|t| t.text.as_str()).collect();
        assert_eq!(texts, ["AE", "PDE", "SE", "F_M = 4.9050 N", "mass"]);
        // Labels apart: at least two widths from each other, and from every element's box.
        let d = frame(true).width;
        let xz = |p: Option<Pose>| p.and_then(|p| p.position).map(|v| (v.x, v.z)).unwrap();
        let pos: Vec<(f64, f64)> = e.texts.iter().map(|t| xz(t.pose)).collect();
        for (i, a) in pos.iter().enumerate() {
            for b in &pos[i + 1..] {
                assert!((a.0 - b.0).hypot(a.1 - b.1) >= 2.0 * d, "{a:?} and {b:?}");
            }
        }
        let boxes = e
            .cylinders
            .iter()
            .map(|c| (xz(c.pose), c.size.unwrap()))
            .chain(e.cubes.iter().map(|c| (xz(c.pose), c.size.unwrap())));
        for ((x, z), size) in boxes {
            for p in &pos {
                let out_x = (p.0 - x).abs() > 0.5 * size.x + 0.5 * d;
                let out_z = (p.1 - z).abs() > 0.5 * size.z + 0.5 * d;
                assert!(out_x || out_z, "label at {p:?} on the element at ({x}, {z})");
            }
        }
    }

    #[test]
    fn the_protobuf_message_decodes_with_the_crates_schema_type() {
        let f = frame(true);
        let mut out = Vec::new();
        encode_protobuf(&mut out, &f);
        let back: SceneUpdate = prost::Message::decode(&out[..]).unwrap();
        assert_eq!(back, update(&f));
        let (name, schema) = protobuf_schema();
        assert_eq!(name, "foxglove.SceneUpdate");
        let set: prost_types::FileDescriptorSet = prost::Message::decode(&schema[..]).unwrap();
        let has = set
            .file
            .iter()
            .any(|fd| fd.package() == "foxglove" && fd.message_type.iter().any(|m| m.name() == "SceneUpdate"));
        assert!(has, "the descriptor set defines foxglove.SceneUpdate");
    }
}
