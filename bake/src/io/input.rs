//! How kiln opens the files it reads: the files it is given and the files those refer to.
//!
//! Asset packs come from outside the studio, so a file is hostile until checked:
//! - **Only regular files are read.** A device (`/dev/zero`, `/dev/urandom`), FIFO, socket or
//!   directory is refused from its metadata before it is opened (and opened non-blocking, so a
//!   FIFO swapped in afterwards cannot hang the open), and a read never goes past the size the
//!   metadata gave. Nothing can make kiln read without end.
//! - **References stay inside the asset.** A glTF buffer or image URI is, as glTF 2.0 says, a
//!   URI reference relative to the glTF file. kiln accepts only a relative path reference
//!   (RFC 3986 §4.2: no scheme, no leading `/`) that, after percent-decoding and resolving every
//!   symlink (`canonicalize`), lies inside the confining folder of [`ReadPolicy`] — by default the
//!   referring file's own folder. `../../etc/passwd`, `%2e%2e/`, `/etc/passwd`, `file:`,
//!   `http:` and a symlink out of the folder are all refused, naming the URI.
//! - **A referenced buffer is read for its declared length.** A file shorter than its
//!   `byteLength` is refused, and so is one longer than `byteLength` + [`BUFFER_SLACK`], before
//!   anything is allocated for it.

use crate::error::{quoted, Error, Result};
use std::fs::{File, Metadata};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Bytes an external buffer file may have beyond its declared `byteLength`: the 0–3 bytes of
/// padding that bring a buffer to a 4-byte boundary (as the glb BIN chunk is padded; exporters
/// write `.bin` files the same way). Anything longer is not the buffer the glTF describes.
pub const BUFFER_SLACK: u64 = 3;

/// Where the files a mesh refers to may live.
///
/// The default confines references to the folder of the file that names them; a caller that
/// keeps assets below a common root (textures shared by several meshes one folder up) widens
/// the confinement with [`ReadPolicy::within`]. Resolution of a relative URI is unchanged by the
/// policy: it is always against the referring file's folder, as glTF specifies.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReadPolicy {
    /// The folder every reference must resolve inside; `None`: the referring file's folder.
    pub asset_root: Option<PathBuf>,
}

impl ReadPolicy {
    /// A policy that lets references resolve anywhere inside `asset_root` (which should contain
    /// the referring files).
    pub fn within(asset_root: impl Into<PathBuf>) -> ReadPolicy {
        ReadPolicy { asset_root: Some(asset_root.into()) }
    }

    /// The folder references from `referrer` must stay inside, not yet canonical.
    fn confining_folder(&self, referrer: &Path) -> PathBuf {
        match &self.asset_root {
            Some(root) => root.clone(),
            None => folder_of(referrer).to_path_buf(),
        }
    }
}

