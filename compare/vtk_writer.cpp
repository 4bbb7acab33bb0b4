// VTK XML ImageData / PolyData / Collection documents, inline DataArrays in base64 binary or 17-digit ASCII,
// or (ImageData) appended raw. Binary layout per array: base64( UInt64 byte count | raw values ), one stream,
// as vtkXMLWriter writes it; appended raw: the same count and values unencoded, after a '_' that marks the
// start.
#include "compare/vtk_writer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace masslab::compare {
namespace {

constexpr const char* kByteOrder = std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Base64 of n bytes written at o (4 characters per 3 bytes, '=' padding at the end); returns the end.
char* base64_block(char* o, const unsigned char* b, std::size_t n) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::size_t i = 0;
  for (; i + 3 <= n; i += 3, o += 4) {
    const std::uint32_t v = (std::uint32_t{b[i]} << 16) | (std::uint32_t{b[i + 1]} << 8) | b[i + 2];
    o[0] = kAlphabet[(v >> 18) & 63];
    o[1] = kAlphabet[(v >> 12) & 63];
    o[2] = kAlphabet[(v >> 6) & 63];
    o[3] = kAlphabet[v & 63];
  }
  const std::size_t rest = n - i;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t{b[i]} << 16;
    if (rest == 2) v |= std::uint32_t{b[i + 1]} << 8;
    o[0] = kAlphabet[(v >> 18) & 63];
    o[1] = kAlphabet[(v >> 12) & 63];
    o[2] = rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    o[3] = '=';
    o += 4;
  }
  return o;
}

// base64_block over n bytes in pieces of kBase64Piece (a multiple of 3) split over the threads: the same
// characters (a 256^3 field is 179 MB of base64: 0.5 s on one thread).
char* base64_parallel(char* o, const unsigned char* b, std::size_t n) {
  constexpr std::size_t kBase64Piece = std::size_t{3} << 18;
  constexpr std::size_t kPieceOut = kBase64Piece / 3 * 4;
  const long whole = static_cast<long>(n / kBase64Piece);
#pragma omp parallel for schedule(static) if (whole >= 2)
  for (long p = 0; p < whole; ++p)
    base64_block(o + static_cast<std::size_t>(p) * kPieceOut, b + static_cast<std::size_t>(p) * kBase64Piece,
                 kBase64Piece);
  const std::size_t done = static_cast<std::size_t>(whole) * kBase64Piece;
  return base64_block(o + static_cast<std::size_t>(whole) * kPieceOut, b + done, n - done);
}

// Appends base64(head | data) to out, written in place (a 48^3 field is 1.2 MB of base64): head's bytes
// and the first data bytes that complete its last group of three are encoded from a small buffer, the rest
// of data straight from where it lies.
void append_base64(std::string& out, const unsigned char* head, std::size_t head_size, const unsigned char* data,
                   std::size_t data_size) {
  const std::size_t at = out.size();
  out.resize(at + (head_size + data_size + 2) / 3 * 4);
  unsigned char first[16];
  const std::size_t borrowed = std::min((3 - head_size % 3) % 3, data_size);
  std::memcpy(first, head, head_size);
  if (borrowed > 0) std::memcpy(first + head_size, data, borrowed);
  char* o = base64_block(out.data() + at, first, head_size + borrowed);
  base64_parallel(o, data + borrowed, data_size - borrowed);
}

std::string format_value(double v) {
  return fmt::format("{:.17g}", v);
}
std::string format_value(std::int64_t v) {
  return fmt::format("{}", v);
}

