//! PNG pictures of a cell field with the particles drawn at true size.
//!
//! The picture covers the grid's box (2D) or one z-slice of it (3D), `pixels_per_cell` pixels
//! per cell along x and y, +y up (image row 0 is the top of the box). Each pixel takes the
//! colour of the cell under its centre through a colour map; then every particle is drawn as
//! a filled disk of its true radius (in 3D: the circle where the sphere cuts the slice plane,
//! radius √(r² − dz²)) with a dark outline of about one pixel. A pixel belongs to a disk when
//! its centre lies inside the circle, so disk pixels sit exactly where the particles are.
//!
//! A 3D field cut by a plane normal to any axis ([`slice_3d`], [`SlicePlane`]) becomes 2D data
//! drawn the same way.

use crate::{AdapterError, ParticleFrame, atomic_write};
use dem_collisions::Dim;
use dlm_core::grid::MacGrid;
use dlm_core::{D2, D3};
use std::path::Path;

/// Colour maps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colormap {
    /// Perceptually uniform dark-blue → green → yellow (matplotlib's viridis, 9 knots) for
    /// magnitudes (speed, solid fraction).
    Viridis,
    /// Diverging blue → white → red for signed fields (vorticity, pressure).
    CoolWarm,
    /// Black → white.
    Gray,
}

impl Colormap {
    /// Colour of `s` in [0, 1] (clamped).
    pub fn color(self, s: f64) -> [u8; 3] {
        const VIRIDIS: [[f64; 3]; 9] = [
            [68.0, 1.0, 84.0],
            [71.0, 44.0, 122.0],
            [59.0, 81.0, 139.0],
            [44.0, 113.0, 142.0],
            [33.0, 144.0, 141.0],
            [39.0, 173.0, 129.0],
            [92.0, 200.0, 99.0],
            [170.0, 220.0, 50.0],
            [253.0, 231.0, 37.0],
        ];
        const COOLWARM: [[f64; 3]; 3] = [
            [59.0, 76.0, 192.0],
            [221.0, 221.0, 221.0],
            [180.0, 4.0, 38.0],
        ];
        const GRAY: [[f64; 3]; 2] = [[0.0; 3], [255.0; 3]];
        let t: &[[f64; 3]] = match self {
            Colormap::Viridis => &VIRIDIS,
            Colormap::CoolWarm => &COOLWARM,
            Colormap::Gray => &GRAY,
        };
        let s = if s.is_finite() {
            s.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let x = s * (t.len() - 1) as f64;
        let i = (x.floor() as usize).min(t.len() - 2);
        let f = x - i as f64;
        let mut c = [0u8; 3];
        for k in 0..3 {
            c[k] = (t[i][k] + f * (t[i + 1][k] - t[i][k])).round() as u8;
        }
        c
    }
}

/// How to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderParams {
    /// Pixels per grid cell along x and y (≥ 1).
    pub pixels_per_cell: usize,
    /// Colour map of the field.
    pub colormap: Colormap,
    /// Field value range mapped to the colour map's ends; `None`: the field's min and max
    /// (symmetric ±max|v| for `CoolWarm`, so that 0 is white).
    pub range: Option<[f64; 2]>,
    /// Fill colour of the particles.
    pub particle_color: [u8; 3],
    /// Outline colour of the particles.
    pub outline_color: [u8; 3],
    /// 3D only: z of the slice plane (`None`: the box's mid-plane).
    pub slice_z: Option<f64>,
    /// Fill the disks with `particle_color`; `false`: outlines only, so that the field under
    /// the particles (e.g. the solid fraction) stays visible.
    pub fill_particles: bool,
}

impl Default for RenderParams {
    /// 4 pixels per cell, viridis, automatic range, filled white disks with black outlines,
    /// the mid-plane in 3D.
    fn default() -> Self {
        Self {
            pixels_per_cell: 4,
            colormap: Colormap::Viridis,
            range: None,
            particle_color: [255; 3],
            outline_color: [0; 3],
            slice_z: None,
            fill_particles: true,
        }
    }
}

