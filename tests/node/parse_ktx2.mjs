// Reads each KTX2 file given with ktx-parse and prints one JSON line per file:
// {"file", "vkFormat", "width", "height", "levels", "levelBytes": [...]}; exits 1 if one fails.
// usage: node tests/node/parse_ktx2.mjs FILE.ktx2...
import { readFile } from "node:fs/promises";
import { read } from "ktx-parse";

let failed = false;
for (const file of process.argv.slice(2)) {
    try {
        const c = read(new Uint8Array(await readFile(file)));
        console.log(JSON.stringify({
            file, vkFormat: c.vkFormat, width: c.pixelWidth, height: c.pixelHeight,
            levels: c.levels.length, levelBytes: c.levels.map((l) => l.levelData.byteLength),
        }));
    } catch (e) {
        failed = true;
        console.log(JSON.stringify({ file, error: String(e) }));
    }
}
process.exit(failed ? 1 : 0);
