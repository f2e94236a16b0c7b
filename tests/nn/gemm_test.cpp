// core/nn's gemm: every transpose case, beta, strided blocks, on both sides of the BLAS
// threshold, against a plain double sum; and concurrent calls from ThreadPool workers (what
// the data-parallel passes do) give the bits of a lone call.

#include "core/nn/gemm.hpp"

#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "core/nn/thread_pool.hpp"
#include "tests/nn/gradient_check.hpp"

namespace dancerl::nn {
namespace {

using Mf = Matrix<float>;
using testing::random_matrix;

// alpha op(a) op(b) + beta c, summed in double.
Matrix<double> reference(double alpha, const Mf& a, Op op_a, const Mf& b, Op op_b, double beta,
                         const Mf& c) {
  const Matrix<double> ad = op_a == Op::none ? Matrix<double>(a.cast<double>())
                                             : Matrix<double>(a.cast<double>().transpose());
  const Matrix<double> bd = op_b == Op::none ? Matrix<double>(b.cast<double>())
                                             : Matrix<double>(b.cast<double>().transpose());
  return alpha * ad * bd + beta * c.cast<double>();
}

TEST(Gemm, EveryTransposeCaseAndBetaMatchADoubleSum) {
  // (m, n, k): below the BLAS threshold (Eigen) and above it (OpenBLAS).
  for (const auto [m, n, k] : {std::array<Index, 3>{5, 7, 3}, std::array<Index, 3>{70, 90, 40}}) {
    for (const Op op_a : {Op::none, Op::transpose}) {
      for (const Op op_b : {Op::none, Op::transpose}) {
        const Mf a = op_a == Op::none ? random_matrix(m, k, 1).cast<float>()
                                      : random_matrix(k, m, 1).cast<float>();
        const Mf b = op_b == Op::none ? random_matrix(k, n, 2).cast<float>()
                                      : random_matrix(n, k, 2).cast<float>();
        const Mf c0 = random_matrix(m, n, 3).cast<float>();
        for (const float beta : {0.0f, 1.0f, -0.5f}) {
          Mf c = c0;
          gemm<float>(1.5f, a, op_a, b, op_b, beta, c);
          const Matrix<double> expected = reference(1.5, a, op_a, b, op_b, beta, c0);
          EXPECT_LE((c.cast<double>() - expected).cwiseAbs().maxCoeff(), 1e-4 * k)
              << m << "x" << n << "x" << k << " ops " << int(op_a) << int(op_b) << " beta " << beta;
        }
      }
    }
  }
}

TEST(Gemm, BlocksWithStridesReadAndWriteOnlyTheirElements) {
  const Mf big_a = random_matrix(80, 100, 4).cast<float>();
  const Mf big_b = random_matrix(60, 90, 5).cast<float>();
  Mf big_c = Mf::Constant(70, 50, 7.0f);
  // c block (40 x 30) = a block (40 x 50) * b block (50 x 30)^T... as (30 x 50) transposed.
  gemm<float>(1.0f, big_a.block(10, 20, 40, 50), Op::none, big_b.block(5, 30, 30, 50),
              Op::transpose, 0.0f, big_c.block(20, 10, 40, 30));
  const Mf a = big_a.block(10, 20, 40, 50), b = big_b.block(5, 30, 30, 50);
  const Matrix<double> expected = a.cast<double>() * b.cast<double>().transpose();
  EXPECT_LE((big_c.block(20, 10, 40, 30).cast<double>() - expected).cwiseAbs().maxCoeff(), 1e-3);
  Mf outside = big_c;
  outside.block(20, 10, 40, 30).setConstant(7.0f);
  EXPECT_TRUE((outside.array() == 7.0f).all());  // nothing outside the block was written
}

TEST(Gemm, ConcurrentCallsFromPoolWorkersGiveTheBitsOfALoneCall) {
  // Each worker multiplies its own operands, many times over; every result must equal the
  // product computed alone (a racing BLAS buffer pool mixes the workers' panels).
  constexpr int kWorkers = 2, kRounds = 40;
  std::vector<Mf> a, b, alone;
  for (int w = 0; w < kWorkers; ++w) {
    a.push_back(random_matrix(150, 128, 10 + static_cast<uint64_t>(w)).cast<float>());
    b.push_back(random_matrix(384, 128, 20 + static_cast<uint64_t>(w)).cast<float>());
    alone.emplace_back(150, 384);
    gemm<float>(1.0f, a.back(), Op::none, b.back(), Op::transpose, 0.0f, alone.back());
  }
  ThreadPool pool(kWorkers);
  std::vector<int> mismatches(kWorkers, 0);
  pool.run([&](int w) {
    Mf c(150, 384);
    for (int r = 0; r < kRounds; ++r) {
      gemm<float>(1.0f, a[static_cast<size_t>(w)], Op::none, b[static_cast<size_t>(w)],
                  Op::transpose, 0.0f, c);
      if (c != alone[static_cast<size_t>(w)]) ++mismatches[static_cast<size_t>(w)];
    }
  });
  for (int w = 0; w < kWorkers; ++w) EXPECT_EQ(mismatches[static_cast<size_t>(w)], 0) << w;
}

}  // namespace
}  // namespace dancerl::nn
