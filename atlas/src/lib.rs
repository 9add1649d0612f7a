//! kiln-atlas: texture atlas generation — chart segmentation, parameterization and packing.
//!
//! Positions and triangle indices in, a new vertex list with UVs out (like xatlas): each output
//! vertex refers (`xref`) to the input vertex it copies, and is split along chart boundaries.
//! Duplicate input vertices (bit-identical position, normal and UV) that meet inside a chart
//! become one output vertex, referring to the first of them.
//! Pipeline: [`topology`] (welding, manifold adjacency) → [`segment`] (region growing) →
//! [`param`] (planar projection or LSCM, validated; invalid charts are split) → [`merge`]
//! (neighbours merged while a stretch bound holds) → [`strips`] (charts too long or too empty for
//! the square cut) → [`orient`] (minimum-area box; a dominant chart: shortest longer side) → [`pack`] (rasterized first-fit with true rotations and padding) →
//! [`stats`]. With `repack`, the input's UV islands are the charts ([`islands`]).
//!
//! Conventions: UVs out are in the glTF convention (u right, v down, (0,0) the top-left corner of
//! the first texel) on a square atlas of exactly `resolution` texels with one texel density along
//! u and v; front faces (counter-clockwise in 3D) are counter-clockwise in (u, 1 − v), i.e. no
//! chart is mirrored. Every input face is kept and gets three output vertices' worth of UVs, never a
//! NaN. The output is deterministic and independent of the rayon thread count.

// Index loops mirror the formulas of the papers; `!(x > 0.0)` deliberately also catches NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod chart;
pub mod islands;
pub mod lscm;
pub mod merge;
pub mod orient;
pub mod pack;
pub mod padding;
pub mod param;
pub mod preview;
pub mod segment;
pub mod sparse;
pub mod stats;
pub mod strips;
pub mod topology;
pub mod validate;

pub use param::ChartKind;
pub use segment::ChartOptions;
pub use stats::Stretch;

use glam::DVec2;
use rayon::prelude::*;
use std::collections::HashMap;
use std::time::Instant;
use topology::{Topology, NONE};

/// The mesh to atlas. Indices refer to `positions`; `normals` and `uvs` (optional, per vertex)
/// only steer segmentation (hard edges and UV seams), except `uvs` with `repack`.
#[derive(Clone, Copy)]
pub struct AtlasInput<'a> {
    /// Vertex positions.
    pub positions: &'a [[f32; 3]],
    /// Triangles.
    pub indices: &'a [[u32; 3]],
    /// Optional vertex normals.
    pub normals: Option<&'a [[f32; 3]]>,
    /// Optional existing UVs (glTF convention).
    pub uvs: Option<&'a [[f32; 2]]>,
}

/// Options of [`generate`].
#[derive(Clone, Debug)]
pub struct AtlasOptions {
    /// Atlas side in texels.
    pub resolution: u32,
    /// Minimum distance in texels between charts and from charts to the atlas border.
    pub padding: u32,
    /// Texel density (texels per input unit); None = the largest density at which all fits.
    pub texels_per_unit: Option<f64>,
    /// Align charts to 4×4 texel blocks (no BC block holds two charts); `resolution % 4 == 0`.
    pub block_align: bool,
    /// Keep the input UV islands as charts and only rescale, rotate and pack them.
    pub repack: bool,
    /// Segmentation knobs.
    pub charts: ChartOptions,
}

impl Default for AtlasOptions {
    fn default() -> Self {
        AtlasOptions {
            resolution: 1024,
            padding: 4,
            texels_per_unit: None,
            block_align: false,
            repack: false,
            charts: ChartOptions::default(),
        }
    }
}

/// Errors of [`generate`].
#[derive(Debug, thiserror::Error)]
pub enum AtlasError {
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but there are only {count} vertices")]
    IndexOutOfRange {
        /// Face number.
        face: usize,
        /// The bad index.
        index: u32,
        /// Vertex count.
        count: usize,
    },
    /// A position is NaN or infinite.
    #[error("vertex {0} has a non-finite position")]
    NonFinitePosition(usize),
    /// The mesh has no triangles.
    #[error("the mesh has no triangles")]
    Empty,
    /// An option is out of range.
    #[error("{0}")]
    InvalidOption(String),
    /// `repack` without input UVs.
    #[error("--repack needs UVs in the input mesh (TEXCOORD_0 or vt), and this mesh has none")]
    NoInputUvs,
    /// The charts do not fit into the atlas.
    #[error(
        "{charts} charts do not fit into a {resolution}x{resolution} atlas with padding {padding}{hint}"
    )]
    DoesNotFit {
        /// Chart count.
        charts: usize,
        /// Atlas side.
        resolution: u32,
        /// Padding.
        padding: u32,
        /// What to change.
        hint: String,
    },
}

