//! Containers and decoders against the independent checker: kiln's DDS and KTX2 files must be
//! read by `../shared/tools/bc_psnr.py` as valid with no warnings, and kiln's decoders must
//! agree bit for bit with the checker's decoder (texture2ddecoder) on every level.

use kiln_bake::io::{dds, ktx2};
use kiln_bake::texture::{level_dims, Texture, TextureFormat};
mod support;

use std::path::Path;
use std::process::Command;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

/// Random but valid block data: BC3 colour halves keep c0 > c1 (texture2ddecoder decodes BC3
/// colour in the 3-colour mode otherwise, which the format does not have); BC7 blocks never
/// use the reserved mode byte 0.
fn random_level(format: TextureFormat, w: u32, h: u32, rng: &mut Rng) -> Vec<u8> {
    let mut data: Vec<u8> = (0..format.level_bytes(w, h)).map(|_| rng.next() as u8).collect();
    for block in data.chunks_exact_mut(format.unit_bytes()) {
        match format {
            TextureFormat::Bc3 => {
                let c0 = u16::from_le_bytes([block[8], block[9]]);
                let c1 = u16::from_le_bytes([block[10], block[11]]);
                let (hi, lo) = if c0 > c1 {
                    (c0, c1)
                } else if c0 < c1 {
                    (c1, c0)
                } else {
                    (c0 | 1, c0 & !1)
                };
                block[8..10].copy_from_slice(&hi.to_le_bytes());
                block[10..12].copy_from_slice(&lo.to_le_bytes());
            }
            TextureFormat::Bc7 if block[0] == 0 => block[0] = 0x40,
            _ => {}
        }
    }
    data
}

fn run_checker(python: &Path, tool: &Path, file: &Path, dump: &Path) -> serde_json::Value {
    let out = Command::new(python)
        .arg(tool)
        .arg(file)
        .arg("--dump-decoded")
        .arg(dump)
        .output()
        .expect("run bc_psnr.py");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("bc_psnr.py output: {e}\n{}", String::from_utf8_lossy(&out.stderr)));
    report
}