// Appends one inline <DataArray> element to out (in place: a 256^3 field's element is 179 MB); `values` are
// tuples of `components` laid out contiguously.
template <class T>
void append_data_array(std::string& out, const char* type, const std::string& name, int components,
                       const std::vector<T>& values, VtkEncoding encoding, const std::string& indent,
                       bool number_of_tuples = false) {
  out += fmt::format("{}<DataArray type=\"{}\" Name=\"{}\"", indent, type, xml_escape(name));
  if (components != 1) out += fmt::format(" NumberOfComponents=\"{}\"", components);
  if (number_of_tuples) out += fmt::format(" NumberOfTuples=\"{}\"", values.size() / components);
  if (encoding == VtkEncoding::kBinary) {
    out += " format=\"binary\">\n" + indent + "  ";
    const auto count = static_cast<std::uint64_t>(values.size() * sizeof(T));
    unsigned char count_bytes[sizeof count];
    std::memcpy(count_bytes, &count, sizeof count);
    out.reserve(out.size() + (sizeof count + count + 2) / 3 * 4 + indent.size() + 16);
    append_base64(out, count_bytes, sizeof count, reinterpret_cast<const unsigned char*>(values.data()), count);
    out += '\n';
  } else {
    out += " format=\"ascii\">\n";
    // Six values a line keeps the file readable and lines short.
    for (std::size_t i = 0; i < values.size(); ++i) {
      out += (i % 6 == 0) ? indent + "  " : " ";
      out += format_value(values[i]);
      if (i % 6 == 5 || i + 1 == values.size()) out += '\n';
    }
  }
  out += indent + "</DataArray>\n";
}

std::string file_head(const char* type) {
  return fmt::format(
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"{}\" version=\"1.0\" byte_order=\"{}\" "
      "header_type=\"UInt64\">\n",
      type, kByteOrder);
}

void append_time_field(std::string& out, double time, VtkEncoding encoding) {
  out += "    <FieldData>\n";
  append_data_array(out, "Float64", "TimeValue", 1, std::vector<double>{time}, encoding, "      ", true);
  out += "    </FieldData>\n";
}

template <class Fields>  // NamedField or FieldView
void check_sizes(const Fields& fields, std::size_t expected, const char* what) {
  for (const auto& [name, values] : fields)
    if (values.size() != expected)
      throw std::invalid_argument(
          fmt::format("VTK output: field '{}' has {} values, expected {} (one per {})", name, values.size(),
                      expected, what));
}

// <ImageData ...> up to and including <CellData ...>: the extents, origin and spacing of `grid`, its time.
template <int D>
std::string vti_head(const core::Grid<D>& grid, const std::string& first_field, double time) {
  std::string extent, origin, spacing;
  for (int a = 0; a < 3; ++a) {
    const char* sep = a == 0 ? "" : " ";
    // A block of a larger grid (one rank's piece of a .pvti) keeps the global origin: its extent is offset.
    extent += fmt::format("{}{} {}", sep, a < D ? grid.first()[a] : 0, a < D ? grid.first()[a] + grid.cells(a) : 0);
    origin += fmt::format("{}{}", sep, format_value(a < D ? grid.lo()[a] : 0.0));
    spacing += fmt::format("{}{}", sep, format_value(a < D ? grid.dx()[a] : 1.0));
  }
  std::string doc = file_head("ImageData");
  doc +=
      fmt::format("  <ImageData WholeExtent=\"{}\" Origin=\"{}\" Spacing=\"{}\">\n", extent, origin, spacing);
  append_time_field(doc, time, VtkEncoding::kBinary);
  doc += fmt::format("    <Piece Extent=\"{}\">\n", extent);
  doc += "      <PointData>\n      </PointData>\n";
  doc += first_field.empty() ? "      <CellData>\n"
                             : fmt::format("      <CellData Scalars=\"{}\">\n", xml_escape(first_field));
  return doc;
}

constexpr const char* kVtiTail = "      </CellData>\n    </Piece>\n  </ImageData>\n";

}  // namespace

