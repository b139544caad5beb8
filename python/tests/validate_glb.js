// Validates a .glb with the Khronos glTF validator; prints its report, exits 1 on errors.
const fs = require("fs");
const validator = require("gltf-validator");
const path = process.argv[2];
validator
  .validateBytes(new Uint8Array(fs.readFileSync(path)))
  .then((report) => {
    console.log(JSON.stringify(report.issues));
    process.exit(report.issues.numErrors === 0 ? 0 : 1);
  })
  .catch((e) => {
    console.error(e);
    process.exit(2);
  });
