// Scheme registry: names to instantiated pencil flux functions and the reconstruction's traits (radius,
// extrapolation degree, linear face stencil, TVD phi_max, divisions a face): adding a scheme is one line here
// and its functor.
#include "fv/scheme.hpp"

#include <stdexcept>

#include "fv/reconstruction.hpp"

namespace masslab::fv {

// PPM's row kernel is compiled in scheme_ppm.cpp, without this file's -fno-trapping-math (fv/CMakeLists.txt):
// its limiter's branches, if-converted, made it 10 % slower.
extern template void face_row_fluxes<Ppm>(const double*, std::ptrdiff_t, int, const double*, double, double*);

namespace {

template <class R>
SchemeInfo entry(const char* name) {
  return SchemeInfo{
      name,          R::kRadius,           R::kExtrapolationDegree, R::linear_face(), R::fallback_faces(),
      R::kTvdPhiMax, R::kDivisionsPerFace, &face_row_fluxes<R>};
}

const std::vector<SchemeInfo>& schemes() {
  static const std::vector<SchemeInfo> list = {
      // immutable table
      entry<Donor>("donor"),
      entry<Plm<Unlimited>>("plm-fromm"),
      entry<Plm<Minmod>>("plm-minmod"),
      entry<Plm<MonotonizedCentral>>("plm-mc"),
      entry<Plm<VanLeer>>("plm-vanleer"),
      entry<Plm<Superbee>>("plm-superbee"),
      entry<Ppm>("ppm"),
      entry<Weno5JS>("weno5js"),
      entry<Weno5Z>("weno5z"),
      entry<Upwind5>("upwind5"),
  };
  return list;
}

}  // namespace

const SchemeInfo& scheme_info(const std::string& name) {
  for (const auto& s : schemes())
    if (s.name == name) return s;
  std::string known;
  for (const auto& s : schemes()) known += (known.empty() ? "" : ", ") + s.name;
  throw std::invalid_argument("unknown scheme (known: " + known + ")");
}

std::vector<std::string> scheme_names() {
  std::vector<std::string> out;
  for (const auto& s : schemes()) out.push_back(s.name);
  return out;
}

}  // namespace masslab::fv