/// One output vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtlasVertex {
    /// The input vertex this one copies.
    pub xref: u32,
    /// UV in the glTF convention, inside [0, 1]².
    pub uv: [f32; 2],
    /// Chart index.
    pub chart: u32,
}

/// One chart of the result.
#[derive(Clone, Debug)]
pub struct ChartInfo {
    /// Faces in the chart.
    pub faces: u32,
    /// How it was flattened.
    pub kind: ChartKind,
    /// Quarter turns applied by the packer (counter-clockwise, on top of the box alignment).
    pub quarter_turns: u8,
    /// Texel rectangle `[x0, y0, x1, y1]` (glTF orientation, y down) enclosing the chart.
    pub rect: [f32; 4],
}

/// What was repaired or worked around.
#[derive(Clone, Copy, Debug, Default)]
pub struct Repairs {
    /// Zero-area faces, each charted on its own (mapped to a segment).
    pub degenerate_faces: usize,
    /// Non-manifold edges (3+ faces): treated as chart boundaries.
    pub non_manifold_edges: usize,
    /// Edges between faces of opposite winding: treated as chart boundaries.
    pub inconsistent_edges: usize,
    /// Charts split because their flattening flipped or overlapped.
    pub chart_splits: usize,
    /// Charts split because they were not topological disks (holes, handles, several pieces).
    pub non_disk_splits: usize,
    /// Charts split because their packed f32 UVs overlapped although their flattening did not
    /// (triangles that only touched, crossing once rotated, scaled and rounded).
    pub rounding_splits: usize,
    /// Nearly flat charts whose LSCM failed and that were projected instead.
    pub ortho_fallbacks: usize,
    /// LSCM maps rejected for a flipped or squashed triangle (each led to an ortho or a split).
    pub rejected_flipped: usize,
    /// LSCM maps rejected for overlapping triangles (each led to an ortho or a split).
    pub rejected_overlapping: usize,
}

impl Repairs {
    /// Adds what flattening some charts counted.
    fn add(&mut self, c: &param::FlattenCounters) {
        self.chart_splits += c.splits;
        self.non_disk_splits += c.non_disk_splits;
        self.ortho_fallbacks += c.ortho_fallbacks;
        self.rejected_flipped += c.flipped;
        self.rejected_overlapping += c.overlapping;
    }
}

