//! The mip-chain flags shared by `kiln mips` and `kiln compress --mips`: one clap struct,
//! flattened into both, whose flags are the field names of [`kiln_bake::mip::MipOptions`]
//! (`--wrap-u` ↔ `wrap_u`), so the CLI and the TOML configs speak the same words.

use kiln::config::schema::MipsLayer;
use kiln_bake::mip::{AlphaMode, MipFilter, MipOptions, WrapMode};
use std::path::PathBuf;

/// Mip-chain options. Unset flags keep the value of the base options (the TOML config, or
/// [`MipOptions::default`]).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct MipArgs {
    /// Mip filter [default: kaiser].
    #[arg(long, value_enum, ignore_case = true, value_name = "FILTER")]
    pub filter: Option<MipFilter>,
    /// Edge behaviour of the filter taps on both axes [default: mirror].
    #[arg(long, value_enum, ignore_case = true, value_name = "MODE")]
    pub wrap: Option<WrapMode>,
    /// Edge behaviour along u (horizontal), overriding --wrap.
    #[arg(long, value_enum, ignore_case = true, value_name = "MODE")]
    pub wrap_u: Option<WrapMode>,
    /// Edge behaviour along v (vertical), overriding --wrap.
    #[arg(long, value_enum, ignore_case = true, value_name = "MODE")]
    pub wrap_v: Option<WrapMode>,
    /// Keep the fraction of texels with alpha >= T equal to level 0's at every level.
    #[arg(long, value_name = "T")]
    pub alpha_coverage: Option<f32>,
    /// The image is a tangent-space normal map: filter vectors and renormalise (implies --linear).
    #[arg(long)]
    pub normal_map: bool,
    /// With --normal-map: store the vector length before renormalisation in alpha (Toksvig).
    #[arg(long)]
    pub normal_length: bool,
    /// What alpha is [default: transparency].
    #[arg(long, value_enum, ignore_case = true, value_name = "MODE")]
    pub alpha: Option<AlphaMode>,
    /// At most this many levels, level 0 included [default: down to 1x1].
    #[arg(long, value_name = "N")]
    pub levels: Option<u32>,
    /// Chart coverage mask of an atlas (same size; white = inside a chart): texels outside are
    /// re-dilated at every level so background never bleeds into charts.
    #[arg(long, value_name = "MASK")]
    pub coverage_mask: Option<PathBuf>,
}

impl MipArgs {
    /// `base` with every flag that was given applied over it (the override rule of
    /// [`MipsLayer::apply`], so flags and `[mips]` keys combine the same way).
    pub fn apply(&self, base: &MipOptions) -> MipOptions {
        let flags = MipsLayer {
            filter: self.filter,
            wrap: self.wrap,
            wrap_u: self.wrap_u,
            wrap_v: self.wrap_v,
            alpha_coverage: self.alpha_coverage,
            normal_length: self.normal_length.then_some(true),
            alpha: self.alpha,
            levels: self.levels,
        };
        let mut o = flags.apply(base);
        o.normal_map |= self.normal_map;
        o
    }

    /// The options from the flags alone.
    pub fn options(&self) -> MipOptions {
        self.apply(&MipOptions::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        mip: MipArgs,
    }

    #[test]
    fn flags_and_toml_keys_are_the_same_words() {
        let flags = [
            "kiln",
            "--filter",
            "lanczos",
            "--wrap",
            "clamp",
            "--wrap-u",
            "repeat",
            "--alpha-coverage",
            "0.4",
            "--alpha",
            "data",
            "--levels",
            "5",
        ];
        let from_flags = Cli::parse_from(flags).mip.options();
        let toml_text = r#"
            filter = "lanczos"
            wrap = "clamp"
            wrap_u = "repeat"
            alpha_coverage = 0.4
            alpha = "data"
            levels = 5
        "#;
        let from_toml: MipOptions = toml::from_str(toml_text).unwrap();
        assert_eq!(from_flags, from_toml);
        let normal = Cli::parse_from(["kiln", "--normal-map", "--normal-length"]).mip.options();
        let normal_toml: MipOptions = toml::from_str("normal_map = true\nnormal_length = true").unwrap();
        assert_eq!(normal, normal_toml);
    }

    #[test]
    fn flags_override_the_config_and_unknown_keys_are_refused() {
        let base: MipOptions = toml::from_str("filter = \"box\"\nwrap_v = \"repeat\"").unwrap();
        let o = Cli::parse_from(["kiln", "--wrap", "mirror"]).mip.apply(&base);
        assert_eq!(o.filter, MipFilter::Box);
        assert_eq!(o.resolved_wrap(), (WrapMode::Mirror, WrapMode::Mirror));
        assert!(toml::from_str::<MipOptions>("filtre = \"box\"").is_err());
        assert!(toml::from_str::<MipOptions>("filter = \"gauss\"").is_err());
    }
}
