// The file format of the pictures a run draws through gnuplot (output.picture_format in a case file).
#pragma once

namespace masslab::core {

// SVG by default: vector, and gnuplot writes it in a few milliseconds, where pngcairo's PNG encoding (libpng's
// filter search and zlib) takes 25 to 45 ms a picture on this project's VM; PNG on request.
enum class PictureFormat { kSvg, kPng };

}  // namespace masslab::core
