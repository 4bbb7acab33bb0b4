// The tableau catalogue and its linear stability function.
#include "core/butcher_tableau.hpp"

#include <Eigen/LU>
#include <map>
#include <stdexcept>

namespace masslab::core {
namespace {

ButcherTableau make(std::string name, int order, std::vector<std::vector<double>> a, std::vector<double> b,
                    double ssp, int embedded_order = 0, std::vector<double> b_embedded = {}) {
  ButcherTableau t;
  t.name = std::move(name);
  t.order = order;
  const int s = static_cast<int>(b.size());
  t.a = Eigen::MatrixXd::Zero(s, s);
  t.b = Eigen::VectorXd::Map(b.data(), s);
  t.c = Eigen::VectorXd::Zero(s);
  for (int i = 0; i < s; ++i)
    for (int j = 0; j < i; ++j) {
      t.a(i, j) = a[i][j];
      t.c[i] += a[i][j];
    }
  t.ssp_coefficient = ssp;
  t.embedded_order = embedded_order;
  if (!b_embedded.empty()) t.b_embedded = Eigen::VectorXd::Map(b_embedded.data(), s);
  return t;
}

std::map<std::string, ButcherTableau> build_catalogue() {
  std::map<std::string, ButcherTableau> m;
  auto add = [&](ButcherTableau t) { m.emplace(t.name, std::move(t)); };
  add(make("euler", 1, {{}}, {1.0}, 1.0));
  // Heun's method in Shu-Osher form is SSPRK(2,2).
  ButcherTableau ssprk2 = make("ssprk2", 2, {{}, {1.0}}, {0.5, 0.5}, 1.0);
  ssprk2.shu_osher_alpha = {0.0, 0.5};
  ssprk2.shu_osher_beta = {1.0, 0.5};
  add(ssprk2);
  // Shu & Osher 1988, SSPRK(3,3).
  ButcherTableau ssprk3 = make("ssprk3", 3, {{}, {1.0}, {0.25, 0.25}}, {1.0 / 6, 1.0 / 6, 2.0 / 3}, 1.0);
  ssprk3.shu_osher_alpha = {0.0, 0.75, 1.0 / 3};
  ssprk3.shu_osher_beta = {1.0, 0.25, 2.0 / 3};
  add(ssprk3);
  add(make("rk4", 4, {{}, {0.5}, {0.0, 0.5}, {0.0, 0.0, 1.0}}, {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6}, 0.0));
  add(make("heun-euler", 2, {{}, {1.0}}, {0.5, 0.5}, 1.0, 1, {1.0, 0.0}));
  // Bogacki & Shampine 1989, Appl. Math. Lett. 2:321 (FSAL, 3(2)).
  add(make("bogacki-shampine", 3, {{}, {0.5}, {0.0, 0.75}, {2.0 / 9, 1.0 / 3, 4.0 / 9}},
           {2.0 / 9, 1.0 / 3, 4.0 / 9, 0.0}, 0.0, 2, {7.0 / 24, 0.25, 1.0 / 3, 0.125}));
  // Dormand & Prince 1980, J. Comput. Appl. Math. 6:19 (FSAL, 5(4)).
  add(make("dormand-prince", 5,
           {{},
            {1.0 / 5},
            {3.0 / 40, 9.0 / 40},
            {44.0 / 45, -56.0 / 15, 32.0 / 9},
            {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
            {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
            {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}},
           {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84, 0.0}, 0.0, 4,
           {5179.0 / 57600, 0.0, 7571.0 / 16695, 393.0 / 640, -92097.0 / 339200, 187.0 / 2100, 1.0 / 40}));
  return m;
}

const std::map<std::string, ButcherTableau>& catalogue() {
  static const std::map<std::string, ButcherTableau> m = build_catalogue();  // immutable table, built once
  return m;
}

}  // namespace

const ButcherTableau& butcher_tableau(const std::string& name) {
  auto it = catalogue().find(name);
  if (it == catalogue().end()) {
    std::string known;
    for (const auto& n : butcher_tableau_names()) known += (known.empty() ? "" : ", ") + n;
    throw std::out_of_range("unknown Runge-Kutta tableau '" + name + "' (known: " + known + ")");
  }
  return it->second;
}

std::vector<std::string> butcher_tableau_names() {
  std::vector<std::string> names;
  for (const auto& [n, t] : catalogue()) names.push_back(n);
  return names;
}

std::complex<double> stability_function(const ButcherTableau& t, std::complex<double> z) {
  const int s = t.stages();
  const Eigen::MatrixXcd m = Eigen::MatrixXcd::Identity(s, s) - z * t.a.cast<std::complex<double>>();
  const Eigen::VectorXcd stage = m.partialPivLu().solve(Eigen::VectorXcd::Ones(s));
  return 1.0 + z * t.b.cast<std::complex<double>>().dot(stage);
}

}  // namespace masslab::core