#[test]
fn checker_reads_kiln_containers_and_decodes_like_kiln() {
    let Some((python, tool)) = support::checker("bc_psnr.py") else { return };
    let dir = std::env::temp_dir().join(format!("kiln-bc-containers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let formats =
        [TextureFormat::Bc1, TextureFormat::Bc3, TextureFormat::Bc4, TextureFormat::Bc5, TextureFormat::Bc7];
    for (k, format) in formats.into_iter().enumerate() {
        let (w, h) = [(13, 7), (1, 1), (4097, 1), (3, 5), (64, 32)][k];
        let n = kiln_bake::texture::full_chain_len(w, h);
        let levels = (0..n)
            .map(|i| {
                let (lw, lh) = level_dims(w, h, i);
                random_level(format, lw, lh, &mut rng)
            })
            .collect();
        for srgb in [false, true] {
            if srgb && !format.has_srgb() {
                continue;
            }
            let tex = Texture { format, srgb, width: w, height: h, levels: Vec::clone(&levels) };
            for ext in ["dds", "ktx2"] {
                let file = dir.join(format!("{format}-{srgb}.{ext}"));
                if ext == "dds" {
                    dds::write_dds(&file, &tex).unwrap();
                } else {
                    ktx2::write_ktx2(&file, &tex).unwrap();
                }
                assert_eq!(Texture::read(&file).unwrap(), tex, "{} reads back", file.display());
                let dump = dir.join(format!("dump-{format}-{srgb}-{ext}"));
                let rep = run_checker(&python, &tool, &file, &dump);
                let what = file.display().to_string();
                assert_eq!(rep["valid"], true, "{what}: {rep}");
                assert_eq!(rep["warnings"].as_array().map(Vec::len), Some(0), "{what}: {rep}");
                assert_eq!(rep["format"], format.name().to_uppercase(), "{what}");
                assert_eq!(rep["srgb"], srgb, "{what}");
                assert_eq!(rep["mip_count"], n, "{what}");
                if srgb {
                    continue; // same blocks, decoded already
                }
                for i in 0..n {
                    let (lw, lh) = level_dims(w, h, i);
                    let ours = kiln_bake::bc::decode(format, &tex.levels[i], lw, lh).unwrap();
                    let png = dump.join(format!("level{i}.png"));
                    let (theirs, _) =
                        kiln_bake::io::image::read_image(&png, kiln_bake::ColorSpace::Linear).unwrap();
                    let c = theirs.channels as usize;
                    // BC1: texture2ddecoder returns index 3 of 3-colour blocks opaque, kiln
                    // transparent (as D3D): compare RGB there.
                    let compare = match format {
                        TextureFormat::Bc4 => 1,
                        TextureFormat::Bc5 | TextureFormat::Bc1 => 3,
                        _ => 4,
                    };
                    for t in 0..(lw * lh) as usize {
                        for ch in 0..compare {
                            let v = (theirs.data[t * c + ch] * 255.0).round() as u8;
                            assert_eq!(
                                ours[t * 4 + ch],
                                v,
                                "{what} level {i} texel {t} channel {ch}: kiln {:?}",
                                &ours[t * 4..t * 4 + 4]
                            );
                        }
                    }
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// kiln's own encodes of a fixture crop, every format, both containers: the checker agrees on
/// structure and PSNR (its texture2ddecoder PSNR equals kiln's decoder's to 0.01 dB, since
/// the decoders are bit-exact).
#[test]
fn checker_agrees_on_psnr_of_kiln_encodes() {
    let Some((python, tool)) = support::checker("bc_psnr.py") else { return };
    let Some(src) = support::shared_path("fixtures/images/logo.png") else { return };
    let dir = std::env::temp_dir().join(format!("kiln-bc-psnr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (img, _) = kiln_bake::io::image::read_image(&src, kiln_bake::ColorSpace::Srgb).unwrap();
    let opts = kiln_bake::bc::EncodeOptions::default();
    let rgba = kiln_bake::bc::rgba8_from_image(&img).unwrap();
    let formats =
        [TextureFormat::Bc1, TextureFormat::Bc3, TextureFormat::Bc4, TextureFormat::Bc5, TextureFormat::Bc7];
    for format in formats {
        let tex = kiln_bake::bc::compress(std::slice::from_ref(&img), format, opts).unwrap();
        let dec = kiln_bake::bc::decode(format, &tex.levels[0], img.width, img.height).unwrap();
        let chans: &[usize] = match format {
            TextureFormat::Bc4 => &[0],
            TextureFormat::Bc5 => &[0, 1],
            _ => &[0, 1, 2],
        };
        // The checker compares gray sources replicated into RGB: logo is RGBA, so use it as is.
        let mut se = 0f64;
        for (s, d) in rgba.chunks_exact(4).zip(dec.chunks_exact(4)) {
            for &c in chans {
                se += (s[c] as f64 - d[c] as f64).powi(2);
            }
        }
        let mse = se / (rgba.len() / 4 * chans.len()) as f64;
        let ours = 10.0 * (255.0f64 * 255.0 / mse).log10();
        for ext in ["dds", "ktx2"] {
            let file = dir.join(format!("logo-{format}.{ext}"));
            tex.write(&file).unwrap();
            let out = Command::new(&python).arg(&tool).arg(&file).arg("--source").arg(&src).output().unwrap();
            let rep: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            assert_eq!(rep["valid"], true, "{}: {rep}", file.display());
            assert_eq!(rep["warnings"].as_array().map(Vec::len), Some(0), "{rep}");
            assert_eq!(rep["width"], img.width);
            let theirs = rep["psnr"]["0"]["psnr"].as_f64().unwrap();
            assert!((theirs - ours).abs() < 0.01, "{format} {ext}: checker {theirs} dB, kiln {ours} dB");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
