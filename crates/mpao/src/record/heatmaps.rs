//! The heat maps of an inspection: the labels' scores of all candidates as one mosaic (heights
//! down, arm configurations across), a scorer's map on the same scale above it with their
//! difference, the failure reasons as classes, each with its colour bar. With several grasps per
//! handle the maps show each candidate's best grasp, and each grasp has its own success map.

use super::common::*;
use crate::candidates::GridSpec;
use rerun::RecordingStream;
use rerun::components::Colormap;

/// The 40 maps side by side (heights down, arm configurations across, one-pixel gaps), one
/// value per candidate: (values, width, height).
pub(super) fn mosaic<T: Copy + Default>(
    g: &GridSpec,
    arms: usize,
    value: impl Fn(usize) -> T,
) -> (Vec<T>, usize, usize) {
    let (rows, cols, hs) = (g.rows, g.cols, g.heights.len());
    let (mh, mw) = (hs * (rows + 1) - 1, arms * (cols + 1) - 1);
    let mut m = vec![T::default(); mh * mw];
    for h in 0..hs {
        for a in 0..arms {
            for r in 0..rows {
                for c in 0..cols {
                    let (y, x) = (h * (rows + 1) + r, a * (cols + 1) + c);
                    m[y * mw + x] = value(g.index(arms, h, a, r, c));
                }
            }
        }
    }
    (m, mw, mh)
}

pub(super) fn log_heatmaps(rec: &RecordingStream, prefix: &str, ins: &Inspection) -> RecResult<()> {
    let e = |s: &str| format!("{prefix}{s}");
    let g = ins.grid;
    let (rows, cols, hs, arms) = (g.rows, g.cols, g.heights.len(), ins.arms);
    let scorer = ins.search.as_ref().and_then(|s| s.scores).map(unit_scores);
    let (_, mw, mh) = mosaic(g, arms, |_| 0u8);
    if let Some(n) = &scorer {
        let (m, w, h) = mosaic(g, arms, |i| n[i]);
        log_unit_map(rec, e("heatmaps/scorer"), &m, w, h)?;
        log_legend(rec, e("heatmaps/legend/unit"), mw, mh, Colormap::Viridis, [0.0, 1.0], &UNIT_TICKS)?;
    }
    let Some(grasps) = ins.label_grasps() else {
        return Ok(());
    };
    let best = |i: usize| ins.best_label(i);
    if let Some(n) = &scorer {
        // Where the ranking goes wrong: + a high score for an infeasible candidate (a wasted
        // try), − a low score for a feasible one (a plan found late).
        let (d, w, h) = mosaic(g, arms, |i| n[i] - if best(i).success { 1.0 } else { 0.0 });
        log_map(rec, e("heatmaps/difference"), &d, w, h, Colormap::CyanToYellow, [-1.0, 1.0])?;
        log_legend(rec, e("heatmaps/legend/signed"), mw, mh, Colormap::CyanToYellow, [-1.0, 1.0], &SIGNED_TICKS)?;
    }
    // 40 maps of 11 x 16, a tensor to browse, and mosaics (heights down, arm configurations
    // across, one-pixel gaps) for one view each.
    let mut tensor = Vec::with_capacity(hs * arms * rows * cols);
    for h in 0..hs {
        for a in 0..arms {
            let mut map = Vec::with_capacity(rows * cols);
            for r in 0..rows {
                for c in 0..cols {
                    let s = score(best(g.index(arms, h, a, r, c)));
                    map.push(s);
                    tensor.push(s);
                }
            }
            let bytes: Vec<u8> = map.iter().flat_map(|v| v.to_le_bytes()).collect();
            rec.log_static(
                e(&format!("heatmaps/maps/h{h}/arm{a}")),
                &rerun::DepthImage::from_data_type_and_bytes(
                    bytes,
                    [cols as u32, rows as u32],
                    rerun::ChannelDatatype::F32,
                )
                .with_colormap(rerun::components::Colormap::Viridis)
                .with_depth_range([0.0, 1.0]),
            )?;
        }
    }
    let data = rerun::TensorData::new(
        vec![(hs * arms) as u64, rows as u64, cols as u64],
        rerun::TensorBuffer::F32(tensor.into()),
    );
    rec.log_static(e("heatmaps/tensor"), &rerun::Tensor::new(data).with_dim_names(["height_x_arm", "row", "col"]))?;
    let (classes, _, _) = mosaic(g, arms, |i| reason_class(best(i)));
    let (success, _, _) = mosaic(g, arms, |i| score(best(i)));
    log_unit_map(rec, e("heatmaps/success"), &success, mw, mh)?;
    if grasps > 1 {
        let n = g.count(arms);
        for k in 0..grasps {
            let (m, _, _) = mosaic(g, arms, |i| score(&ins.labels[k * n + i]));
            log_unit_map(rec, e(&format!("heatmaps/grasps/{k}/success")), &m, mw, mh)?;
        }
    }
    log_legend(rec, e("heatmaps/legend/unit"), mw, mh, Colormap::Viridis, [0.0, 1.0], &UNIT_TICKS)?;
    let ctx: Vec<rerun::datatypes::ClassDescription> = REASON_CLASSES
        .iter()
        .enumerate()
        .map(|(i, (n, c))| (i as u16 + 1, class_name(*n), rerun::datatypes::Rgba32::from_rgb(c[0], c[1], c[2])).into())
        .chain(std::iter::once((0u16, "gap", rerun::datatypes::Rgba32::from_unmultiplied_rgba(0, 0, 0, 0)).into()))
        .collect();
    rec.log_static(e("heatmaps/reasons"), &rerun::AnnotationContext::new(ctx))?;
    rec.log_static(
        e("heatmaps/reasons"),
        &rerun::SegmentationImage::new(
            classes,
            rerun::datatypes::ImageFormat::segmentation([mw as u32, mh as u32], rerun::ChannelDatatype::U8),
        ),
    )?;
    // The classes' colours, named, in two rows under the mosaic.
    let per_row = REASON_CLASSES.len().div_ceil(2);
    let step = mw as f32 / per_row as f32;
    // Rows 8 pixels apart: a label's height where the mosaic fills its view's width.
    let at = |k: usize| [step * ((k % per_row) as f32 + 0.1), mh as f32 + 2.0 + 8.0 * (k / per_row) as f32];
    rec.log_static(
        e("heatmaps/legend/reasons"),
        &rerun::Points2D::new((0..REASON_CLASSES.len()).map(at))
            .with_radii([1.0])
            .with_colors(REASON_CLASSES.iter().map(|(_, c)| rerun::Color::from_rgb(c[0], c[1], c[2])))
            .with_labels(REASON_CLASSES.iter().map(|(n, _)| class_name(*n)))
            .with_show_labels(true),
    )?;
    log_margin(rec, e("heatmaps/legend/reasons_margin"), mh as f32 + 17.0)?;
    Ok(())
}

