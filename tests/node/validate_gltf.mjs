// Runs the Khronos glTF Validator on each file given and prints one JSON line per file:
// {"file", "errors", "warnings", "infos", "messages": [{"code", "severity", "message", "pointer"}]}.
// External resources (images beside the glb) are read from the file's folder.
// usage: node tests/node/validate_gltf.mjs FILE.glb...
import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

for (const file of process.argv.slice(2)) {
    const data = new Uint8Array(await readFile(file));
    const dir = path.dirname(file);
    const report = await validator.validateBytes(data, {
        uri: path.basename(file),
        maxIssues: 1000,
        externalResourceFunction: (uri) =>
            readFile(path.join(dir, decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
    });
    const severities = ["error", "warning", "info", "hint"];
    console.log(JSON.stringify({
        file,
        errors: report.issues.numErrors,
        warnings: report.issues.numWarnings,
        infos: report.issues.numInfos,
        messages: report.issues.messages.map((m) => ({
            code: m.code, severity: severities[m.severity], message: m.message, pointer: m.pointer,
        })),
    }));
}
