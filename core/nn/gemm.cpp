#include "core/nn/gemm.hpp"

#include <cblas.h>

#include <algorithm>

extern "C" char* openblas_get_corename();
extern "C" void openblas_set_num_threads(int threads);

namespace dancerl::nn {

namespace {

// The Eigen path for small products, the four transpose cases spelled out so that each is
// one product expression.
template <class T, class A, class B>
void eigen_product(T alpha, const A& a, const B& b, T beta, MatrixRef<T>& c) {
  if (beta == T(0)) {
    c.noalias() = alpha * (a * b);
  } else {
    if (beta != T(1)) c *= beta;
    c.noalias() += alpha * (a * b);
  }
}

CBLAS_TRANSPOSE cblas_op(Op op) {
  return op == Op::none ? CblasNoTrans : CblasTrans;
}

// One OpenBLAS thread per call (whatever OPENBLAS_NUM_THREADS says): the parallelism is the
// ThreadPool's (or a ScopedBlasThreads'). Set once, before the first BLAS product (a
// thread-safe static).
void single_threaded_blas() {
  static const bool once = [] {
    openblas_set_num_threads(1);
    return true;
  }();
  (void)once;
}

}  // namespace

template <class T>
void gemm(T alpha, const ConstMatrixRef<T>& a, Op op_a, const ConstMatrixRef<T>& b, Op op_b, T beta,
          MatrixRef<T> c) {
  const Index m = op_a == Op::none ? a.rows() : a.cols();
  const Index k = op_a == Op::none ? a.cols() : a.rows();
  const Index kb = op_b == Op::none ? b.rows() : b.cols();
  const Index n = op_b == Op::none ? b.cols() : b.rows();
  DANCERL_NN_CHECK(k == kb && c.rows() == m && c.cols() == n, "gemm shapes");
  if (m == 0 || n == 0) return;
  if (k == 0 || m * n * k < kBlasMinMultiplyAdds) {
    if (k == 0) {
      if (beta == T(0))
        c.setZero();
      else
        c *= beta;
      return;
    }
    if (op_a == Op::none && op_b == Op::none) eigen_product(alpha, a, b, beta, c);
    if (op_a == Op::none && op_b == Op::transpose) eigen_product(alpha, a, b.transpose(), beta, c);
    if (op_a == Op::transpose && op_b == Op::none) eigen_product(alpha, a.transpose(), b, beta, c);
    if (op_a == Op::transpose && op_b == Op::transpose)
      eigen_product(alpha, a.transpose(), b.transpose(), beta, c);
    return;
  }
  single_threaded_blas();
  // Row-major leading dimensions are the outer strides (at least 1 for empty-width rows).
  const auto lda = static_cast<int>(std::max<Index>(1, a.outerStride()));
  const auto ldb = static_cast<int>(std::max<Index>(1, b.outerStride()));
  const auto ldc = static_cast<int>(std::max<Index>(1, c.outerStride()));
  const auto mi = static_cast<int>(m), ni = static_cast<int>(n), ki = static_cast<int>(k);
  if constexpr (std::is_same_v<T, float>) {
    cblas_sgemm(CblasRowMajor, cblas_op(op_a), cblas_op(op_b), mi, ni, ki, alpha, a.data(), lda,
                b.data(), ldb, beta, c.data(), ldc);
  } else {
    cblas_dgemm(CblasRowMajor, cblas_op(op_a), cblas_op(op_b), mi, ni, ki, alpha, a.data(), lda,
                b.data(), ldb, beta, c.data(), ldc);
  }
}

ScopedBlasThreads::ScopedBlasThreads(int threads) {
  single_threaded_blas();  // the first product's own setting must not undo this one
  openblas_set_num_threads(std::max(1, threads));
}

ScopedBlasThreads::~ScopedBlasThreads() {
  openblas_set_num_threads(1);
}

const char* blas_kernel() {
  return openblas_get_corename();
}

template void gemm<float>(float, const ConstMatrixRef<float>&, Op, const ConstMatrixRef<float>&, Op,
                          float, MatrixRef<float>);
template void gemm<double>(double, const ConstMatrixRef<double>&, Op, const ConstMatrixRef<double>&,
                           Op, double, MatrixRef<double>);

}  // namespace dancerl::nn
