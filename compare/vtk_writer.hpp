// VTK XML documents for ParaView (DESIGN.md section 6): ImageData (.vti) for 2D/3D cell fields, PolyData
// (.vtp) for particles, Collection (.pvd) for a time series; each dataset carries its time in a FieldData
// array `TimeValue`. Format reference: "VTK File Formats" (docs.vtk.org), XML File Formats: ImageData,
// PolyData, Collection (PVD).
#pragma once

#include <ostream>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/grid.hpp"
#include "core/vec.hpp"

namespace masslab::compare {

// DataArray encoding. kBinary (the default) is inline base64 of a UInt64 byte count followed by the raw
// doubles in host byte order (declared in byte_order), encoded as one stream as vtkXMLWriter does: every
// double (NaN, infinities and subnormals included) comes back bit for bit. kAscii prints {:.17g}: readable by
// eye and exact for every finite double (subnormals included), but VTK 9.1 reads "-inf" back as +inf and
// drops NaN signs and payloads, so non-finite values need kBinary. kAppendedRaw (.vti only) puts the same
// count and bytes unencoded in one <AppendedData encoding="raw"> section after the XML, each array at its
// offset: a quarter smaller than base64 and written straight from the fields (a 256^3 field is 134 MB).
enum class VtkEncoding { kBinary, kAscii, kAppendedRaw };

// A named array with one value per cell (or per point).
using NamedField = std::pair<std::string, std::vector<double>>;
// The same, viewing values that live elsewhere.
using FieldView = std::pair<std::string, std::span<const double>>;

// ImageData over the interior cells of `grid`: WholeExtent in point indices 0..n per axis (first .. first + n
// for a block of a larger grid, Grid::is_block) (axes past D have
// extent 0 0, origin 0 and spacing 1), Origin = lo, Spacing = dx, one Float64 CellData array per field in
// x-fastest order (Grid::for_each_cell). Throws std::invalid_argument when a field does not hold
// grid.interior_size() values.
template <int D>
std::string vti_document(const core::Grid<D>& grid, const std::vector<NamedField>& cell_fields, double time,
                         VtkEncoding encoding = VtkEncoding::kBinary);

// vti_document's ImageData with kAppendedRaw arrays, written to `out` as it goes (no copy of the fields).
template <int D>
void write_vti_appended(std::ostream& out, const core::Grid<D>& grid,
                        const std::vector<FieldView>& cell_fields, double time);

// One rank's piece of a distributed field: its cells first .. first + cells - 1, in `file` (relative to the
// .pvti), written by vti_document on that rank's block grid.
template <int D>
struct VtiPiece {
  core::Index<D> first{}, cells{};
  std::string file;
};

// Parallel ImageData (.pvti) over `global`'s whole extent: the cell arrays' names and one Piece per rank, in
// rank order. Format reference: "VTK File Formats", Parallel File Formats (PImageData).
template <int D>
std::string pvti_document(const core::Grid<D>& global, const std::vector<VtiPiece<D>>& pieces,
                          const std::vector<std::string>& cell_fields);

// PolyData with one vertex cell per point (so ParaView draws them), Points zero-padded to 3 components, and
// one Float64 PointData array per field. Throws std::invalid_argument when a field does not hold one value
// per point, or for kAppendedRaw.
template <int D>
std::string vtp_document(const std::vector<core::Vec<D>>& points, const std::vector<NamedField>& point_fields,
                         double time, VtkEncoding encoding = VtkEncoding::kBinary);

// Collection (.pvd): one DataSet per (time, file name relative to the .pvd) entry, in the order given.
std::string pvd_document(const std::vector<std::pair<double, std::string>>& entries);

}  // namespace masslab::compare
