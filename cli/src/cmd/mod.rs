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

#[cfg(test)]
mod tests {
    use kiln::config::schema::{AoLayer, AtlasLayer, MipsLayer, NormalLayer};

    /// The keys of a table, from its serialised default (every field is an `Option`, so every
    /// key is present, as `null`).
    fn keys<T: serde::Serialize + Default>() -> Vec<String> {
        match serde_json::to_value(T::default()).unwrap() {
            serde_json::Value::Object(m) => m.keys().cloned().collect(),
            other => panic!("not a table: {other}"),
        }
    }

    /// The long flags of a subcommand's `Args`.
    fn flags<A: clap::Args>() -> Vec<String> {
        A::augment_args(clap::Command::new("kiln"))
            .get_arguments()
            .filter_map(|a| a.get_long().map(str::to_string))
            .collect()
    }

    /// One name for one knob: a key of a table that configures a subcommand's work is that
    /// subcommand's flag with `-` → `_` (`max_front` ↔ `--max-front`).
    #[test]
    fn table_keys_are_the_flags_of_their_subcommand() {
        // Keys that are not a flag there: switches of the config itself, the encoding of a map
        // (`kiln compress`'s flags, checked below), and `maps.ao.from` (on the command line the
        // high mesh is given by `kiln ao --high <mesh>`, in a config by `inputs.high`).
        let config_only = ["enabled", "use_existing_uvs", "format", "quality", "mips", "from"];
        let cases = [
            ("[atlas] / kiln atlas", keys::<AtlasLayer>(), flags::<super::atlas::Args>()),
            ("[maps.ao] / kiln ao", keys::<AoLayer>(), flags::<super::ao::Args>()),
            ("[maps.normal] / kiln normal", keys::<NormalLayer>(), flags::<super::normal::Args>()),
            ("[mips] / kiln mips", keys::<MipsLayer>(), flags::<super::mips::Args>()),
        ];
        for (what, keys, flags) in cases {
            for key in keys.iter().filter(|k| !config_only.contains(&k.as_str())) {
                assert!(flags.contains(&key.replace('_', "-")), "{what}: `{key}` is no flag");
            }
        }
        let compress = flags::<super::compress::Args>();
        for key in ["format", "quality"] {
            assert!(compress.contains(&key.to_string()), "kiln compress --{key}");
        }
    }
}