/// The folder `file` is in (`.` for a bare file name).
fn folder_of(file: &Path) -> &Path {
    match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Reads the whole of a file kiln was given (a mesh, image, texture or container), refusing
/// anything that is not a regular file. The read stops at the size the file's metadata gives.
pub fn read_input(path: &Path) -> Result<Vec<u8>> {
    let (mut file, len) = open_regular(path).map_err(|p| p.into_error(path))?;
    let mut bytes = Vec::new();
    let too_large = |_| Error::format(path, format!("is {len} bytes, too large to hold in memory"));
    bytes
        .try_reserve_exact(usize::try_from(len).map_err(too_large)?)
        .map_err(|_| Error::format(path, format!("is {len} bytes, too large to hold in memory")))?;
    file.by_ref().take(len).read_to_end(&mut bytes).map_err(|e| Error::io(path, e))?;
    Ok(bytes)
}

/// Why a file was not opened: the operating system's answer, or kiln's refusal.
#[derive(Debug)]
enum OpenProblem {
    /// The file does not exist, or the OS refused to open or stat it.
    Io(std::io::Error),
    /// The file exists but is not a regular file (what it is, e.g. "a FIFO").
    NotRegular(&'static str),
}

impl OpenProblem {
    fn into_error(self, path: &Path) -> Error {
        match self {
            OpenProblem::Io(e) => Error::io(path, e),
            OpenProblem::NotRegular(kind) => {
                Error::format(path, format!("is {kind}, not a regular file; kiln reads regular files only"))
            }
        }
    }
}

/// What kind of not-regular file `meta` describes, or `None` for a regular file.
fn irregular_kind(meta: &Metadata) -> Option<&'static str> {
    let ft = meta.file_type();
    if ft.is_file() {
        return None;
    }
    if ft.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_char_device() {
            return Some("a character device");
        }
        if ft.is_block_device() {
            return Some("a block device");
        }
        if ft.is_fifo() {
            return Some("a FIFO");
        }
        if ft.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a file")
}

/// Opens `path` for reading if it is a regular file (symlinks followed), with its size.
///
/// The type is checked from the path's metadata before opening (opening a FIFO would block until
/// a writer appears), the open is non-blocking on Unix, and the open file's own metadata is
/// checked again, so a file swapped in between is refused too.
fn open_regular(path: &Path) -> Result<(File, u64), OpenProblem> {
    let meta = std::fs::metadata(path).map_err(OpenProblem::Io)?;
    if let Some(kind) = irregular_kind(&meta) {
        return Err(OpenProblem::NotRegular(kind));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(OpenProblem::Io)?;
    let meta = file.metadata().map_err(OpenProblem::Io)?;
    if let Some(kind) = irregular_kind(&meta) {
        return Err(OpenProblem::NotRegular(kind));
    }
    Ok((file, meta.len()))
}

/// Why a reference was refused, as one line naming the URI (without the referring file, which
/// the caller's error names).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RefusedReference {
    /// What is wrong, e.g. `uri '../x.bin' resolves outside the folder ...`.
    pub message: String,
    /// The reference is well-formed but names no existing file (so it was not checked further).
    pub missing: bool,
}

impl RefusedReference {
    fn refused(uri: &str, why: impl std::fmt::Display) -> RefusedReference {
        RefusedReference { message: format!("uri {} {why}", quoted(uri)), missing: false }
    }
}

/// Resolves a URI reference found in `referrer` to the canonical path of the regular file it
/// names, or says why it is refused (see the module doc for the rule). `data:` URIs are the
/// caller's to decode and are refused here like any other scheme.
pub fn resolve_reference(
    referrer: &Path,
    uri: &str,
    policy: &ReadPolicy,
) -> std::result::Result<PathBuf, RefusedReference> {
    let refuse = |why: String| RefusedReference::refused(uri, why);
    if uri.is_empty() {
        return Err(refuse("is empty".into()));
    }
    if let Some(scheme) = uri_scheme(uri) {
        return Err(refuse(format!(
            "has the scheme '{scheme}:'; kiln reads only relative references to files beside the asset"
        )));
    }
    let decoded = percent_decode(uri);
    let relative = Path::new(&decoded);
    if uri.starts_with('/') || relative.has_root() {
        return Err(refuse("is an absolute path; references must be relative to the asset's folder".into()));
    }
    if decoded.as_encoded_bytes().contains(&0) {
        return Err(refuse("holds a NUL byte".into()));
    }
    let folder = policy.confining_folder(referrer);
    let root = folder.canonicalize().map_err(|e| {
        refuse(format!(
            "cannot be checked: the folder {} cannot be resolved: {e}",
            quoted(&folder.to_string_lossy())
        ))
    })?;
    let target = folder_of(referrer).join(relative);
    let resolved = match target.canonicalize() {
        Ok(p) => p,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let message = format!(
                "uri {} names a file that does not exist ({})",
                quoted(uri),
                quoted(&target.to_string_lossy())
            );
            return Err(RefusedReference { message, missing: true });
        }
        Err(e) => return Err(refuse(format!("cannot be resolved: {e}"))),
    };
    if !resolved.starts_with(&root) {
        let what = if policy.asset_root.is_some() { "asset root" } else { "folder of the file naming it" };
        return Err(refuse(format!(
            "resolves outside the {what} ({}); kiln reads only files inside it",
            root.display()
        )));
    }
    let meta = std::fs::metadata(&resolved).map_err(|e| refuse(format!("cannot be read: {e}")))?;
    if let Some(kind) = irregular_kind(&meta) {
        return Err(refuse(format!("names {kind}, not a regular file")));
    }
    Ok(resolved)
}

