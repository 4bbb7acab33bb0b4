// PPM's row of face fluxes, compiled apart from the other schemes' (scheme.cpp): with -fno-trapping-math GCC 12
// if-converts its limiter's branches and the row ran 10 % slower (1.31e8 -> 1.18e8 cell-stage/s at 128^3, 2
// threads); the limited PLM schemes and WENO5 gain from it (fv/CMakeLists.txt).
#include "fv/pencil_flux.hpp"
#include "fv/reconstruction.hpp"

namespace masslab::fv {

template void face_row_fluxes<Ppm>(const double*, std::ptrdiff_t, int, const double*, double, double*);

}  // namespace masslab::fv
