//! `report.html`: one self-contained page per baked asset (no external file, script or font;
//! every picture a `data:image/png;base64` URI) with the atlas layout, every baked map and mip
//! level as thumbnails, the figures and the gates' table.
//!
//! A small inline script checks on load that every picture decoded and writes the count into
//! `#image-check` (`data-decoded`, `data-failed`), so a person sees at a glance, and a headless
//! browser test can read it back from the DOM.

use crate::report::{AssetReport, GateResult, TextureOutput};
use base64::Engine;
use std::fmt::Write;

/// A picture for the page.
#[derive(Debug, Clone)]
pub struct Picture {
    /// Group it is shown in (`atlas`, a map or texture name).
    pub group: String,
    /// Caption under it (`level 0 · 1024×1024`).
    pub caption: String,
    /// PNG bytes.
    pub png: Vec<u8>,
}

/// Escapes text for HTML element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

const STYLE: &str = "body{font:14px/1.45 system-ui,sans-serif;margin:2em;color:#222;background:#fafafa}\
h1{margin:0 0 .2em}h2{margin-top:1.6em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left}\
th{background:#eee}.pass{color:#176917;font-weight:600}.fail{color:#b00020;font-weight:600}\
.row{display:flex;flex-wrap:wrap;gap:12px;align-items:flex-end}\
figure{margin:0;background:#fff;border:1px solid #ddd;padding:6px}\
figure img{display:block;image-rendering:pixelated;background:repeating-conic-gradient(#ddd 0 25%,#fff 0 50%) 0 0/16px 16px}\
figcaption{font-size:12px;color:#555;margin-top:4px}.muted{color:#777}";

const SCRIPT: &str = "window.addEventListener('load',function(){var imgs=document.images,ok=0,bad=0;\
for(var i=0;i<imgs.length;i++){if(imgs[i].complete&&imgs[i].naturalWidth>0){ok++}else{bad++}}\
var el=document.getElementById('image-check');el.setAttribute('data-decoded',ok);\
el.setAttribute('data-failed',bad);el.textContent=bad?bad+' of '+imgs.length+' pictures failed to decode':\
'all '+ok+' pictures decoded';el.className=bad?'fail':'pass';});";

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map(|v| format!("{v:.digits$}")).unwrap_or_else(|| "—".into())
}

fn texture_row(out: &mut String, name: &str, t: &TextureOutput) {
    let _ = write!(
        out,
        "<tr><td>{}</td><td>{}</td><td>{}{}</td><td>{}×{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{:.3}</td></tr>",
        escape(name),
        escape(&t.file),
        escape(&t.format),
        if t.srgb { " (sRGB)" } else { "" },
        t.width,
        t.height,
        t.levels,
        fmt_opt(t.psnr_db, 2),
        fmt_opt(t.angular_error_deg, 3),
        t.mips_seconds,
        t.encode_seconds
    );
}

fn gates_table(out: &mut String, gates: &[GateResult]) {
    if gates.is_empty() {
        out.push_str("<p class=muted>No gate applies to this asset.</p>");
        return;
    }
    out.push_str("<table><tr><th>gate</th><th>subject</th><th>value</th><th>limit</th><th>result</th></tr>");
    for g in gates {
        let _ = write!(
            out,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class={}>{}</td></tr>",
            escape(&g.gate),
            escape(&g.subject),
            escape(&g.value),
            escape(&g.limit),
            if g.passed { "pass" } else { "fail" },
            if g.passed { "pass" } else { "FAIL" }
        );
    }
    out.push_str("</table>");
}

