// Writes Foxglove's published JSON schemas (npm @foxglove/schemas) as foxglove.<Name>.json files.
// usage: node foxglove_schemas.js NODE_PREFIX OUT_DIR
const path = require("path");
const fs = require("fs");
const [prefix, out] = process.argv.slice(2);
const schemas = require(path.join(prefix, "node_modules", "@foxglove", "schemas", "jsonschema"));
fs.mkdirSync(out, { recursive: true });
for (const [name, schema] of Object.entries(schemas)) {
  fs.writeFileSync(path.join(out, `foxglove.${name}.json`), JSON.stringify(schema));
}
console.log(`${Object.keys(schemas).length} Foxglove schemas written to ${out}`);
