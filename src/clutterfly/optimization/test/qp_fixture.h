#pragma once
/** @file
Reader of the recorded relaxation QPs under optimization/test/qp_*.txt, shared by the QP tests
and bench/qp_bench.cc. Needs CLUTTERFLY_SOURCE_DIR defined (the repository root). */

#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Sparse>

#include "clutterfly/optimization/qp.h"

namespace clutterfly::optimization::testing {

/** Reads a QP stored by value index (the format described at the top of the files under
optimization/test/qp_*.txt); throws if the file is missing or malformed. */
inline QpProblem ReadQpFixture(const std::string& name) {
  const std::string path =
      std::string(CLUTTERFLY_SOURCE_DIR) + "/src/clutterfly/optimization/test/" + name;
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

}  // namespace clutterfly::optimization::testing