/// Wall time per phase, seconds.
#[derive(Clone, Copy, Debug, Default)]
pub struct Timings {
    /// Welding and adjacency.
    pub topology_s: f64,
    /// Segmentation (or island extraction with repack).
    pub segment_s: f64,
    /// Parameterization and validation.
    pub parameterize_s: f64,
    /// Packing (including the density search).
    pub pack_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// Quality figures of the result.
#[derive(Clone, Debug, Default)]
pub struct AtlasStats {
    /// Number of charts.
    pub charts: usize,
    /// Charts per kind: planar, ortho, conformal, input, degenerate.
    pub chart_kinds: [usize; 5],
    /// Sum of UV triangle areas over the unit square (= covered fraction, there being no overlaps).
    pub utilization: f64,
    /// Area-weighted L2 and worst L∞ stretch (Sander et al. 2001), normalised to 1 for isometry.
    pub stretch: Stretch,
    /// Overlapping triangle pairs within charts, measured on the final f32 UVs (0 unless the input
    /// islands of a repack overlap).
    pub overlapping_pairs: usize,
    /// Triangles wound against their chart's majority, measured on the final f32 UVs.
    pub flipped_triangles: usize,
    /// Charts wound clockwise (only input islands of a repack can be).
    pub mirrored_charts: usize,
    /// 3D length of the UV-seam edges over that of all mesh edges ([`stats::seam_ratio`]).
    pub seam_ratio: f64,
    /// Vertices of the input mesh.
    pub input_vertices: usize,
    /// Vertices of the output mesh (the input's split along seams, duplicates joined).
    pub output_vertices: usize,
    /// Repairs.
    pub repairs: Repairs,
    /// Chart pairs merged after flattening ([`merge`]).
    pub merged_charts: usize,
    /// Cuts across long or thin charts ([`strips`]).
    pub strip_cuts: usize,
    /// Timings.
    pub timings: Timings,
}

/// The atlas.
#[derive(Clone, Debug)]
pub struct Atlas {
    /// Output vertices.
    pub vertices: Vec<AtlasVertex>,
    /// Output triangles, in input face order.
    pub indices: Vec<[u32; 3]>,
    /// Charts.
    pub charts: Vec<ChartInfo>,
    /// Atlas side in texels.
    pub resolution: u32,
    /// Texel density used (texels per input unit).
    pub texels_per_unit: f64,
    /// Statistics.
    pub stats: AtlasStats,
}

fn check_input(input: &AtlasInput, options: &AtlasOptions) -> Result<(), AtlasError> {
    if input.indices.is_empty() {
        return Err(AtlasError::Empty);
    }
    let count = input.positions.len();
    for (face, f) in input.indices.iter().enumerate() {
        for &index in f {
            if index as usize >= count {
                return Err(AtlasError::IndexOutOfRange { face, index, count });
            }
        }
    }
    if let Some(i) = input.positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(AtlasError::NonFinitePosition(i));
    }
    for (name, len) in [("normals", input.normals.map(|n| n.len())), ("uvs", input.uvs.map(|u| u.len()))] {
        if let Some(len) = len {
            if len != count {
                return Err(AtlasError::InvalidOption(format!(
                    "{name} has {len} entries for {count} vertices"
                )));
            }
        }
    }
    let r = options.resolution;
    if !(4..=32768).contains(&r) {
        return Err(AtlasError::InvalidOption(format!("resolution {r} is outside 4..=32768")));
    }
    if options.block_align && !r.is_multiple_of(4) {
        return Err(AtlasError::InvalidOption(format!(
            "--block-align needs a resolution divisible by 4, not {r}"
        )));
    }
    if 2 * options.padding + 1 >= r {
        return Err(AtlasError::InvalidOption(format!(
            "padding {} leaves no room in {r} texels",
            options.padding
        )));
    }
    if let Some(t) = options.texels_per_unit {
        if !(t.is_finite() && t > 0.0) {
            return Err(AtlasError::InvalidOption(format!("texels per unit must be positive, not {t}")));
        }
    }
    Ok(())
}