template <int D>
void write_vti_appended(std::ostream& out, const core::Grid<D>& grid,
                        const std::vector<FieldView>& cell_fields, double time) {
  check_sizes(cell_fields, grid.interior_size(), "cell");
  std::string doc = vti_head(grid, cell_fields.empty() ? std::string() : cell_fields.front().first, time);
  std::uint64_t offset = 0;  // of each array in the appended data: its UInt64 byte count, then its bytes
  for (const auto& [name, values] : cell_fields) {
    doc +=
        fmt::format("        <DataArray type=\"Float64\" Name=\"{}\" format=\"appended\" offset=\"{}\"/>\n",
                    xml_escape(name), offset);
    offset += sizeof(std::uint64_t) + values.size_bytes();
  }
  doc += kVtiTail;
  doc += "  <AppendedData encoding=\"raw\">\n   _";
  out.write(doc.data(), static_cast<std::streamsize>(doc.size()));
  for (const auto& [name, values] : cell_fields) {
    const auto count = static_cast<std::uint64_t>(values.size_bytes());
    out.write(reinterpret_cast<const char*>(&count), sizeof count);
    out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(count));
  }
  out << "\n  </AppendedData>\n</VTKFile>\n";
}

template <int D>
std::string vti_document(const core::Grid<D>& grid, const std::vector<NamedField>& cell_fields, double time,
                         VtkEncoding encoding) {
  check_sizes(cell_fields, grid.interior_size(), "cell");
  if (encoding == VtkEncoding::kAppendedRaw) {
    std::vector<FieldView> views;
    for (const auto& [name, values] : cell_fields) views.emplace_back(name, values);
    std::ostringstream out;
    write_vti_appended<D>(out, grid, views, time);
    return std::move(out).str();
  }
  std::string doc = vti_head(grid, cell_fields.empty() ? std::string() : cell_fields.front().first, time);
  doc.reserve(4096 + cell_fields.size() * ((grid.interior_size() * sizeof(double) + 10) / 3 * 4 + 256));
  for (const auto& [name, values] : cell_fields)
    append_data_array(doc, "Float64", name, 1, values, encoding, "        ");
  doc += kVtiTail;
  doc += "</VTKFile>\n";
  return doc;
}

template <int D>
std::string vtp_document(const std::vector<core::Vec<D>>& points, const std::vector<NamedField>& point_fields,
                         double time, VtkEncoding encoding) {
  if (encoding == VtkEncoding::kAppendedRaw)
    throw std::invalid_argument("VTK output: PolyData is written inline (binary or ascii), not appended");
  const std::size_t n = points.size();
  check_sizes(point_fields, n, "point");
  std::vector<double> xyz;
  xyz.reserve(3 * n);
  for (const auto& p : points)
    for (int a = 0; a < 3; ++a) xyz.push_back(a < D ? p[a] : 0.0);
  std::vector<std::int64_t> connectivity(n), offsets(n);
  for (std::size_t j = 0; j < n; ++j) {
    connectivity[j] = static_cast<std::int64_t>(j);
    offsets[j] = static_cast<std::int64_t>(j + 1);
  }
  std::string doc = file_head("PolyData");
  doc += "  <PolyData>\n";
  append_time_field(doc, time, encoding);
  doc += fmt::format(
      "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
      "NumberOfPolys=\"0\">\n",
      n, n);
  doc += point_fields.empty()
             ? "      <PointData>\n"
             : fmt::format("      <PointData Scalars=\"{}\">\n", xml_escape(point_fields.front().first));
  for (const auto& [name, values] : point_fields)
    append_data_array(doc, "Float64", name, 1, values, encoding, "        ");
  doc += "      </PointData>\n      <CellData>\n      </CellData>\n";
  doc += "      <Points>\n";
  append_data_array(doc, "Float64", "Points", 3, xyz, encoding, "        ");
  doc += "      </Points>\n      <Verts>\n";
  append_data_array(doc, "Int64", "connectivity", 1, connectivity, encoding, "        ");
  append_data_array(doc, "Int64", "offsets", 1, offsets, encoding, "        ");
  doc += "      </Verts>\n";
  doc += "    </Piece>\n  </PolyData>\n</VTKFile>\n";
  return doc;
}

