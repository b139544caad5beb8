//! Points come in (SPEC §1, §6, §15): [`Cloud`], the scored object, and everything that
//! makes one — the file formats ([`formats`]: read and written), loading with units and
//! normals, surface sampling of meshes, k-NN normals, neighbours by cells ([`cells`]), the
//! centre of mass, the convex hull (a cloud's volume and mass), the generated test objects,
//! the simulated depth camera ([`scan`]), and a scene's support plane and objects
//! ([`segment`], [`plane`]).

pub mod cells;
mod centroid;
pub mod formats;
pub mod generate;
pub mod hull;
mod load;
mod normals;
pub mod plane;
mod sample;
pub mod scan;
pub mod segment;

use glam::Vec3;

pub use centroid::ComSource;
pub use formats::{
    encode, encode_labelled, encode_mesh, encode_view, is_mesh_format, is_readable, read_bytes,
    read_raw, CloudFormat, Encoding, PcdData, RawCloud,
};
pub use load::{from_raw, load, load_mesh, load_obstacles, LoadOptions, Mesh, NormalsMode, Units};
pub use normals::{
    estimate_normals, median_spacing, median_spacing_in, neighbour_distances, Orientation,
};
pub use sample::sample_surface;

/// Where a cloud's normals came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum NormalsSource {
    /// The file's per-vertex normals.
    File,
    /// The mesh's faces, by their winding (sampled points, STL vertices).
    Faces,
    /// k-NN PCA estimation (SPEC §6).
    Estimated,
}

/// The object to be grasped: points with unit outward normals, its centre of mass and radius.
#[derive(Clone, Debug)]
pub struct Cloud {
    /// Positions in metres.
    pub points: Vec<Vec3>,
    /// Unit normals, one per point; empty while [`pending_normals`](Cloud::pending_normals)
    /// says they are still to be estimated.
    pub normals: Vec<Vec3>,
    /// How many triangles the input mesh had (0 for a plain point cloud).
    pub face_count: usize,
    /// Centre of mass `c_m`.
    pub com: Vec3,
    /// How `com` was found.
    pub com_source: ComSource,
    /// The volume of a closed mesh input (m³), for the object's mass (SPEC §16).
    pub volume: Option<f64>,
    /// `R_max = max |p − c_m|`.
    pub r_max: f32,
    /// Where the normals came from.
    pub normals_source: NormalsSource,
    /// File normals that were zero or not finite and were replaced by estimated ones.
    pub bad_normals: usize,
    /// Seconds spent on normals (estimation or checking the file's).
    pub normals_seconds: f64,
    /// Notices for the user (millimetre-sized extents, replaced normals, …).
    pub warnings: Vec<String>,
    /// The sensor position the file records (metres), for `--camera file`.
    pub viewpoint: Option<Vec3>,
    /// The file's per-point labels (SPEC §15's `label`: 0 the plane, k > 0 object k), for
    /// the points as read (not for sampled ones).
    pub labels: Option<Vec<i64>>,
    /// How the normals will be estimated when asked for, for a cloud read with
    /// [`LoadOptions::defer_normals`] (`normals` is empty until then); `None` when they are
    /// there.
    pub pending_normals: Option<PendingNormals>,
}

/// Normals not estimated yet (SPEC §6): the neighbours and the orientation they will have.
#[derive(Clone, Copy, Debug)]
pub struct PendingNormals {
    /// Neighbours used, the point included.
    pub knn: usize,
    /// How each is turned.
    pub orientation: Orientation,
}

impl Cloud {
    /// The axis-aligned extents `(min, max)` of the points.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        bounds(&self.points)
    }

    /// The normals at the points `idx`: the cloud's own, or, while they are pending,
    /// estimated now from the neighbours among all its points, the same bit for bit as
    /// [`fill_normals`](Cloud::fill_normals) gives them there.
    pub fn normals_at(&self, idx: &[usize]) -> Vec<Vec3> {
        match self.pending_normals {
            Some(p) => estimate_normals(&self.points, idx, p.knn, p.orientation),
            None => idx.iter().map(|&i| self.normals[i]).collect(),
        }
    }

    /// Every point's normal: the cloud's own, or estimated now while they are pending.
    pub fn all_normals(&self) -> std::borrow::Cow<'_, [Vec3]> {
        match self.pending_normals {
            Some(_) => {
                let all: Vec<usize> = (0..self.points.len()).collect();
                self.normals_at(&all).into()
            }
            None => self.normals.as_slice().into(),
        }
    }

    /// Estimates the pending normals of every point (nothing when they are there).
    pub fn fill_normals(&mut self) {
        if self.pending_normals.is_some() {
            let start = std::time::Instant::now();
            self.normals = self.all_normals().into_owned();
            self.pending_normals = None;
            self.normals_seconds += start.elapsed().as_secs_f64();
        }
    }

    /// The cloud with every normal there ([`fill_normals`](Cloud::fill_normals)).
    pub fn with_normals(mut self) -> Self {
        self.fill_normals();
        self
    }
}

/// The axis-aligned bounds `(min, max)` of a set of points.
pub fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// The median of `values` (the upper one of an even count); 0 for none.
pub fn median(values: &mut [f32]) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    *values.select_nth_unstable_by(mid, f32::total_cmp).1
}
