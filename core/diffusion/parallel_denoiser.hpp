#pragma once
// The denoiser run data-parallel over the sequences of a batch on a ThreadPool (core/nn's
// deterministic pattern): worker w always takes the static shard w of the sequences, with
// its own Denoiser workspace, its own copies of its shard's inputs and, in backward, its own
// gradient buffer of a WorkerGradients, which the caller reduces in worker order. So the
// results are bit-identical from run to run for a fixed thread count. Dropout masks are keyed
// by the global sequence index (Pass::first_sequence is set per shard).
//
// The calls mirror Denoiser's split API: encode_music once per batch of music, then any
// number of denoise / backward_denoise pairs, then backward_music once.

#include <span>
#include <vector>

#include "core/diffusion/denoiser.hpp"
#include "core/nn/thread_pool.hpp"

namespace dancerl::diffusion {

template <class T>
class ParallelDenoiser {
 public:
  ParallelDenoiser(const Denoiser<T>& denoiser, nn::ThreadPool& pool);

  const Denoiser<T>& denoiser() const { return denoiser_; }
  nn::ThreadPool& pool() const { return pool_; }
  Index sequences() const { return sequences_; }

  // music (S*F x 35), keep (S): every worker encodes its shard of the sequences. copies > 1:
  // the S sequences are `copies` groups of P = S / copies whose denoise shares x_t
  // (Denoiser::denoise's copies); a worker then takes the same P-indices of every group.
  void encode_music(nn::ParamsView<T> params, const Matrix<T>& music,
                    std::span<const uint8_t> keep_music, const nn::Pass& pass, Index copies = 1);
  // x_t (S*F x 151, or P*F with copies), timesteps (S), S as in encode_music. Returns x0_hat
  // (S*F x 151), owned here and valid until the next denoise.
  const Matrix<T>& denoise(nn::ParamsView<T> params, const Matrix<T>& x_t,
                           std::span<const int> timesteps, const nn::Pass& pass);
  // Backward of the last denoise for dL/dx0_hat = d_x0 (S*F x 151): worker w adds its
  // shard's parameter gradient to grads[w]; the music gradient accumulates per worker.
  void backward_denoise(nn::ParamsView<T> params, const Matrix<T>& d_x0,
                        nn::WorkerGradients<T>& grads);
  // Pushes the accumulated music gradient through the encoder (grads[w] +=).
  void backward_music(nn::ParamsView<T> params, nn::WorkerGradients<T>& grads);

 private:
  struct Worker {
    nn::Shard shard;
    typename Denoiser<T>::Workspace ws;
    Matrix<T> music;  // (shard*F x 35) this worker's rows of the inputs
    Matrix<T> x_t;    // (shard*F x 151)
    Matrix<T> d_x0;   // (shard*F x 151)
    std::vector<int> timesteps;
    std::vector<uint8_t> keep;  // (shard's sequences) of encode_music's mask
  };

  const Denoiser<T>& denoiser_;
  nn::ThreadPool& pool_;
  Index sequences_ = 0;
  Index copies_ = 1;
  std::vector<Worker> workers_;
  Matrix<T> x0_hat_;  // (S*F x 151)
};

}  // namespace dancerl::diffusion
