// The project's one way to draw a learning-curve figure to a file: the dashboard's own figure
// code (web/src/curve_figure.js, bundled as web/dist/plot.mjs) run by Node.js, and for PNG the
// SVG rasterised by rsvg-convert (librsvg). `edac plot` draws through it, and so can any command
// that has curve data (curves.h's format, docs/dashboard.md).
#pragma once
#include <nlohmann/json.hpp>
#include <string>

namespace edac::dashboard {

// Writes the figure of `curve_data` to `out_path` (.svg or .png), atomically: a failure leaves
// any existing file as it was. Throws edac::Error for another extension, when node or
// rsvg-convert is missing (naming the Debian package), or when either fails.
void write_curve_figure(const nlohmann::json& curve_data, const std::string& out_path);

}  // namespace edac::dashboard
