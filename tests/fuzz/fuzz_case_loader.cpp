// libFuzzer entry point: arbitrary bytes as a case file through core::load_case_text (TOML, the common keys,
// Case<dim> with its profile and velocity expressions) and the [fv], [strong] and [sph] settings readers.
// InputError is the documented refusal; any other exception, a crash or a sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <variant>

#include "core/case.hpp"
#include "core/errors.hpp"
#include "fv/fv_settings.hpp"
#include "fv/strong_settings.hpp"
#include "sph/sph_settings.hpp"

namespace {

// Each reader on its own: a refusal by one still lets the others read their tables.
template <int D>
void read_solver_settings(const masslab::core::Case<D>& c) {
  namespace core = masslab::core;
  try {
    core::CaseSource source = c.source;
    (void)masslab::fv::read_fv_settings(c, source);
  } catch (const core::InputError&) {
  }
  try {
    core::CaseSource source = c.source;
    (void)masslab::fv::parse_strong_settings(c, source);
  } catch (const core::InputError&) {
  }
  try {
    core::CaseSource source = c.source;
    (void)masslab::sph::read_sph_settings(c, source);
  } catch (const core::InputError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto any = masslab::core::load_case_text(text, "fuzz.toml");
    std::visit([](const auto& c) { read_solver_settings(c); }, any);
  } catch (const masslab::core::InputError&) {
  }
  return 0;
}