/// Reads the external buffer `uri` of `referrer` (resolved by [`resolve_reference`]): exactly
/// the file's bytes, which must be at least `declared` and at most `declared` + [`BUFFER_SLACK`].
pub fn read_referenced_buffer(
    referrer: &Path,
    uri: &str,
    declared: u64,
    policy: &ReadPolicy,
) -> std::result::Result<Vec<u8>, RefusedReference> {
    let refuse = |why: String| RefusedReference::refused(uri, why);
    let resolved = resolve_reference(referrer, uri, policy)?;
    let (file, len) = open_regular(&resolved).map_err(|p| match p {
        OpenProblem::Io(e) => refuse(format!("cannot be read: {e}")),
        OpenProblem::NotRegular(kind) => refuse(format!("names {kind}, not a regular file")),
    })?;
    let max = declared.saturating_add(BUFFER_SLACK);
    if len < declared {
        return Err(refuse(format!(
            "is {len} bytes, shorter than its declared byteLength {declared} (truncated)"
        )));
    }
    if len > max {
        return Err(refuse(format!(
            "is {len} bytes, longer than its declared byteLength {declared} plus {BUFFER_SLACK} bytes of padding"
        )));
    }
    let capacity = usize::try_from(len).map_err(|_| refuse(format!("is {len} bytes, too large")))?;
    let mut bytes = Vec::new();
    bytes.try_reserve_exact(capacity).map_err(|_| refuse(format!("is {len} bytes, too large")))?;
    file.take(max).read_to_end(&mut bytes).map_err(|e| refuse(format!("cannot be read: {e}")))?;
    if (bytes.len() as u64) < declared {
        return Err(refuse(format!(
            "gave {} bytes, shorter than its declared byteLength {declared} (truncated)",
            bytes.len()
        )));
    }
    Ok(bytes)
}

/// The scheme of `uri` (RFC 3986 §3.1: a letter, then letters, digits, `+`, `-`, `.`, then `:`),
/// if it has one. A Windows drive (`C:\x`) counts as one, so it is refused too.
fn uri_scheme(uri: &str) -> Option<&str> {
    let colon = uri.find(':')?;
    let scheme = &uri[..colon];
    let mut chars = scheme.chars();
    let first = chars.next()?;
    (first.is_ascii_alphabetic() && chars.all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c)))
        .then_some(scheme)
}