/// Tick labels of the shared score scale and of the difference's.
const UNIT_TICKS: [(f32, &str); 3] = [(0.0, "0: failed at once"), (0.5, "0.5"), (1.0, "1: feasible")];
const SIGNED_TICKS: [(f32, &str); 3] =
    [(-1.0, "−1: feasible, scored low"), (0.0, "0: agree"), (1.0, "+1: infeasible, scored high")];

/// A colour bar under a `w` × `h` mosaic: `range` through `cmap` across the mosaic's width,
/// with labelled ticks (a viewer has no colour bar for images; this one shares the map's 2D
/// space, so it is in every view that shows the map).
fn log_legend(
    rec: &RecordingStream,
    path: String,
    w: usize,
    h: usize,
    cmap: Colormap,
    range: [f32; 2],
    ticks: &[(f32, &str)],
) -> RecResult<()> {
    let n = w.max(2);
    let (lo, span) = (range[0], range[1] - range[0]);
    let ramp: Vec<f32> = (0..2 * n).map(|i| lo + span * (i % n) as f32 / (n - 1) as f32).collect();
    rec.log_static(path.clone(), &rerun::Transform3D::from_translation([0.0, h as f32 + 1.0, 0.0]))?;
    log_map(rec, format!("{path}/bar"), &ramp, n, 2, cmap, range)?;
    let x = |v: f32| (v - lo) / span * (n - 1) as f32 + 0.5;
    rec.log_static(
        format!("{path}/ticks"),
        &rerun::Points2D::new(ticks.iter().map(|(v, _)| [x(*v), 2.5]))
            .with_radii([0.5])
            .with_colors([rerun::Color::from_rgb(230, 230, 230)])
            .with_labels(ticks.iter().map(|(_, l)| *l))
            .with_show_labels(true),
    )?;
    log_margin(rec, format!("{path}/margin"), 9.0)
}

/// An invisible point `y` pixels down: the view's extent then holds the labels above it,
/// which the viewer draws below their points but leaves out of its bounds.
fn log_margin(rec: &RecordingStream, path: String, y: f32) -> RecResult<()> {
    rec.log_static(
        path,
        &rerun::Points2D::new([[0.0, y]])
            .with_radii([0.01])
            .with_colors([rerun::Color::from_unmultiplied_rgba(0, 0, 0, 0)]),
    )
}

/// A `w` × `h` map of values in [0, 1], Viridis-coloured: the one scale of the ground truth's
/// and every scorer's map.
fn log_unit_map(rec: &RecordingStream, path: String, values: &[f32], w: usize, h: usize) -> RecResult<()> {
    log_map(rec, path, values, w, h, Colormap::Viridis, [0.0, 1.0])
}

fn log_map(
    rec: &RecordingStream,
    path: String,
    values: &[f32],
    w: usize,
    h: usize,
    cmap: Colormap,
    range: [f32; 2],
) -> RecResult<()> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    rec.log_static(
        path,
        &rerun::DepthImage::from_data_type_and_bytes(bytes, [w as u32, h as u32], rerun::ChannelDatatype::F32)
            .with_colormap(cmap)
            .with_depth_range([range[0] as f64, range[1] as f64]),
    )
}
