// edac plot's renderer, run by the edac binary as `node plot.mjs INPUT.json OUTPUT.svg`: the
// dashboard's curve figure drawn on a server-side DOM (linkedom) and written as a standalone SVG.
import {readFileSync, writeFileSync} from "node:fs";
import {parseHTML} from "linkedom";
import {curveFigure} from "./curve_figure.js";

const [input, output] = process.argv.slice(2);
if (!input || !output) {
  process.stderr.write("usage: node plot.mjs CURVE_DATA.json OUT.svg\n");
  process.exit(2);
}
const data = JSON.parse(readFileSync(input, "utf8"));
const {document} = parseHTML("<!doctype html><html><body></body></html>");
const svg = curveFigure(data, {document, width: data.width ?? 760, height: data.height ?? 420});
svg.setAttribute("xmlns", "http://www.w3.org/2000/svg");
writeFileSync(output, `<?xml version="1.0" encoding="UTF-8"?>\n${svg.outerHTML}\n`);