/// `%XX` escapes of a URI decoded to bytes (an invalid escape is kept as written); the bytes
/// become an OS string as they are on Unix, lossily elsewhere.
pub fn percent_decode(s: &str) -> std::ffi::OsString {
    let b = s.as_bytes();
    let hex = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push(h * 16 + l);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStringExt;
        std::ffi::OsString::from_vec(out)
    }
    #[cfg(not(unix))]
    {
        String::from_utf8_lossy(&out).into_owned().into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("kiln-input-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn schemes_are_recognised_as_rfc_3986_defines_them() {
        assert_eq!(uri_scheme("file:///etc/passwd"), Some("file"));
        assert_eq!(uri_scheme("http://x/a.bin"), Some("http"));
        assert_eq!(uri_scheme("svn+ssh://x"), Some("svn+ssh"));
        assert_eq!(uri_scheme("C:\\x.bin"), Some("C"));
        assert_eq!(uri_scheme("a.bin"), None);
        assert_eq!(uri_scheme("./a:b.bin"), None);
        assert_eq!(uri_scheme("1a:b"), None);
    }

    #[test]
    fn percent_decoding_keeps_invalid_escapes() {
        assert_eq!(percent_decode("a%20b%2e%2E/%zz%4"), "a b../%zz%4");
    }

    #[test]
    fn references_resolve_inside_the_folder_and_nowhere_else() {
        let dir = scratch("resolve");
        let asset = dir.join("asset");
        std::fs::create_dir_all(asset.join("sub dir")).unwrap();
        std::fs::write(asset.join("sub dir/b.bin"), [0u8; 8]).unwrap();
        std::fs::write(dir.join("outside.bin"), [0u8; 8]).unwrap();
        let gltf = asset.join("m.gltf");
        let policy = ReadPolicy::default();
        let ok = resolve_reference(&gltf, "sub%20dir/b.bin", &policy).unwrap();
        assert_eq!(ok, asset.join("sub dir/b.bin").canonicalize().unwrap());
        assert!(resolve_reference(&gltf, "sub%20dir/../sub%20dir/b.bin", &policy).is_ok());
        for (uri, phrase) in [
            ("../outside.bin", "resolves outside"),
            ("%2e%2e/outside.bin", "resolves outside"),
            ("../../../../../../etc/passwd", "resolves outside"),
            ("/etc/passwd", "absolute"),
            ("%2Fetc%2Fpasswd", "absolute"),
            ("file:///etc/passwd", "scheme 'file:'"),
            ("http://example.com/a.bin", "scheme 'http:'"),
            ("sub%20dir", "a directory"),
            ("", "empty"),
            ("a%00.bin", "NUL"),
        ] {
            let e = resolve_reference(&gltf, uri, &policy).unwrap_err();
            assert!(e.message.contains(phrase), "{uri}: {}", e.message);
            assert!(!e.missing, "{uri}");
        }
        let missing = resolve_reference(&gltf, "sub%20dir/c.bin", &policy).unwrap_err();
        assert!(missing.missing && missing.message.contains("does not exist"), "{}", missing.message);
        // A wider asset root admits the sibling file, still not /etc.
        let wide = ReadPolicy::within(&dir);
        assert!(resolve_reference(&gltf, "../outside.bin", &wide).is_ok());
        let e = resolve_reference(&gltf, "../../../../../../etc/passwd", &wide).unwrap_err();
        assert!(e.message.contains("outside the asset root"), "{}", e.message);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn symlinks_are_followed_before_the_folder_check() {
        let dir = scratch("symlink");
        let asset = dir.join("asset");
        std::fs::create_dir_all(&asset).unwrap();
        std::fs::write(dir.join("secret.bin"), [1u8; 8]).unwrap();
        std::fs::write(asset.join("real.bin"), [2u8; 8]).unwrap();
        std::os::unix::fs::symlink(dir.join("secret.bin"), asset.join("out.bin")).unwrap();
        std::os::unix::fs::symlink("real.bin", asset.join("in.bin")).unwrap();
        let gltf = asset.join("m.gltf");
        let policy = ReadPolicy::default();
        let e = resolve_reference(&gltf, "out.bin", &policy).unwrap_err();
        assert!(e.message.contains("resolves outside"), "{}", e.message);
        assert_eq!(read_referenced_buffer(&gltf, "in.bin", 8, &policy).unwrap(), [2u8; 8]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn buffers_are_read_for_their_declared_length_and_slack() {
        let dir = scratch("bounded");
        std::fs::write(dir.join("b.bin"), [7u8; 10]).unwrap();
        let gltf = dir.join("m.gltf");
        let policy = ReadPolicy::default();
        assert_eq!(read_referenced_buffer(&gltf, "b.bin", 10, &policy).unwrap().len(), 10);
        assert_eq!(read_referenced_buffer(&gltf, "b.bin", 7, &policy).unwrap().len(), 10);
        let short = read_referenced_buffer(&gltf, "b.bin", 11, &policy).unwrap_err();
        assert!(short.message.contains("shorter than its declared byteLength 11"), "{}", short.message);
        let long = read_referenced_buffer(&gltf, "b.bin", 6, &policy).unwrap_err();
        assert!(long.message.contains("longer than its declared byteLength 6"), "{}", long.message);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused_without_reading() {
        let e = read_input(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("a character device, not a regular file"), "{e}");
        let e = read_input(Path::new("/")).unwrap_err().to_string();
        assert!(e.contains("a directory"), "{e}");
    }
}
