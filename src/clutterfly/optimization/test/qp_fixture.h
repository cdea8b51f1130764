#pragma once
/** @file
Reader of the recorded relaxation QPs under optimization/test/qp_*.txt, shared by the QP tests
and bench/qp_bench.cc, and their writer. Needs CLUTTERFLY_SOURCE_DIR defined (the repository
root) for the reader.

How the fixtures were recorded: a temporary, uncommitted line at the top of SolveQp() (or in
the caller, planning/assignment.cc's SolveRobustly) that calls WriteQpFixture(problem, path)
with a counter in the file name, one `clutterfly plan` run, then the files of interest copied
here with a comment line on what they are. */

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Sparse>

#include "clutterfly/optimization/qp.h"

namespace clutterfly::optimization::testing {

/** Reads a QP stored by value index (the format described at the top of the files under
optimization/test/qp_*.txt) from `path`; throws if the file is missing or malformed. */
inline QpProblem ReadQpFixtureFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  while (in.peek() == '#') std::getline(in, line);
  auto expect = [&](const std::string& key) {
    std::string word;
    in >> word;
    if (word != key) throw std::runtime_error(path + ": expected " + key + ", got " + word);
  };
  expect("values");
  int k = 0;
  in >> k;
  std::vector<double> values(k);
  for (double& v : values) {
    std::string word;
    in >> word;
    v = std::stod(word);  // also reads inf and -inf
  }
  auto value = [&]() {
    int i = -1;
    in >> i;
    if (!in || i < 0 || i >= k) throw std::runtime_error(path + ": bad value index");
    return values[i];
  };
  auto matrix = [&](const std::string& key) {
    expect(key);
    int rows = 0, cols = 0, nnz = 0;
    in >> rows >> cols >> nnz;
    std::vector<Eigen::Triplet<double>> t;
    for (int e = 0; e < nnz; ++e) {
      int i = 0, j = 0;
      in >> i >> j;
      t.emplace_back(i, j, value());
    }
    Eigen::SparseMatrix<double> M(rows, cols);
    M.setFromTriplets(t.begin(), t.end());
    return M;
  };
  auto vector = [&](const std::string& key) {
    expect(key);
    int n = 0;
    in >> n;
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = value();
    return v;
  };
  QpProblem p;
  p.P = matrix("P");
  p.q = vector("q");
  p.A = matrix("A");
  p.b = vector("b");
  p.G = matrix("G");
  p.l = vector("l");
  p.u = vector("u");
  if (!in) throw std::runtime_error(path + ": truncated");
  return p;
}

/** ReadQpFixtureFile() of optimization/test/`name`. */
inline QpProblem ReadQpFixture(const std::string& name) {
  return ReadQpFixtureFile(std::string(CLUTTERFLY_SOURCE_DIR) +
                           "/src/clutterfly/optimization/test/" + name);
}

/** Writes p (its P, q, A, b, G, l, u; not cones, not x_bound) in the fixture format, each
distinct value once ("%.17g", so that it reads back bit for bit), after `comment` lines. */
inline void WriteQpFixture(const QpProblem& p, const std::string& path,
                           const std::string& comment = "") {
  std::map<double, int> index;
  std::vector<double> values;
  auto id = [&](double v) {
    const auto [it, added] = index.emplace(v, static_cast<int>(values.size()));
    if (added) values.push_back(v);
    return it->second;
  };
  std::string body;
  auto matrix = [&](const char* name, const SparseMatrix& M) {
    body += std::string(name) + " " + std::to_string(M.rows()) + " " + std::to_string(M.cols()) +
            " " + std::to_string(M.nonZeros()) + "\n";
    for (int k = 0; k < M.outerSize(); ++k) {
      for (SparseMatrix::InnerIterator it(M, k); it; ++it) {
        body += std::to_string(it.row()) + " " + std::to_string(it.col()) + " " +
                std::to_string(id(it.value())) + "\n";
      }
    }
  };
  auto vector = [&](const char* name, const Eigen::VectorXd& v) {
    body += std::string(name) + " " + std::to_string(v.size()) + "\n";
    for (int i = 0; i < v.size(); ++i) body += std::to_string(id(v[i])) + "\n";
  };
  matrix("P", p.P);
  vector("q", p.q);
  matrix("A", p.A);
  vector("b", p.b);
  matrix("G", p.G);
  vector("l", p.l);
  vector("u", p.u);
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  if (!comment.empty()) out << "# " << comment << "\n";
  out << "# Format: \"values K\", then K numbers; then P, q, A, b, G, l, u: a matrix as\n"
         "# \"NAME rows cols nnz\" and nnz lines \"row col value-index\", a vector as \"NAME n\"\n"
         "# and n value indices.\n";
  out << "values " << values.size() << "\n";
  char buf[40];
  for (double v : values) {
    if (std::isinf(v)) {
      out << (v > 0 ? "inf" : "-inf") << "\n";
    } else {
      std::snprintf(buf, sizeof buf, "%.17g", v);
      out << buf << "\n";
    }
  }
  out << body;
}

}  // namespace clutterfly::optimization::testing
