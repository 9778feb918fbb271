// Print the Khronos glTF validator's JSON report for one .glb/.gltf file.
// Usage: node tests/io/validate_gltf.mjs FILE   (needs: npm install -g gltf-validator)
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { execSync } from "node:child_process";
import path from "node:path";

const require = createRequire(import.meta.url);
let validator;
try {
  validator = require("gltf-validator");
} catch {
  const root = execSync("npm root -g").toString().trim();
  validator = require(path.join(root, "gltf-validator"));
}
const file = process.argv[2];
const report = await validator.validateBytes(new Uint8Array(readFileSync(file)), {
  uri: path.basename(file),
  externalResourceFunction: (uri) =>
    Promise.resolve(new Uint8Array(readFileSync(path.join(path.dirname(file), decodeURIComponent(uri))))),
});
console.log(JSON.stringify(report));