/// What was drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderInfo {
    /// Image width (pixels).
    pub width: usize,
    /// Image height (pixels).
    pub height: usize,
    /// The value range used for the colour map.
    pub range: [f64; 2],
    /// Number of particles that appear in the picture.
    pub particles_drawn: usize,
}

/// Pixel coordinates (column, row; fractional, row 0 at the top) of the point (x, y) in a
/// picture of `grid` drawn at `pixels_per_cell`.
pub fn world_to_pixel<D: Dim>(
    grid: &MacGrid<D>,
    pixels_per_cell: usize,
    x: f64,
    y: f64,
) -> [f64; 2] {
    let s = pixels_per_cell as f64 / grid.h;
    [
        (x - grid.origin[0]) * s,
        (grid.n[1] * pixels_per_cell) as f64 - (y - grid.origin[1]) * s,
    ]
}

/// Draw `field` (one value per cell of `grid`) and `particles` into the RGB image and return
/// it with its info (no file written).
pub fn render_rgb<D: Dim>(
    grid: &MacGrid<D>,
    field: &[f64],
    particles: Option<&ParticleFrame>,
    params: &RenderParams,
) -> Result<(Vec<u8>, RenderInfo), AdapterError> {
    if grid.n.contains(&0) || !(grid.h.is_finite() && grid.h > 0.0) {
        return Err(AdapterError::input(
            "grid",
            format!(
                "cells on every axis and h > 0, got n = {:?}, h = {}",
                grid.n, grid.h
            ),
        ));
    }
    let n = grid.num_cells();
    if field.len() != n {
        return Err(AdapterError::input(
            "field",
            format!("{n} values (one per cell), got {}", field.len()),
        ));
    }
    if let Some(i) = field.iter().position(|x| !x.is_finite()) {
        return Err(AdapterError::input(
            "field",
            format!("finite values; cell {i} is {}", field[i]),
        ));
    }
    let ppc = params.pixels_per_cell;
    if ppc == 0 || grid.n[0] * ppc > 1 << 15 || grid.n[1] * ppc > 1 << 15 {
        return Err(AdapterError::input(
            "pixels_per_cell",
            "≥ 1 and an image of at most 32768 pixels per side",
        ));
    }
    let (nx, ny) = (grid.n[0], grid.n[1]);
    let k = if D::N == 3 {
        let z = params
            .slice_z
            .unwrap_or(grid.origin[2] + 0.5 * grid.length(2));
        let s = (z - grid.origin[2]) / grid.h;
        if !(s >= 0.0 && s <= grid.n[2] as f64) {
            return Err(AdapterError::input(
                "slice_z",
                format!("a plane inside the box, got z = {z}"),
            ));
        }
        (s.floor() as usize).min(grid.n[2] - 1)
    } else {
        0
    };
    let slice = &field[k * nx * ny..(k + 1) * nx * ny];
    let range = match params.range {
        Some(r) => r,
        None => {
            let (lo, hi) = slice
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            if params.colormap == Colormap::CoolWarm {
                let m = lo.abs().max(hi.abs());
                [-m, m]
            } else {
                [lo, hi]
            }
        }
    };
    let span = if range[1] > range[0] {
        range[1] - range[0]
    } else {
        1.0
    };
    let (w, h) = (nx * ppc, ny * ppc);
    let mut img = vec![0u8; 3 * w * h];
    for row in 0..h {
        let j = ny - 1 - row / ppc;
        for col in 0..w {
            let c = params
                .colormap
                .color((slice[col / ppc + nx * j] - range[0]) / span);
            img[3 * (row * w + col)..3 * (row * w + col) + 3].copy_from_slice(&c);
        }
    }
    let mut drawn = 0;
    if let Some(p) = particles {
        p.check()?;
        let zc = grid.origin[2] + (k as f64 + 0.5) * grid.h;
        let zplane = if D::N == 3 {
            params.slice_z.unwrap_or(zc)
        } else {
            0.0
        };
        let s = ppc as f64 / grid.h;
        for i in 0..p.len() {
            let r = p.radius[i];
            let dz = if D::N == 3 {
                p.position[i][2] - zplane
            } else {
                0.0
            };
            if dz.abs() >= r {
                continue;
            }
            let rp = (r * r - dz * dz).sqrt() * s; // disk radius in pixels
            let [cx, cy] = world_to_pixel(grid, ppc, p.position[i][0], p.position[i][1]);
            let (c0, c1) = (
                (cx - rp).floor().max(0.0) as usize,
                ((cx + rp).ceil().max(0.0) as usize).min(w),
            );
            let (r0, r1) = (
                (cy - rp).floor().max(0.0) as usize,
                ((cy + rp).ceil().max(0.0) as usize).min(h),
            );
            let mut any = false;
            for row in r0..r1 {
                for col in c0..c1 {
                    let d =
                        ((col as f64 + 0.5 - cx).powi(2) + (row as f64 + 0.5 - cy).powi(2)).sqrt();
                    if d < rp {
                        let edge = d > rp - 1.0 || rp <= 3.0;
                        if !params.fill_particles && !edge {
                            continue;
                        }
                        let c = if d > rp - 1.0 && rp > 3.0 || !params.fill_particles {
                            params.outline_color
                        } else {
                            params.particle_color
                        };
                        img[3 * (row * w + col)..3 * (row * w + col) + 3].copy_from_slice(&c);
                        any = true;
                    }
                }
            }
            drawn += any as usize;
        }
    }
    Ok((
        img,
        RenderInfo {
            width: w,
            height: h,
            range,
            particles_drawn: drawn,
        },
    ))
}

