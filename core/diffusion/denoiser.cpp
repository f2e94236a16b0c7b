#include "core/diffusion/denoiser.hpp"

#include <algorithm>
#include <cmath>

namespace dancerl::diffusion {

// ---- config ----

DenoiserConfig DenoiserConfig::tiny() {
  DenoiserConfig c;
  c.width = 64;
  c.layers = 2;
  c.heads = 2;
  c.feedforward = 128;
  return c;
}

// The 2-core default. Forward cost per 150-frame sequence is about 0.45 GFLOP (decoder
// ~0.33, encoder ~0.1), so a batch-16 training step (forward + backward, ~3x) is ~22 GFLOP:
// a few hundred thousand steps are out of reach, tens of thousands are an overnight run.
DenoiserConfig DenoiserConfig::small() {
  DenoiserConfig c;
  c.width = 128;
  c.layers = 4;
  c.heads = 4;
  c.feedforward = 256;
  return c;
}

DenoiserConfig DenoiserConfig::edge() {
  DenoiserConfig c;
  c.width = 512;
  c.layers = 8;
  c.heads = 8;
  c.feedforward = 1024;
  return c;
}

Result<DenoiserConfig> DenoiserConfig::preset(const std::string& name) {
  if (name == "tiny") return tiny();
  if (name == "small") return small();
  if (name == "edge") return edge();
  return fail("unknown model preset '" + name + "' (choose tiny, small or edge)");
}

Status DenoiserConfig::validate() const {
  auto positive = [](Index v) { return v > 0; };
  if (!positive(frames) || !positive(motion_channels) || !positive(music_channels) ||
      !positive(layers) || !positive(heads) || !positive(feedforward) || music_encoder_layers < 0 ||
      !positive(time_hidden_multiplier))
    return fail("denoiser config: every size must be positive");
  if (width < 4 || width % heads != 0)
    return fail("denoiser config: width " + std::to_string(width) + " is not a multiple of " +
                std::to_string(heads) + " heads (or < 4)");
  if ((width / heads) % 2 != 0)
    return fail("denoiser config: head width " + std::to_string(width / heads) +
                " must be even for the rotary embedding");
  if (!(dropout >= 0.0 && dropout < 1.0)) return fail("denoiser config: dropout not in [0, 1)");
  return {};
}

// ---- sinusoidal embedding ----

template <class T>
void sinusoidal_embedding(std::span<const int> timesteps, Index width, Matrix<T>& out) {
  const Index half = width / 2;
  const double step = std::log(10000.0) / static_cast<double>(half - 1);
  out.resize(static_cast<Index>(timesteps.size()), width);
  for (Index s = 0; s < out.rows(); ++s) {
    const double t = timesteps[static_cast<size_t>(s)];
    for (Index i = 0; i < half; ++i) {
      const double angle = t * std::exp(-static_cast<double>(i) * step);
      out(s, i) = static_cast<T>(std::sin(angle));
      out(s, half + i) = static_cast<T>(std::cos(angle));
    }
  }
}

// ---- construction ----

namespace {

nn::TransformerLayerConfig layer_config(const DenoiserConfig& c) {
  nn::TransformerLayerConfig layer;
  layer.width = c.width;
  layer.heads = c.heads;
  layer.feedforward = c.feedforward;
  layer.context_width = c.width;
  layer.cond_width = c.width;
  layer.dropout = c.dropout;
  layer.activation = nn::ActivationKind::gelu;
  return layer;
}

// The constructor's members are built in declaration order from one layout; this makes
// sure the config is checked before the first tensor is registered.
const DenoiserConfig& checked(const DenoiserConfig& c) {
  const Status status = c.validate();
  DANCERL_NN_CHECK(status.has_value(), "invalid DenoiserConfig (validate() says why)");
  return c;
}

}  // namespace

template <class T>
Denoiser<T>::Denoiser(const DenoiserConfig& config) : config_(checked(config)) {
  const Index w = config_.width;
  const nn::TransformerLayerConfig layer = layer_config(config_);
  input_projection_ = nn::Linear<T>(layout_, "input_projection", config_.motion_channels, w);
  cond_projection_ = nn::Linear<T>(layout_, "cond_projection", config_.music_channels, w);
  for (Index i = 0; i < config_.music_encoder_layers; ++i)
    cond_encoder_.emplace_back(layout_, "cond_encoder." + std::to_string(i), layer);
  // EDGE: nn.Parameter(torch.randn(...)).
  null_cond_embed_ = layout_.add("null_cond_embed", config_.frames, w, nn::InitSpec::normal(1.0));
  null_cond_hidden_ = layout_.add("null_cond_hidden", 1, w, nn::InitSpec::normal(1.0));
  pool_norm_ = nn::LayerNorm<T>(layout_, "non_attn_cond_projection.0", w);
  pool_linear1_ = nn::Linear<T>(layout_, "non_attn_cond_projection.1", w, w);
  pool_linear2_ = nn::Linear<T>(layout_, "non_attn_cond_projection.3", w, w);
  time_linear_ = nn::Linear<T>(layout_, "time_mlp.1", w, config_.time_hidden());
  time_cond_ = nn::Linear<T>(layout_, "to_time_cond.0", config_.time_hidden(), w);
  time_tokens_ = nn::Linear<T>(layout_, "to_time_tokens.0", config_.time_hidden(), 2 * w);
  context_norm_ = nn::LayerNorm<T>(layout_, "norm_cond", w);
  for (Index i = 0; i < config_.layers; ++i)
    layers_.emplace_back(layout_, "seqTransEncoder.stack." + std::to_string(i), layer);
  final_layer_ = nn::Linear<T>(layout_, "final_layer", w, config_.motion_channels);
}

// ---- music ----

template <class T>
void Denoiser<T>::encode_music(ParamsView params, const Matrix<T>& music,
                               std::span<const uint8_t> keep_music, const nn::Pass& pass,
                               MusicWorkspace& ws) const {
  const Index frames = config_.frames, w = config_.width;
  DANCERL_NN_CHECK(music.cols() == config_.music_channels, "music width");
  DANCERL_NN_CHECK(music.rows() % frames == 0, "music rows are not sequences * frames");
  const Index sequences = music.rows() / frames;
  DANCERL_NN_CHECK(static_cast<Index>(keep_music.size()) == sequences, "keep mask size");
  ws.sequences = sequences;
  ws.keep.assign(keep_music.begin(), keep_music.end());
  ws.any_kept = std::any_of(ws.keep.begin(), ws.keep.end(), [](uint8_t k) { return k != 0; });

  // The encoder runs on every sequence of the shard (as EDGE's, so that dropout masks
  // follow the global sequence index) unless none keeps its music.
  const Matrix<T>* encoded = nullptr;
  if (ws.any_kept) {
    encoded = &cond_projection_.forward(params, music, ws.projection);
    ws.encoder.resize(cond_encoder_.size());
    for (size_t i = 0; i < cond_encoder_.size(); ++i)
      encoded = &cond_encoder_[i].forward(params, *encoded, frames, pass, ws.encoder[i]);
  }
  const auto null_embed = nn::view(params, null_cond_embed_);
  ws.tokens.resize(sequences * frames, w);
  ws.pooled.resize(sequences, w);
  for (Index s = 0; s < sequences; ++s) {
    auto block = ws.tokens.middleRows(s * frames, frames);
    if (ws.keep[static_cast<size_t>(s)] != 0) {
      block = encoded->middleRows(s * frames, frames);
    } else {
      block = null_embed;
    }
    ws.pooled.row(s) = block.colwise().mean();
  }
  const Matrix<T>& normed = pool_norm_.forward(params, ws.pooled, ws.pool_norm);
  const Matrix<T>& hidden1 = pool_linear1_.forward(params, normed, ws.pool_linear1);
  const Matrix<T>& activated = pool_activation_.forward(hidden1, ws.pool_activation);
  ws.hidden = pool_linear2_.forward(params, activated, ws.pool_linear2);
  const auto null_hidden = nn::row_view(params, null_cond_hidden_);
  for (Index s = 0; s < sequences; ++s)
    if (ws.keep[static_cast<size_t>(s)] == 0) ws.hidden.row(s) = null_hidden;
  // The context's music rows: norm_cond is per row, so norm_cond(tokens) is the same at every
  // step, and so are the decoder layers' cross-attention keys and values of these rows.
  const Matrix<T>& context = context_norm_.forward(params, ws.tokens, ws.context_norm);
  ws.cross.resize(layers_.size());
  for (size_t l = 0; l < layers_.size(); ++l)
    layers_[l].precompute_context(params, context, frames, ws.cross[l]);
  ws.d_tokens.setZero(sequences * frames, w);
  ws.d_hidden.setZero(sequences, w);
}

template <class T>
void Denoiser<T>::backward_music(ParamsView params, MusicWorkspace& ws, GradsView grads) const {
  const Index frames = config_.frames;
  const Index sequences = ws.sequences;
  // The music keys' and values' gradient accumulated over the denoising passes, through
  // every layer's kv_proj and norm_cond once: d tokens += norm_cond'(sum_l d context_l).
  ws.d_context.setZero(sequences * frames, config_.width);
  for (size_t l = 0; l < layers_.size(); ++l) {
    layers_[l].backward_context(params, ws.cross[l], grads);
    ws.d_context += ws.cross[l].d_context();
  }
  ws.d_tokens += context_norm_.backward(params, ws.d_context, ws.context_norm, grads);
  // hidden = keep ? projection(pooled) : null_cond_hidden
  ws.d_projected_hidden = ws.d_hidden;
  auto d_null_hidden = nn::row_view(grads, null_cond_hidden_);
  for (Index s = 0; s < sequences; ++s) {
    if (ws.keep[static_cast<size_t>(s)] == 0) {
      d_null_hidden += ws.d_hidden.row(s);
      ws.d_projected_hidden.row(s).setZero();
    }
  }
  const Matrix<T>& d_activated =
      pool_linear2_.backward(params, ws.d_projected_hidden, ws.pool_linear2, grads);
  const Matrix<T>& d_hidden1 = pool_activation_.backward(d_activated, ws.pool_activation);
  const Matrix<T>& d_normed = pool_linear1_.backward(params, d_hidden1, ws.pool_linear1, grads);
  const Matrix<T>& d_pooled = pool_norm_.backward(params, d_normed, ws.pool_norm, grads);

  // tokens = keep ? encoder output : null_cond_embed; pooled = mean over frames.
  auto d_null_embed = nn::view(grads, null_cond_embed_);
  ws.d_encoded.resize(sequences * frames, config_.width);
  const T inv_frames = T(1) / static_cast<T>(frames);
  for (Index s = 0; s < sequences; ++s) {
    auto d_block = ws.d_encoded.middleRows(s * frames, frames);
    d_block = ws.d_tokens.middleRows(s * frames, frames);
    d_block.rowwise() += d_pooled.row(s) * inv_frames;
    if (ws.keep[static_cast<size_t>(s)] == 0) {
      d_null_embed += d_block;
      d_block.setZero();
    }
  }
  if (!ws.any_kept) return;
  const Matrix<T>* d = &ws.d_encoded;
  for (size_t i = cond_encoder_.size(); i-- > 0;)
    d = &cond_encoder_[i].backward(params, *d, ws.encoder[i], grads);
  cond_projection_.backward(params, *d, ws.projection, grads, /*input_gradient=*/false);
}

// ---- denoising pass ----

template <class T>
const Matrix<T>& Denoiser<T>::denoise(ParamsView params, const Matrix<T>& x_t,
                                      std::span<const int> timesteps, MusicWorkspace& music,
                                      const nn::Pass& pass, DenoiseWorkspace& ws,
                                      Index copies) const {
  const Index frames = config_.frames, w = config_.width;
  const Index sequences = music.sequences;
  DANCERL_NN_CHECK(copies >= 1 && sequences % copies == 0, "copies must divide the sequences");
  const Index shared = sequences / copies;
  DANCERL_NN_CHECK(x_t.cols() == config_.motion_channels, "x_t width");
  DANCERL_NN_CHECK(x_t.rows() == shared * frames,
                   "x_t rows != music's sequences / copies * frames");
  DANCERL_NN_CHECK(static_cast<Index>(timesteps.size()) == sequences, "timesteps size");
  for (Index s = shared; s < sequences; ++s)
    DANCERL_NN_CHECK(timesteps[static_cast<size_t>(s)] == timesteps[static_cast<size_t>(s % shared)],
                     "copies sharing x_t must share the timestep");
  ws.sequences = sequences;

  sinusoidal_embedding(timesteps, w, ws.time_embedding);
  const Matrix<T>& time_pre = time_linear_.forward(params, ws.time_embedding, ws.time_linear);
  const Matrix<T>& time_hidden = mish_.forward(time_pre, ws.time_activation);
  const Matrix<T>& time_cond = time_cond_.forward(params, time_hidden, ws.time_cond);
  const Matrix<T>& time_tokens = time_tokens_.forward(params, time_hidden, ws.time_tokens);
  ws.cond = time_cond + music.hidden;
  const Matrix<T>& film_cond = mish_.forward(ws.cond, ws.film_activation);

  // The context per sequence is [music tokens; 2 time tokens]; the music rows' keys and values
  // are the music workspace's, so only the time tokens go through norm_cond here. A (S x 2W)
  // row-major matrix is (2S x W) with the two tokens of sequence s at rows 2s, 2s + 1.
  ws.context_raw = nn::ConstMatrixMap<T>(time_tokens.data(), 2 * sequences, w);
  const Matrix<T>& context = context_norm_.forward(params, ws.context_raw, ws.context_norm);

  const Matrix<T>* h = &input_projection_.forward(params, x_t, ws.input);
  ws.layers.resize(layers_.size());
  for (size_t l = 0; l < layers_.size(); ++l)
    h = l == 0 && copies > 1
            ? &layers_[l].forward_shared(params, *h, frames, copies, music.cross[l], context, 2,
                                         film_cond, pass, ws.layers[l])
            : &layers_[l].forward(params, *h, frames, music.cross[l], context, 2, film_cond,
                                  pass, ws.layers[l]);
  return final_layer_.forward(params, *h, ws.output);
}

template <class T>
void Denoiser<T>::backward_denoise(ParamsView params, const Matrix<T>& d_x0, DenoiseWorkspace& ws,
                                   MusicWorkspace& music, GradsView grads) const {
  const Index w = config_.width;
  const Index sequences = ws.sequences;
  DANCERL_NN_CHECK(music.sequences == sequences, "music workspace of another batch");
  const Matrix<T>* d_h = &final_layer_.backward(params, d_x0, ws.output, grads);
  ws.d_context.setZero(2 * sequences, w);  // the time tokens' (the music's accumulate)
  ws.d_film_cond.setZero(sequences, w);
  for (size_t l = layers_.size(); l-- > 0;) {
    d_h = &layers_[l].backward(params, *d_h, ws.layers[l], grads);
    ws.d_context += ws.layers[l].d_context();
    ws.d_film_cond += ws.layers[l].d_cond;
  }
  input_projection_.backward(params, *d_h, ws.input, grads, /*input_gradient=*/false);

  const Matrix<T>& d_context_raw =
      context_norm_.backward(params, ws.d_context, ws.context_norm, grads);
  ws.d_time_tokens = nn::ConstMatrixMap<T>(d_context_raw.data(), sequences, 2 * w);

  const Matrix<T>& d_cond = mish_.backward(ws.d_film_cond, ws.film_activation);
  music.d_hidden += d_cond;
  ws.d_time_hidden = time_cond_.backward(params, d_cond, ws.time_cond, grads);
  ws.d_time_hidden += time_tokens_.backward(params, ws.d_time_tokens, ws.time_tokens, grads);
  const Matrix<T>& d_time_pre = mish_.backward(ws.d_time_hidden, ws.time_activation);
  time_linear_.backward(params, d_time_pre, ws.time_linear, grads, /*input_gradient=*/false);
}

// ---- whole network ----

template <class T>
const Matrix<T>& Denoiser<T>::forward(ParamsView params, const Matrix<T>& x_t,
                                      std::span<const int> timesteps, const Matrix<T>& music,
                                      std::span<const uint8_t> keep_music, const nn::Pass& pass,
                                      Workspace& ws) const {
  encode_music(params, music, keep_music, pass, ws.music);
  return denoise(params, x_t, timesteps, ws.music, pass, ws.denoise);
}

template <class T>
void Denoiser<T>::backward(ParamsView params, const Matrix<T>& d_x0, Workspace& ws,
                           GradsView grads) const {
  backward_denoise(params, d_x0, ws.denoise, ws.music, grads);
  backward_music(params, ws.music, grads);
}

template class Denoiser<float>;
template class Denoiser<double>;
template void sinusoidal_embedding<float>(std::span<const int>, Index, Matrix<float>&);
template void sinusoidal_embedding<double>(std::span<const int>, Index, Matrix<double>&);

}  // namespace dancerl::diffusion
