// Validates GLB files with Khronos' glTF validator: exit 1 if any has an error or a warning.
// Usage: node validate_gltf.mjs <path to gltf-validator/index.js> file.glb ...
import fs from 'node:fs';
import { createRequire } from 'node:module';

const [validatorPath, ...files] = process.argv.slice(2);
const validator = createRequire(import.meta.url)(validatorPath);
let bad = 0;
for (const file of files) {
  const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)));
  const { numErrors, numWarnings } = report.issues;
  console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings`);
  for (const m of report.issues.messages) console.log(`  ${m.severity} ${m.code} ${m.pointer || ''}: ${m.message}`);
  if (numErrors > 0 || numWarnings > 0) bad += 1;
}
process.exit(bad > 0 ? 1 : 0);
