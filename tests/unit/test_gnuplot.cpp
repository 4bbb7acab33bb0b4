// Strings inside gnuplot scripts: single-quoted with gnuplot's own escape (a quote doubled), one line.
#include <catch2/catch.hpp>

#include "compare/gnuplot.hpp"

using masslab::compare::gnuplot_quote;

TEST_CASE("gnuplot_quote doubles quotes and keeps a title on one line", "[unit][plot]") {
  CHECK(gnuplot_quote("rho") == "'rho'");
  // A title that would end the string and call system() stays one string literal.
  CHECK(gnuplot_quote("n'.system('touch x').'") == "'n''.system(''touch x'').'''");
  CHECK(gnuplot_quote("a\nb\rc") == "'a b c'");
  CHECK(gnuplot_quote("") == "''");
}