/// Render as [`render_rgb`] and write an 8-bit RGB PNG atomically.
pub fn render_png<D: Dim>(
    path: &Path,
    grid: &MacGrid<D>,
    field: &[f64],
    particles: Option<&ParticleFrame>,
    params: &RenderParams,
) -> Result<RenderInfo, AdapterError> {
    let (img, info) = render_rgb(grid, field, particles, params)?;
    write_rgb_png(path, info.width, info.height, &img)?;
    Ok(info)
}

/// Encode `img` (8-bit RGB, `width × height`, rows top to bottom) as PNG and write it
/// atomically.
pub fn write_rgb_png(
    path: &Path,
    width: usize,
    height: usize,
    img: &[u8],
) -> Result<(), AdapterError> {
    let mut buf = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut buf, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc
            .write_header()
            .map_err(|e| AdapterError::io(path, std::io::Error::other(e)))?;
        wr.write_image_data(img)
            .map_err(|e| AdapterError::io(path, std::io::Error::other(e)))?;
    }
    atomic_write(path, &buf)
}

/// Read an 8-bit RGB PNG (as [`render_png`] and [`crate::plot::plot_png`] write) into
/// `(width, height, pixels)`, rows top to bottom; an error naming the file for anything else.
pub fn read_rgb_png(path: &Path) -> Result<(usize, usize, Vec<u8>), AdapterError> {
    let file = std::fs::File::open(path).map_err(|e| AdapterError::io(path, e))?;
    let bad = |e: png::DecodingError| AdapterError::parse(path, 0, format!("a PNG image: {e}"));
    let mut r = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(bad)?;
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).map_err(bad)?;
    if info.color_type != png::ColorType::Rgb || info.bit_depth != png::BitDepth::Eight {
        return Err(AdapterError::parse(
            path,
            0,
            format!("8-bit RGB, got {:?} {:?}", info.color_type, info.bit_depth),
        ));
    }
    buf.truncate(info.buffer_size());
    Ok((info.width as usize, info.height as usize, buf))
}

/// A plane through a 3D box, normal to `axis` (0, 1, 2 for x, y, z) at coordinate `value`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlicePlane {
    /// Normal axis.
    pub axis: usize,
    /// Coordinate of the plane along `axis`.
    pub value: f64,
}

impl SlicePlane {
    /// The mid-plane normal to the box's thinnest axis (ties: the first such axis). A thin
    /// slab is seen face on; in a tall column (thinnest across) the picture is a vertical cut.
    pub fn thinnest_mid_plane(grid: &MacGrid<D3>) -> Self {
        let axis = (0..3).min_by_key(|&a| grid.n[a]).expect("three axes");
        Self {
            axis,
            value: grid.origin[axis] + 0.5 * grid.length(axis),
        }
    }
    /// The box axes along the picture's width and height: normal x → (y, z), normal y →
    /// (x, z), normal z → (x, y); the later axis points up, so a vertical cut shows z up.
    pub fn picture_axes(self) -> [usize; 2] {
        match self.axis {
            0 => [1, 2],
            1 => [0, 2],
            _ => [0, 1],
        }
    }
}

