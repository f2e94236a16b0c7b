#pragma once
// The matrix products of core/nn: C = alpha op(A) op(B) + beta C on row-major matrices
// (whole matrices, blocks of them, parameter views). Large products go to OpenBLAS's
// cblas_sgemm / cblas_dgemm (Debian's pthread build, libopenblas-pthread-dev), set to one
// thread per call on first use so that it never competes with core/nn's ThreadPool, whose
// workers each call it on their own shard (the pthread build locks its buffer pool; Debian's
// serial build does not and races under concurrent calls). OpenBLAS picks its kernel for
// the CPU at run time (OPENBLAS_CORETYPE overrides it). Products below kBlasMinMultiplyAdds
// multiply-adds stay on Eigen, where a BLAS call's fixed cost would dominate.
//
// Both paths are deterministic for a fixed CPU kernel: the same inputs give the same bits
// from run to run (the sums are associated differently from Eigen's, so the last digits
// differ from an Eigen-only build).

#include <Eigen/Core>

#include "core/nn/tensor.hpp"

namespace dancerl::nn {

// A read-only (rows x cols) row-major operand: any row-major matrix, block or map whose
// rows are contiguous.
template <class T>
using ConstMatrixRef = Eigen::Ref<const Matrix<T>, 0, Eigen::OuterStride<>>;
template <class T>
using MatrixRef = Eigen::Ref<Matrix<T>, 0, Eigen::OuterStride<>>;

enum class Op { none, transpose };

// m*n*k from which a product goes to OpenBLAS (below: Eigen).
inline constexpr Index kBlasMinMultiplyAdds = 32 * 32 * 32;

// c = alpha op(a) op(b) + beta c; c must not alias a or b. beta = 0 overwrites c (its
// old contents may be uninitialized).
template <class T>
void gemm(T alpha, const ConstMatrixRef<T>& a, Op op_a, const ConstMatrixRef<T>& b, Op op_b, T beta,
          MatrixRef<T> c);

// While alive, every OpenBLAS product runs on `threads` OpenBLAS threads (OpenBLAS splits the
// output among them: another association of the sums than one thread's, the same for the same
// count). For a step whose products run from one thread at a time (the PPO update); the
// ThreadPool's workers, which each call gemm on their own shard, need the default of 1, which
// the destructor restores. Not nestable; the products of other threads meanwhile run on the
// same setting.
class ScopedBlasThreads {
 public:
  explicit ScopedBlasThreads(int threads);
  ~ScopedBlasThreads();
  ScopedBlasThreads(const ScopedBlasThreads&) = delete;
  ScopedBlasThreads& operator=(const ScopedBlasThreads&) = delete;
};

// The OpenBLAS kernel in use ("Cooperlake", "Haswell", ...), for benchmark reports.
const char* blas_kernel();

}  // namespace dancerl::nn
