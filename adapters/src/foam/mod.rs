//! OpenFOAM cases: a writer for the box grid and its fields and particles, an ASCII reader,
//! and a DPMFoam (unresolved CFD-DEM) case writer for the same bed.
//!
//! # The mesh
//! The uniform box grid (or a coarser one, `coarsen` fine cells per coarse cell along each
//! axis) becomes `constant/polyMesh` with hexahedral cells numbered as the grid's x-fastest
//! cells, points numbered x-fastest over the `(nx+1)(ny+1)(nz+1)` corners, internal faces in
//! upper-triangular order (by owner, then neighbour; each normal points from owner to
//! neighbour), then one boundary patch per box face, named `xmin xmax ymin ymax zmin zmax`,
//! faces pointing out of the box. A 2D grid is one cell thick (thickness = the cell size) with
//! `zmin`/`zmax` of type `empty`.
//!
//! # Fields
//! Time folders hold `U` (`volVectorField`), `p` (`volScalarField`) and `alpha.solid`
//! (`volScalarField`), the cell-centred values the solver passes (block-averaged on a coarse
//! mesh, which for the solid fraction is the exact volume fraction of the coarse cell). The
//! boundary entries are `zeroGradient` (`empty` on empty patches): the case is for viewing and
//! comparing, the boundary values are not the solver's.
//!
//! # Particles
//! `<time>/lagrangian/<cloud>/positions` in the legacy Cartesian form `(x y z) celli` (which
//! OpenFOAM v1912 itself writes next to its barycentric `coordinates`, docs/peers.md gotcha 9), plus
//! `d`, `U` and `origId`.

mod case_writer;
mod dpm_case;

mod header;
mod poly_mesh;
mod reader;

pub use case_writer::{FoamCase, FoamCaseOptions, PatchKind};
pub use dpm_case::{DpmCase, DpmDrag, DpmFluid, DpmMaterial, DpmParticles, LIQUID_MIN_DENSITY, TESTED_MATERIAL, write_dpm_case};

pub use poly_mesh::BoxMesh;
pub use reader::{
    FoamField, FoamValues, read_cloud, read_field, read_label_list, read_positions,
    read_scalar_list, read_vector_list,
};
