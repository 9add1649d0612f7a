//! One module per subcommand: its clap `Args` and its `run`; `common` holds the flags they share.

pub mod ao;
pub mod atlas;
pub mod bake;
pub mod check;
pub mod common;
pub mod compress;
pub mod config;
pub mod decode;
pub mod info;
pub mod mip_args;
pub mod mips;
pub mod normal;
