// Boundary kind names, as written in case files.
#include "core/box.hpp"

namespace masslab::core {

std::string to_string(Boundary b) {
  switch (b) {
    case Boundary::kPeriodic: return "periodic";
    case Boundary::kInflow: return "inflow";
    case Boundary::kOutflow: return "outflow";
    case Boundary::kInflowOutflow: return "inflow-outflow";
    case Boundary::kWall: return "wall";
  }
  return "?";
}

}  // namespace masslab::core