/// What [`slice_3d`] returns: 2D data in the picture's axes.
#[derive(Clone, Debug)]
pub struct PlaneCut {
    /// The 2D grid of the plane (origin and cells of the two picture axes, same h).
    pub grid: MacGrid<D2>,
    /// One value per cell of `grid`.
    pub field: Vec<f64>,
    /// The disks where the plane cuts the spheres (when particles were given).
    pub particles: Option<ParticleFrame>,
}

/// Cut a 3D cell field and its particles by `plane` into 2D data that [`render_rgb`] draws
/// with the box axes [`SlicePlane::picture_axes`] as x and y: the field of the cell layer that
/// contains the plane (the upper layer when the plane is a cell face), and for every sphere
/// the plane cuts, a disk of radius √(r² − d²) (d: centre-to-plane distance) at its in-plane
/// position, with its in-plane velocity and force and the angular velocity about the
/// picture's out-of-plane axis. The z-only [`RenderParams::slice_z`] is this with axis 2.
pub fn slice_3d(
    grid: &MacGrid<D3>,
    field: &[f64],
    particles: Option<&ParticleFrame>,
    plane: SlicePlane,
) -> Result<PlaneCut, AdapterError> {
    if plane.axis > 2 {
        return Err(AdapterError::input(
            "slice axis",
            format!("0, 1 or 2 (x, y, z), got {}", plane.axis),
        ));
    }
    if field.len() != grid.num_cells() {
        return Err(AdapterError::input(
            "field",
            format!(
                "{} values (one per cell), got {}",
                grid.num_cells(),
                field.len()
            ),
        ));
    }
    let a = plane.axis;
    let s = (plane.value - grid.origin[a]) / grid.h;
    if !(s >= 0.0 && s <= grid.n[a] as f64) {
        return Err(AdapterError::input(
            "slice",
            format!(
                "a plane inside the box ({} to {} along {}), got {}",
                grid.origin[a],
                grid.origin[a] + grid.length(a),
                ["x", "y", "z"][a],
                plane.value
            ),
        ));
    }
    let layer = (s.floor() as usize).min(grid.n[a] - 1);
    let [ax, ay] = plane.picture_axes();
    let (nx, ny) = (grid.n[ax], grid.n[ay]);
    let mut out = vec![0.0; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let mut c = [0; 3];
            c[ax] = i;
            c[ay] = j;
            c[a] = layer;
            out[i + nx * j] = field[MacGrid::<D3>::idx(grid.n, c[0], c[1], c[2])];
        }
    }
    let g2 = MacGrid::<D2>::new(&[nx, ny], grid.h, &[grid.origin[ax], grid.origin[ay]]);
    let cut = particles.map(|p| {
        let mut q = ParticleFrame::default();
        let pick = |v: [f64; 3]| [v[ax], v[ay], 0.0];
        for i in 0..p.len() {
            let d = p.position[i][a] - plane.value;
            let r = p.radius.get(i).copied().unwrap_or(0.0);
            if !(d.abs() < r) {
                continue;
            }
            q.id.push(p.id[i]);
            q.position.push(pick(p.position[i]));
            q.radius.push((r * r - d * d).sqrt());
            q.velocity
                .push(p.velocity.get(i).copied().map(pick).unwrap_or_default());
            q.angular_velocity.push([
                0.0,
                0.0,
                // (x, z, y) is left-handed: the picture's out-of-plane axis is −y.
                p.angular_velocity
                    .get(i)
                    .map(|w| if a == 1 { -w[a] } else { w[a] })
                    .unwrap_or_default(),
            ]);
            q.force
                .push(p.force.get(i).copied().map(pick).unwrap_or_default());
        }
        q
    });
    Ok(PlaneCut {
        grid: g2,
        field: out,
        particles: cut,
    })
}
