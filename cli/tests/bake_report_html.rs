//! `report.html` opens in headless Chromium without a console message and every picture in it
//! decodes. Needs Debian's `chromium` (`.ci/run` installs it); without it the test skips, or fails
//! under `KILN_REQUIRE_SHARED=1`.

mod support;
use std::process::Command;
use support::*;

fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser"]
        .into_iter()
        .find(|c| Command::new(c).arg("--version").output().map(|o| o.status.success()).unwrap_or(false))
}

#[test]
fn report_html_loads_without_console_errors_and_every_picture_decodes() {
    let Some(browser) = chromium().or_else(|| missing("chromium (apt-get install -y chromium)")) else {
        return;
    };
    let dir = scratch("html");
    std::fs::copy(fixtures().join("crate/crate_low.obj"), dir.join("low.obj")).unwrap();
    let img = support::example_asset::wood_albedo(64);
    let png = kiln_bake::io::image::encode_png(&img, kiln_bake::io::image::BitDepth::Eight).unwrap();
    std::fs::write(dir.join("wood.png"), png).unwrap();
    write(
        &dir,
        "box.bake.toml",
        "schema = 1\nname = \"box <&> 'q'\"\n[inputs]\nlow = \"low.obj\"\n[atlas]\nuse_existing_uvs = true\n\
         [[textures]]\nfile = \"wood.png\"\nrole = \"albedo\"\nquality = \"fast\"\nformat = \"bc1\"\n\
         [[textures]]\nname = \"mask\"\nfile = \"wood.png\"\nrole = \"mask\"\nquality = \"fast\"\n",
    );
    run_expect(&dir, &["bake", "."], 0);
    let html_path = dir.join("out/box <&> 'q'/report.html");
    let html = std::fs::read_to_string(&html_path).unwrap();
    let img_tags = html.matches("<img ").count();
    assert_eq!(img_tags, 2 * 7, "two textures of 7 levels (64² → 1²)");
    assert!(!html.contains("http://") && !html.contains("https://"), "self-contained");

    let profile = dir.join("chromium-profile");
    let url = format!("file://{}", html_path.display()).replace(' ', "%20").replace('\'', "%27");
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=10000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&out.stdout);
    let log = String::from_utf8_lossy(&out.stderr);
    let console: Vec<&str> = log.lines().filter(|l| l.contains("CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:#?}");
    let check = dom
        .split("id=\"image-check\"")
        .nth(1)
        .unwrap_or_else(|| panic!("no #image-check in the DOM:\n{dom}"));
    let attr = |name: &str| -> usize {
        let rest =
            check.split(&format!("{name}=\"")).nth(1).unwrap_or_else(|| panic!("{name} missing: {check}"));
        rest.split('"').next().unwrap().parse().unwrap()
    };
    assert_eq!(attr("data-failed"), 0, "{check}");
    assert_eq!(attr("data-decoded"), img_tags, "{check}");
    assert!(dom.contains("box &lt;&amp;&gt; 'q'"), "the name is shown escaped");
}
