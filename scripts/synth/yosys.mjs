// Run Yosys (the npm package @yowasp/yosys, the official WebAssembly build) on files of the real
// file system: node yosys.mjs SCRIPT.ys FILE... — the files are copied into Yosys's virtual file
// system under their base names, the script runs there, its stdout goes to ours, and any file the
// script writes (write_* commands) comes back into the current directory. Exit status is Yosys's.
// The package is found through NODE_PATH or the directory YOSYS_NPM_DIR (where
// `npm install @yowasp/yosys` was run).
import { readFileSync, writeFileSync } from "node:fs";
import { basename, join } from "node:path";
import { pathToFileURL } from "node:url";

const [script, ...inputs] = process.argv.slice(2);
if (!script) {
  console.error("usage: node yosys.mjs SCRIPT.ys FILE...");
  process.exit(2);
}
const dir = process.env.YOSYS_NPM_DIR;
const mod = dir
  ? await import(pathToFileURL(join(dir, "node_modules/@yowasp/yosys/gen/bundle.js")).href)
  : await import("@yowasp/yosys");
const files = { "script.ys": readFileSync(script, "utf8") };
for (const f of inputs) files[basename(f)] = readFileSync(f);
const out = (bytes) => { if (bytes) process.stdout.write(bytes); };
let result;
try {
  result = await mod.runYosys(["-q", "-s", "script.ys"], files, { stdout: out, stderr: out, decodeASCII: false });
} catch (e) {
  if (e instanceof mod.Exit) {
    process.exit(e.code);
  }
  throw e;
}
for (const [name, content] of Object.entries(result || {})) {
  if (name in files || typeof content === "object" && !(content instanceof Uint8Array)) continue;
  writeFileSync(name, content);
}