/// Builds the atlas.
pub fn generate(input: &AtlasInput, options: &AtlasOptions) -> Result<Atlas, AtlasError> {
    let start = Instant::now();
    check_input(input, options)?;
    let mut timings = Timings::default();
    let (topo, weld) = Topology::build(input.positions, input.indices, input.normals, input.uvs);
    let first_twin = first_twins(input, &weld);
    timings.topology_s = start.elapsed().as_secs_f64();
    let mut repairs = Repairs {
        degenerate_faces: topo.degenerate.iter().filter(|&&d| d).count(),
        non_manifold_edges: topo.non_manifold_edges,
        inconsistent_edges: topo.inconsistent_edges,
        ..Repairs::default()
    };

    // Charts, flattened (input length units, v up).
    let t = Instant::now();
    let (mut merged_charts, mut strip_cuts) = (0, 0);
    let flat: Vec<param::FlatChart> = if options.repack {
        let uvs = input.uvs.ok_or(AtlasError::NoInputUvs)?;
        let charts = islands::input_islands(&topo, input.indices, uvs);
        timings.segment_s = t.elapsed().as_secs_f64();
        charts
    } else {
        let seg = segment::segment(&topo, &options.charts);
        let mut members: Vec<Vec<u32>> = vec![Vec::new(); seg.count];
        for (f, &c) in seg.chart_of.iter().enumerate() {
            if c != NONE {
                members[c as usize].push(f as u32);
            }
        }
        timings.segment_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let results: Vec<(Vec<param::FlatChart>, param::FlattenCounters)> = members
            .into_par_iter()
            .map(|faces| {
                let mut counters = param::FlattenCounters::default();
                let charts = param::flatten(&topo, faces, &mut counters);
                (charts, counters)
            })
            .collect();
        let mut flat = Vec::new();
        for (charts, counters) in results {
            repairs.add(&counters);
            flat.extend(charts);
        }
        let mesh_area: f64 = topo.areas.iter().sum();
        let max_side = (mesh_area / LARGE_CHART_FILL).sqrt() * MAX_CHART_SIDE;
        if options.charts.merge_max_l2 > 0.0 {
            let limits = merge::MergeLimits {
                max_l2: options.charts.merge_max_l2,
                max_linf: options.charts.max_stretch,
                min_fill: options.charts.merge_min_fill,
                stretch_per_seam: options.charts.stretch_per_seam,
                max_atlas_l2: options.charts.merge_atlas_l2,
                max_side,
                dominant_area: DOMINANT_CHART_AREA * mesh_area,
                max_rounds: 64,
            };
            let mut counters = param::FlattenCounters::default();
            let (merged, count) = merge::merge_charts(&topo, flat, &limits, &mut counters);
            flat = merged;
            merged_charts = count;
        }
        let limits = strips::StripLimits {
            max_side,
            min_fill: STRIP_MIN_FILL,
            min_area: STRIP_MIN_AREA * mesh_area,
            dominant_area: DOMINANT_CHART_AREA * mesh_area,
        };
        let (cut, count) = strips::split_strips(&topo, flat, &limits);
        flat = cut;
        strip_cuts = count;
        for f in 0..topo.face_count() {
            if topo.degenerate[f] {
                flat.push(param::degenerate_chart(&topo, f as u32));
            }
        }
        timings.parameterize_s = t.elapsed().as_secs_f64();
        flat
    };

    // Orient and pack; then measure the f32 UVs as written. A flattening checked in f64 can have
    // triangles that only touch (a fan closing to 360° round a boundary vertex) and cross once
    // rotated, scaled and rounded to f32: such a chart is split and everything packed again.
    let mut flat = flat;
    let (mut atlas, mut st) = loop {
        let t = Instant::now();
        let atlas = assemble(input, options, &flat, &first_twin)?;
        timings.pack_s += t.elapsed().as_secs_f64();
        let (st, overlapping) = stats::measure_charts(&atlas, input.positions);
        if overlapping.is_empty() || options.repack {
            break (atlas, st);
        }
        let t = Instant::now();
        let mut counters = param::FlattenCounters::default();
        let mut kept = Vec::with_capacity(flat.len() + overlapping.len());
        let mut redo = Vec::new();
        for (i, c) in flat.into_iter().enumerate() {
            if c.faces.len() > 1 && overlapping.binary_search(&i).is_ok() {
                redo.push(c);
            } else {
                kept.push(c);
            }
        }
        if redo.is_empty() {
            break (atlas, st);
        }
        for c in redo {
            repairs.rounding_splits += 1;
            let (a, b) = chart::ChartMesh::build(&topo, c.faces).split();
            kept.extend(param::flatten(&topo, a, &mut counters));
            kept.extend(param::flatten(&topo, b, &mut counters));
        }
        repairs.add(&counters);
        flat = kept;
        timings.parameterize_s += t.elapsed().as_secs_f64();
    };
    st.repairs = repairs;
    st.merged_charts = merged_charts;
    st.strip_cuts = strip_cuts;
    for c in &atlas.charts {
        let k = match c.kind {
            ChartKind::Planar => 0,
            ChartKind::Ortho => 1,
            ChartKind::Conformal => 2,
            ChartKind::Input => 3,
            ChartKind::Degenerate => 4,
        };
        st.chart_kinds[k] += 1;
    }
    timings.total_s = start.elapsed().as_secs_f64();
    st.timings = timings;
    atlas.stats = st;
    Ok(atlas)
}

/// For every input vertex, the first input vertex identical to it: same welded position and
/// bit-identical normal and UV where those are given. Such duplicates are interchangeable, so
/// one output vertex serves them all where they meet inside a chart.
fn first_twins(input: &AtlasInput, weld: &[u32]) -> Vec<u32> {
    let mut first: HashMap<(u32, [u32; 3], [u32; 2]), u32> = HashMap::with_capacity(weld.len());
    (0..weld.len())
        .map(|i| {
            let n = input.normals.map_or([0; 3], |n| n[i].map(f32::to_bits));
            let uv = input.uvs.map_or([0; 2], |u| u[i].map(f32::to_bits));
            *first.entry((weld[i], n, uv)).or_insert(i as u32)
        })
        .collect()
}

/// The fill assumed to estimate the atlas side (in chart units) from the charts' total area.
const LARGE_CHART_FILL: f64 = 0.7;

/// A chart holding at least this fraction of the total chart area sets the density by itself, so
/// it is turned to the box with the shortest longer side rather than the smallest area.
const DOMINANT_CHART_AREA: f64 = 0.5;

/// No chart is merged (or left by segmentation) with a longer side above this fraction of the
/// estimated atlas side: a long strip bounds the density of everything else.
const MAX_CHART_SIDE: f64 = 0.6;

/// Charts of at least [`STRIP_MIN_AREA`] of the mesh area that fill less than this of their
/// minimum-area box (an L, an arc, a ring cut open) are cut ([`strips`]).
const STRIP_MIN_FILL: f64 = 0.5;

