#include "core/diffusion/parallel_denoiser.hpp"

#include <algorithm>

namespace dancerl::diffusion {

template <class T>
ParallelDenoiser<T>::ParallelDenoiser(const Denoiser<T>& denoiser, nn::ThreadPool& pool)
    : denoiser_(denoiser), pool_(pool), workers_(static_cast<size_t>(pool.size())) {}

// A worker's shard is of the P = S / copies shared inputs; its sequences are those P-indices
// of every group (group g's sequence i is g * P + i), kept group by group.
template <class T>
void ParallelDenoiser<T>::encode_music(nn::ParamsView<T> params, const Matrix<T>& music,
                                       std::span<const uint8_t> keep_music, const nn::Pass& pass,
                                       Index copies) {
  const Index frames = denoiser_.config().frames;
  DANCERL_NN_CHECK(music.rows() % frames == 0, "music rows are not sequences * frames");
  sequences_ = music.rows() / frames;
  DANCERL_NN_CHECK(static_cast<Index>(keep_music.size()) == sequences_, "keep mask size");
  DANCERL_NN_CHECK(copies >= 1 && sequences_ % copies == 0, "copies must divide the sequences");
  copies_ = copies;
  const Index shared = sequences_ / copies_;
  pool_.for_shards(shared, [&](const nn::Shard& shard) {
    Worker& worker = workers_[static_cast<size_t>(shard.worker)];
    worker.shard = shard;
    if (shard.size() == 0) return;
    const Index n = shard.size();
    worker.music.resize(copies_ * n * frames, music.cols());
    worker.keep.resize(static_cast<size_t>(copies_ * n));
    for (Index g = 0; g < copies_; ++g) {
      const Index first = g * shared + shard.begin;
      worker.music.middleRows(g * n * frames, n * frames) = music.middleRows(first * frames, n * frames);
      std::copy_n(keep_music.begin() + first, n, worker.keep.begin() + g * n);
    }
    nn::Pass shard_pass = pass;
    shard_pass.first_sequence = pass.first_sequence + shard.begin;
    denoiser_.encode_music(params, worker.music, worker.keep, shard_pass, worker.ws.music);
  });
}

template <class T>
const Matrix<T>& ParallelDenoiser<T>::denoise(nn::ParamsView<T> params, const Matrix<T>& x_t,
                                              std::span<const int> timesteps,
                                              const nn::Pass& pass) {
  const Index frames = denoiser_.config().frames;
  const Index shared = sequences_ / copies_;
  DANCERL_NN_CHECK(x_t.rows() == shared * frames, "x_t rows != sequences / copies * frames");
  DANCERL_NN_CHECK(static_cast<Index>(timesteps.size()) == sequences_, "timesteps size");
  x0_hat_.resize(sequences_ * frames, x_t.cols());
  pool_.run([&](int w) {
    Worker& worker = workers_[static_cast<size_t>(w)];
    const nn::Shard& shard = worker.shard;
    if (shard.size() == 0) return;
    const Index n = shard.size();
    worker.x_t = x_t.middleRows(shard.begin * frames, n * frames);
    worker.timesteps.clear();
    for (Index g = 0; g < copies_; ++g)
      worker.timesteps.insert(worker.timesteps.end(), timesteps.begin() + g * shared + shard.begin,
                              timesteps.begin() + g * shared + shard.end);
    nn::Pass shard_pass = pass;
    shard_pass.first_sequence = pass.first_sequence + shard.begin;
    const Matrix<T>& y = denoiser_.denoise(params, worker.x_t, worker.timesteps, worker.ws.music,
                                           shard_pass, worker.ws.denoise, copies_);
    for (Index g = 0; g < copies_; ++g)  // disjoint rows
      x0_hat_.middleRows((g * shared + shard.begin) * frames, n * frames) =
          y.middleRows(g * n * frames, n * frames);
  });
  return x0_hat_;
}

template <class T>
void ParallelDenoiser<T>::backward_denoise(nn::ParamsView<T> params, const Matrix<T>& d_x0,
                                           nn::WorkerGradients<T>& grads) {
  const Index frames = denoiser_.config().frames;
  const Index shared = sequences_ / copies_;
  DANCERL_NN_CHECK(d_x0.rows() == sequences_ * frames, "d_x0 rows");
  DANCERL_NN_CHECK(grads.workers() == pool_.size(), "one gradient buffer per worker");
  pool_.run([&](int w) {
    Worker& worker = workers_[static_cast<size_t>(w)];
    const nn::Shard& shard = worker.shard;
    if (shard.size() == 0) return;
    const Index n = shard.size();
    worker.d_x0.resize(copies_ * n * frames, d_x0.cols());
    for (Index g = 0; g < copies_; ++g)
      worker.d_x0.middleRows(g * n * frames, n * frames) =
          d_x0.middleRows((g * shared + shard.begin) * frames, n * frames);
    denoiser_.backward_denoise(params, worker.d_x0, worker.ws.denoise, worker.ws.music, grads[w]);
  });
}

template <class T>
void ParallelDenoiser<T>::backward_music(nn::ParamsView<T> params, nn::WorkerGradients<T>& grads) {
  DANCERL_NN_CHECK(grads.workers() == pool_.size(), "one gradient buffer per worker");
  pool_.run([&](int w) {
    Worker& worker = workers_[static_cast<size_t>(w)];
    if (worker.shard.size() == 0) return;
    denoiser_.backward_music(params, worker.ws.music, grads[w]);
  });
}

template class ParallelDenoiser<float>;
template class ParallelDenoiser<double>;

}  // namespace dancerl::diffusion
