// Exceptions thrown by the library; main() alone maps them to exit codes (2 bad input, 1 numerical failure).
// InputError names the file (with line), the key and the value; NumericalError the step, time and location.
#pragma once

#include <stdexcept>
#include <string>

namespace masslab::core {

class InputError : public std::runtime_error {
 public:
  InputError(std::string where, std::string key, std::string value, const std::string& why)
      : std::runtime_error(compose(where, key, value, why)),
        where_(std::move(where)), key_(std::move(key)), value_(std::move(value)) {}
  const std::string& where() const { return where_; }
  const std::string& key() const { return key_; }
  const std::string& value() const { return value_; }

 private:
  static std::string compose(const std::string& where, const std::string& key, const std::string& value,
                             const std::string& why) {
    std::string s = where.empty() ? std::string() : where + ": ";
    if (!key.empty()) s += key + " = " + (value.empty() ? std::string("(missing)") : value) + ": ";
    return s + why;
  }
  std::string where_, key_, value_;
};

class NumericalError : public std::runtime_error {
 public:
  NumericalError(long step, double time, std::string location, const std::string& why)
      : std::runtime_error("step " + std::to_string(step) + ", t = " + std::to_string(time) + ", " + location +
                           ": " + why),
        step_(step), time_(time) {}
  long step() const { return step_; }
  double time() const { return time_; }

 private:
  long step_;
  double time_;
};

}  // namespace masslab::core
