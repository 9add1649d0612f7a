//! kiln: an asset-baking toolchain for game pipelines.
//!
//! The focused crates are re-exported as [`atlas`] (UV atlas generation) and [`bake`] (mesh and
//! image IO, ray queries, bakers, mip chains, block compression). This package composes them
//! into the asset pipeline, as a library a build script, an editor plug-in or a test can call
//! without starting a process:
//!
//! - [`config`]: finding `*.bake.toml` files, layering `kiln.toml` defaults, resolving settings;
//! - [`pipeline`]: one asset's bake in memory (atlas, maps, mips, compression, figures);
//! - [`build`]: baking a set of assets into their output folders (incremental, parallel);
//! - [`incremental`], [`gates`], [`report`], [`html`], [`memory`]: the stamps, CI gates, JSON
//!   and HTML reports and memory estimates around it;
//! - [`tools`]: the single-file subcommands (`kiln ao`, `kiln normal`, `kiln compress`, …);
//! - [`uv_atlas`]: the mesh ↔ atlas adapter (kiln-bake does not depend on kiln-atlas).
//!
//! The `kiln` binary (crate `kiln-cli`) parses arguments, calls this library, prints and exits.

pub use kiln_atlas as atlas;
pub use kiln_bake as bake;

pub mod build;
pub mod config;
pub mod error;
pub mod gates;
pub mod html;
pub mod incremental;
pub mod material;
pub mod memory;
pub mod pipeline;
pub mod report;
pub mod tools;
pub mod uv_atlas;

pub use error::{Error, Result};
