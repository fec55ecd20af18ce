// Khronos's glTF validator on files: `node tests/validate_gltf.js FILE...` prints, per file, one JSON
// line of its report's issue counts and messages. NODE_PATH (or .ci/gltf-validator/node_modules)
// must hold the npm package gltf-validator, which .ci/run installs.
const fs = require("fs");
const path = require("path");
let validator;
try {
  validator = require("gltf-validator");
} catch (e) {
  validator = require(path.join(__dirname, "..", ".ci", "gltf-validator", "node_modules", "gltf-validator"));
}
(async () => {
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: path.basename(file),
      maxIssues: 100,
    });
    const issues = report.issues;
    console.log(JSON.stringify({
      file,
      version: report.validatorVersion,
      errors: issues.numErrors,
      warnings: issues.numWarnings,
      infos: issues.numInfos,
      hints: issues.numHints,
      messages: issues.messages.map((m) => `${m.severity} ${m.code} ${m.pointer || ""}: ${m.message}`),
      animations: report.info ? report.info.animationCount : null,
      nodes: report.info ? report.info.nodeCount : null,
    }));
  }
})().catch((e) => { console.error(e); process.exit(1); });
