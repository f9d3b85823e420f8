// Runs the Khronos glTF validator on one file and prints its issue counts as JSON.
// Usage: NODE_PATH=.tools/node_modules node tests/validate_gltf.js FILE
const fs = require("fs");
const validator = require("gltf-validator");

const file = process.argv[2];
const bytes = new Uint8Array(fs.readFileSync(file));
validator.validateBytes(bytes, { uri: file })
  .then((report) => {
    const issues = report.issues;
    console.log(JSON.stringify({ errors: issues.numErrors, warnings: issues.numWarnings,
                                 messages: issues.messages.slice(0, 10) }));
  })
  .catch((error) => { console.error(String(error)); process.exit(2); });