/// See [`STRIP_MIN_FILL`].
const STRIP_MIN_AREA: f64 = 0.01;

/// Orients every chart to its minimum-area box, packs the charts and writes the output mesh
/// (statistics left empty).
fn assemble(
    input: &AtlasInput,
    options: &AtlasOptions,
    flat: &[param::FlatChart],
    first_twin: &[u32],
) -> Result<Atlas, AtlasError> {
    let chart_area = |c: &param::FlatChart| {
        c.tris
            .iter()
            .map(|t| {
                0.5 * validate::signed_area2(c.uv[t[0] as usize], c.uv[t[1] as usize], c.uv[t[2] as usize])
                    .abs()
            })
            .sum::<f64>()
    };
    let total_area: f64 = flat.iter().map(chart_area).sum();
    // Turn every chart to its minimum-area box (degenerate charts already lie on an axis), except
    // a dominant chart: its longer side bounds the density, so it gets the box whose longer side
    // is shortest (for smaller charts the smaller box packs better).
    let pack_charts: Vec<pack::PackChart> = flat
        .par_iter()
        .map(|c| {
            let angle = if c.kind == ChartKind::Degenerate {
                0.0
            } else {
                if chart_area(c) >= DOMINANT_CHART_AREA * total_area {
                    orient::min_side_rotation(&c.uv)
                } else {
                    orient::min_area_rotation(&c.uv)
                }
            };
            let (s, co) = angle.sin_cos();
            let rot = |p: DVec2| DVec2::new(co * p.x - s * p.y, s * p.x + co * p.y);
            let triangles = c
                .tris
                .iter()
                .map(|t| [rot(c.uv[t[0] as usize]), rot(c.uv[t[1] as usize]), rot(c.uv[t[2] as usize])])
                .collect();
            pack::PackChart { triangles }
        })
        .collect();
    let params = pack::PackParams {
        resolution: options.resolution,
        padding: options.padding,
        cell: if options.block_align { 4 } else { 1 },
    };
    let does_not_fit = |hint: &str| AtlasError::DoesNotFit {
        charts: flat.len(),
        resolution: options.resolution,
        padding: options.padding,
        hint: hint.to_string(),
    };
    let (tpu, placements) = match options.texels_per_unit {
        Some(tpu) => {
            let p = pack::pack_at(&pack_charts, tpu, &params).ok_or_else(|| {
                does_not_fit(&format!(" at {tpu} texels per unit; lower --texels-per-unit"))
            })?;
            (tpu, p)
        }
        None => pack::pack_search(&pack_charts, total_area, &params)
            .ok_or_else(|| does_not_fit("; raise --resolution or lower --padding"))?,
    };

    // Output vertices: one per (chart, chart vertex, input vertex).
    let r = options.resolution as f64;
    let mut vertices = Vec::new();
    let mut indices = vec![[0u32; 3]; input.indices.len()];
    let mut charts = Vec::with_capacity(flat.len());
    for (ci, (c, (pc, pl))) in flat.iter().zip(pack_charts.iter().zip(&placements)).enumerate() {
        let mut map: HashMap<(u32, u32), u32> = HashMap::new();
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for (ti, (&face, tri)) in c.faces.iter().zip(&c.tris).enumerate() {
            for k in 0..3 {
                let xref = first_twin[input.indices[face as usize][k] as usize];
                let id = *map.entry((tri[k], xref)).or_insert_with(|| {
                    let p = pack::rotate(pc.triangles[ti][k], pl.quarter_turns) * tpu - pl.min + pl.offset;
                    lo = lo.min(p);
                    hi = hi.max(p);
                    let u = (p.x / r).clamp(0.0, 1.0);
                    let v = (1.0 - p.y / r).clamp(0.0, 1.0);
                    vertices.push(AtlasVertex { xref, uv: [u as f32, v as f32], chart: ci as u32 });
                    (vertices.len() - 1) as u32
                });
                indices[face as usize][k] = id;
            }
        }
        charts.push(ChartInfo {
            faces: c.faces.len() as u32,
            kind: c.kind,
            quarter_turns: pl.quarter_turns,
            rect: [lo.x as f32, (r - hi.y) as f32, hi.x as f32, (r - lo.y) as f32],
        });
    }
    Ok(Atlas {
        vertices,
        indices,
        charts,
        resolution: options.resolution,
        texels_per_unit: tpu,
        stats: AtlasStats::default(),
    })
}