template <int D>
std::string pvti_document(const core::Grid<D>& global, const std::vector<VtiPiece<D>>& pieces,
                          const std::vector<std::string>& cell_fields) {
  auto extent = [](const core::Index<D>& first, const core::Index<D>& cells) {
    std::string e;
    for (int a = 0; a < 3; ++a)
      e += fmt::format("{}{} {}", a ? " " : "", a < D ? first[a] : 0, a < D ? first[a] + cells[a] : 0);
    return e;
  };
  std::string origin, spacing;
  for (int a = 0; a < 3; ++a) {
    origin += fmt::format("{}{}", a ? " " : "", format_value(a < D ? global.lo()[a] : 0.0));
    spacing += fmt::format("{}{}", a ? " " : "", format_value(a < D ? global.dx()[a] : 1.0));
  }
  std::string doc = file_head("PImageData");
  doc += fmt::format("  <PImageData WholeExtent=\"{}\" GhostLevel=\"0\" Origin=\"{}\" Spacing=\"{}\">\n",
                     extent(core::Index<D>{}, global.global_cells()), origin, spacing);
  doc += "    <PPointData>\n    </PPointData>\n";
  doc += cell_fields.empty() ? "    <PCellData>\n"
                             : fmt::format("    <PCellData Scalars=\"{}\">\n", xml_escape(cell_fields.front()));
  for (const auto& name : cell_fields)
    doc += fmt::format("      <PDataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"1\"/>\n",
                       xml_escape(name));
  doc += "    </PCellData>\n";
  for (const auto& p : pieces)
    doc += fmt::format("    <Piece Extent=\"{}\" Source=\"{}\"/>\n", extent(p.first, p.cells), xml_escape(p.file));
  doc += "  </PImageData>\n</VTKFile>\n";
  return doc;
}

std::string pvd_document(const std::vector<std::pair<double, std::string>>& entries) {
  std::string doc = fmt::format(
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"{}\">\n",
      kByteOrder);
  doc += "  <Collection>\n";
  for (const auto& [t, file] : entries)
    doc += fmt::format("    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n", format_value(t),
                       xml_escape(file));
  doc += "  </Collection>\n</VTKFile>\n";
  return doc;
}

template std::string vti_document<1>(const core::Grid<1>&, const std::vector<NamedField>&, double,
                                     VtkEncoding);
template std::string vti_document<2>(const core::Grid<2>&, const std::vector<NamedField>&, double,
                                     VtkEncoding);
template std::string vti_document<3>(const core::Grid<3>&, const std::vector<NamedField>&, double,
                                     VtkEncoding);
template void write_vti_appended<1>(std::ostream&, const core::Grid<1>&, const std::vector<FieldView>&,
                                    double);
template void write_vti_appended<2>(std::ostream&, const core::Grid<2>&, const std::vector<FieldView>&,
                                    double);
template void write_vti_appended<3>(std::ostream&, const core::Grid<3>&, const std::vector<FieldView>&,
                                    double);
template std::string pvti_document<2>(const core::Grid<2>&, const std::vector<VtiPiece<2>>&,
                                      const std::vector<std::string>&);
template std::string pvti_document<3>(const core::Grid<3>&, const std::vector<VtiPiece<3>>&,
                                      const std::vector<std::string>&);
template std::string vtp_document<1>(const std::vector<core::Vec<1>>&, const std::vector<NamedField>&, double,
                                     VtkEncoding);
template std::string vtp_document<2>(const std::vector<core::Vec<2>>&, const std::vector<NamedField>&, double,
                                     VtkEncoding);
template std::string vtp_document<3>(const std::vector<core::Vec<3>>&, const std::vector<NamedField>&, double,
                                     VtkEncoding);

}  // namespace masslab::compare
