// npm run build: bundles the page's script and edac plot's renderer from the pinned packages
// (package-lock.json) into dist/, the files edac serves and runs. `node build.mjs OUTDIR` writes
// them elsewhere (the test that dist/ is what the lock file builds).
import {build} from "esbuild";

const outdir = process.argv[2] ?? "dist";
const common = {bundle: true, minify: true, legalComments: "eof", logLevel: "warning", charset: "utf8"};
await build({...common, entryPoints: ["src/dashboard.js"], outfile: `${outdir}/dashboard.js`, format: "iife", platform: "browser", target: "es2020"});
await build({...common, entryPoints: ["src/plot_cli.js"], outfile: `${outdir}/plot.mjs`, format: "esm", platform: "node", target: "node18"});