/// Renders the page.
pub fn render(report: &AssetReport, pictures: &[Picture]) -> String {
    let mut o = String::new();
    let failed = report.gates.iter().filter(|g| !g.passed).count();
    let _ = write!(
        o,
        "<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>kiln · {name}</title>\
         <meta name=viewport content='width=device-width,initial-scale=1'><style>{STYLE}</style></head><body>\
         <h1>{name}</h1><p class=muted>kiln {ver} · config {cfg} · input hash <code>{hash}</code></p>\
         <p>Baked in {secs:.2} s · gates: <span class={cls}>{gates}</span> · <span id=image-check>checking pictures…</span></p>",
        name = escape(&report.asset),
        ver = escape(&report.kiln_version),
        cfg = escape(&report.config),
        hash = escape(&report.input_hash[..report.input_hash.len().min(16)]),
        secs = report.bake_seconds,
        cls = if failed == 0 { "pass" } else { "fail" },
        gates = if report.gates.is_empty() {
            "none".to_string()
        } else if failed == 0 {
            format!("all {} passed", report.gates.len())
        } else {
            format!("{failed} of {} failed", report.gates.len())
        },
    );

    o.push_str("<h2>Gates</h2>");
    gates_table(&mut o, &report.gates);

    o.push_str("<h2>Figures</h2><table><tr><th>stage</th><th>seconds</th></tr>");
    for s in &report.stages {
        let _ = write!(o, "<tr><td>{}</td><td>{:.3}</td></tr>", escape(&s.stage), s.seconds);
    }
    o.push_str("</table>");
    if let Some(m) = &report.mesh {
        let _ = write!(
            o,
            "<p>Mesh <code>{}</code>: {} vertices, {} triangles.</p>",
            escape(&m.file),
            m.vertices,
            m.triangles
        );
    }
    if let Some(a) = &report.atlas {
        let _ = write!(
            o,
            "<table><tr><th>atlas</th><th>resolution</th><th>padding</th><th>charts</th><th>utilization</th>\
             <th>L2 stretch</th><th>L∞ stretch</th><th>seam ratio</th><th>vertices (× input)</th><th>overlaps</th><th>min padding</th></tr>\
             <tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr></table>",
            if a.generated { "generated" } else { "input UVs" },
            a.resolution,
            a.padding,
            a.charts.map(|c| c.to_string()).unwrap_or_else(|| "—".into()),
            fmt_opt(a.utilization, 3),
            fmt_opt(a.stretch_l2, 3),
            fmt_opt(a.stretch_linf, 3),
            fmt_opt(a.seam_ratio, 3),
            match (a.vertices, a.vertex_ratio) {
                (Some(v), Some(r)) => format!("{v} ({r:.2}×)"),
                _ => "—".into(),
            },
            a.overlaps.map(|c| c.to_string()).unwrap_or_else(|| "—".into()),
            fmt_opt(a.min_padding, 1),
        );
    }
    if !report.maps.is_empty() {
        o.push_str(
            "<table><tr><th>map</th><th>resolution</th><th>coverage</th><th>NaN texels</th><th>miss %</th>\
             <th>rays</th><th>bake s</th></tr>",
        );
        for m in &report.maps {
            let _ = write!(
                o,
                "<tr><td>{}</td><td>{}</td><td>{:.3}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td></tr>",
                escape(&m.name),
                m.resolution,
                m.coverage,
                m.nan_texels,
                fmt_opt(m.miss_percent, 3),
                m.rays.map(|r| r.to_string()).unwrap_or_else(|| "—".into()),
                m.bake_seconds
            );
        }
        o.push_str("</table>");
    }
    let textures: Vec<(&str, &TextureOutput)> = report
        .maps
        .iter()
        .filter_map(|m| m.texture.as_ref().map(|t| (m.name.as_str(), t)))
        .chain(report.textures.iter().filter_map(|t| t.texture.as_ref().map(|x| (t.name.as_str(), x))))
        .collect();
    if !textures.is_empty() {
        o.push_str(
            "<table><tr><th>texture</th><th>file</th><th>format</th><th>size</th><th>levels</th><th>PSNR dB</th>\
             <th>angular error °</th><th>mips s</th><th>encode s</th></tr>",
        );
        for (name, t) in textures {
            texture_row(&mut o, name, t);
        }
        o.push_str("</table>");
    }
    if !report.warnings.is_empty() {
        o.push_str("<h2>Warnings</h2><ul>");
        for w in &report.warnings {
            let _ = write!(o, "<li>{}</li>", escape(w));
        }
        o.push_str("</ul>");
    }

    let mut groups: Vec<&str> = Vec::new();
    for p in pictures {
        if !groups.contains(&p.group.as_str()) {
            groups.push(&p.group);
        }
    }
    for g in groups {
        let _ = write!(o, "<h2>{}</h2><div class=row>", escape(g));
        for p in pictures.iter().filter(|p| p.group == g) {
            let (w, h) = png_size(&p.png).unwrap_or((0, 0));
            // Thumbnails: at most 256 px wide on the page, small levels magnified to 64 px.
            let shown = w.clamp(64, 256);
            let _ = write!(
                o,
                "<figure><img width={shown} height={} alt='{}' src='data:image/png;base64,{}'><figcaption>{}</figcaption></figure>",
                (shown as u64 * h as u64 / w.max(1) as u64).max(1),
                escape(&p.caption),
                base64::engine::general_purpose::STANDARD.encode(&p.png),
                escape(&p.caption)
            );
        }
        o.push_str("</div>");
    }
    let _ = writeln!(o, "<script>{SCRIPT}</script></body></html>");
    o
}

/// Width and height from a PNG's IHDR.
fn png_size(png: &[u8]) -> Option<(u32, u32)> {
    if png.len() < 24 || &png[..8] != b"\x89PNG\r\n\x1a\n" {
        return None;
    }
    let w = u32::from_be_bytes(png[16..20].try_into().ok()?);
    let h = u32::from_be_bytes(png[20..24].try_into().ok()?);
    Some((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_in_names() {
        assert_eq!(escape("<a href='x'>&\""), "&lt;a href=&#39;x&#39;&gt;&amp;&quot;");
    }

    #[test]
    fn page_embeds_pictures_and_has_no_external_reference() {
        let img = kiln_bake::Image::new(4, 2, 1, kiln_bake::ColorSpace::Linear, 0.5);
        let png = kiln_bake::io::image::encode_png(&img, kiln_bake::io::image::BitDepth::Eight).unwrap();
        let report = AssetReport { asset: "c<r>ate".into(), input_hash: "ab".into(), ..Default::default() };
        let html = render(
            &report,
            &[Picture { group: "ao".into(), caption: "level 0 · 4×2".into(), png: png.clone() }],
        );
        assert!(html.contains("c&lt;r&gt;ate"));
        assert!(html.contains("<img width=64 height=32"));
        assert!(html.contains(&base64::engine::general_purpose::STANDARD.encode(&png)));
        for external in ["http:", "https:", "src='/", "src=\"", "<link"] {
            assert!(!html.contains(external), "{external}");
        }
    }
}
