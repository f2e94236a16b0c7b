#pragma once
// The EDGE denoiser (docs/method.md "Denoiser and diffusion"; EDGE's model/model.py,
// DanceDecoder), templated on the scalar like core/nn (float in production, double in the
// finite-difference tests). It predicts x0 from a noisy motion x_t, the timestep t and the
// music; the sampler clamps the prediction to [-1, 1], the network does not.
//
// Per sequence of F frames (S sequences folded into the rows, as in core/nn):
//   music tokens   m = cond_encoder(cond_projection(music))          (F x W), 2 encoder layers
//                  m = null_cond_embed  where the music is dropped    (learned, F x W)
//   music hidden   h = non_attn_cond_projection(mean_F(m))            LayerNorm, Linear, SiLU,
//                  h = null_cond_hidden where the music is dropped    Linear (learned, 1 x W)
//   time           th = Mish(time_mlp.1(sinusoidal(t)))                (4W)
//                  tc = to_time_cond(th) (W);   time tokens = to_time_tokens(th) as 2 x W
//   FiLM condition Mish(tc + h)        (EDGE's DenseFiLM applies Mish inside every FiLM; all
//                                        FiLMs see the same condition, so it is applied once)
//   context        norm_cond([m; time tokens])                         ((F + 2) x W)
//   x0_hat         final_layer(decoder_L(... decoder_1(input_projection(x_t)) ...))
// Decoder layers are core/nn's DecoderLayer (pre-norm, self-attention -> FiLM ->
// cross-attention to the context -> FiLM -> feed-forward -> FiLM, GELU, RoPE on q and k of
// both attentions, no absolute positions). As in EDGE there is no final LayerNorm: the last
// decoder layer's output goes straight into final_layer (Linear W -> 151).
//
// Everything that depends on the music but not on (x_t, t) — the music tokens, the music
// hidden vector, and the context's music rows norm_cond(tokens) with every decoder layer's
// cross-attention keys and values of them (norm_cond is per row, so the time tokens do not
// change these) — is computed by encode_music() and kept in the workspace, so a sampler
// encodes the music once per dance and then calls denoise() at every step, which projects
// only the two time tokens to keys and values. backward_denoise() accumulates the gradient
// with respect to that music condition (the music keys' and values' included) in the
// workspace, and backward_music() pushes the accumulated gradient through the layers'
// kv_proj, norm_cond and the encoder once: over many denoising steps these cost one backward.
//
// Parameter names follow EDGE's state_dict where the module exists there (input_projection,
// cond_projection, cond_encoder.i, null_cond_embed, null_cond_hidden, norm_cond,
// non_attn_cond_projection.{0,1,3}, time_mlp.1, to_time_cond.0, to_time_tokens.0,
// seqTransEncoder.stack.i, final_layer); the decoder layers' inner names are core/nn's.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/nn/activation.hpp"
#include "core/nn/layer_norm.hpp"
#include "core/nn/linear.hpp"
#include "core/nn/param_layout.hpp"
#include "core/nn/transformer.hpp"

namespace dancerl::diffusion {

using nn::Index;
using nn::Matrix;

inline constexpr Index kMotionChannels = 151;  // the EDGE frame (core/motion/edge_frame.hpp)
inline constexpr Index kMusicChannels = 35;    // EDGE "baseline" features (core/music)
inline constexpr Index kWindowFrames = 150;    // 5 s at 30 fps

struct DenoiserConfig {
  Index frames = kWindowFrames;  // tokens per sequence; null_cond_embed has this many rows
  Index motion_channels = kMotionChannels;
  Index music_channels = kMusicChannels;
  Index width = 128;
  Index layers = 4;                  // decoder layers
  Index heads = 4;                   // width % heads == 0, width / heads even (RoPE)
  Index feedforward = 256;           // hidden width of every feed-forward block
  Index music_encoder_layers = 2;    // EDGE: 2
  Index time_hidden_multiplier = 4;  // time MLP hidden width = multiplier * width (EDGE: 4)
  double dropout = 0.1;              // every dropout in the layers (EDGE: 0.1), training only

  // EDGE's tests-sized, 2-core and original sizes.
  static DenoiserConfig tiny();   // width 64, 2 layers, 2 heads, FF 128
  static DenoiserConfig small();  // width 128, 4 layers, 4 heads, FF 256
  static DenoiserConfig edge();   // width 512, 8 layers, 8 heads, FF 1024
  // "tiny", "small", "edge"; anything else is an error naming the choices.
  static Result<DenoiserConfig> preset(const std::string& name);

  Index time_hidden() const { return time_hidden_multiplier * width; }
  // Shapes that cannot build a model (width % heads, odd head_dim, non-positive sizes).
  Status validate() const;
  bool operator==(const DenoiserConfig&) const = default;
};

template <class T>
class Denoiser {
 public:
  using ParamsView = nn::ParamsView<T>;
  using GradsView = nn::GradsView<T>;

  // What depends on the music alone (encode_music), and the gradient accumulated for it.
  struct MusicWorkspace {
    Index sequences = 0;
    std::vector<uint8_t> keep;  // (S) 1: the music is used, 0: the null embedding
    bool any_kept = false;
    typename nn::Linear<T>::Workspace projection;
    std::vector<typename nn::EncoderLayer<T>::Workspace> encoder;
    Matrix<T> tokens;  // (S*F x W) encoder output or null_cond_embed, per sequence
    Matrix<T> pooled;  // (S x W) mean of tokens over the frames
    typename nn::LayerNorm<T>::Workspace pool_norm;
    typename nn::Linear<T>::Workspace pool_linear1;
    typename nn::Activation<T>::Workspace pool_activation;
    typename nn::Linear<T>::Workspace pool_linear2;
    Matrix<T> hidden;  // (S x W) pool_linear2 output or null_cond_hidden
    typename nn::LayerNorm<T>::Workspace context_norm;  // y: norm_cond(tokens) (S*F x W)
    std::vector<nn::FixedContext<T>> cross;             // (layers) keys and values of those rows
    // Accumulated by backward_denoise (zeroed by encode_music), consumed by backward_music.
    Matrix<T> d_tokens;            // (S*F x W)
    Matrix<T> d_hidden;            // (S x W)
    Matrix<T> d_projected_hidden;  // (S x W) scratch
    Matrix<T> d_encoded;           // (S*F x W) scratch
    Matrix<T> d_context;           // (S*F x W) scratch: of norm_cond(tokens)
  };

  // One denoise() pass and what its backward needs.
  struct DenoiseWorkspace {
    Index sequences = 0;
    Matrix<T> time_embedding;                       // (S x W) sinusoidal
    typename nn::Linear<T>::Workspace time_linear;  // (S x 4W)
    typename nn::Activation<T>::Workspace time_activation;
    typename nn::Linear<T>::Workspace time_cond;            // (S x W)
    typename nn::Linear<T>::Workspace time_tokens;          // (S x 2W)
    Matrix<T> cond;                                         // (S x W) time_cond + music hidden
    typename nn::Activation<T>::Workspace film_activation;  // y: (S x W) the FiLM condition
    typename nn::Linear<T>::Workspace input;                // (S*F x W)
    Matrix<T> context_raw;                                  // (2S x W) the time tokens
    typename nn::LayerNorm<T>::Workspace context_norm;      // y: the context
    std::vector<typename nn::DecoderLayer<T>::Workspace> layers;
    typename nn::Linear<T>::Workspace output;  // y: (S*F x 151) x0_hat
    Matrix<T> d_context;                       // (2S x W)
    Matrix<T> d_film_cond;                     // (S x W)
    Matrix<T> d_time_tokens;                   // (S x 2W)
    Matrix<T> d_time_hidden;                   // (S x 4W)
  };

  struct Workspace {
    MusicWorkspace music;
    DenoiseWorkspace denoise;
  };

  explicit Denoiser(const DenoiserConfig& config);

  const DenoiserConfig& config() const { return config_; }
  const nn::ParamLayout& layout() const { return layout_; }
  Index parameter_count() const { return layout_.size(); }

  // The whole network: encode_music then denoise. x_t (S*F x 151), timesteps (S) in
  // [0, 1000), music (S*F x 35), keep_music (S). Returns x0_hat (S*F x 151) inside ws.
  // x_t and music must stay alive and unchanged until backward.
  const Matrix<T>& forward(ParamsView params, const Matrix<T>& x_t, std::span<const int> timesteps,
                           const Matrix<T>& music, std::span<const uint8_t> keep_music,
                           const nn::Pass& pass, Workspace& ws) const;
  // grads += dL/dparams for dL/dx0_hat = d_x0 (S*F x 151).
  void backward(ParamsView params, const Matrix<T>& d_x0, Workspace& ws, GradsView grads) const;

  // The music condition of S sequences; zeroes the accumulated music gradient.
  void encode_music(ParamsView params, const Matrix<T>& music, std::span<const uint8_t> keep_music,
                    const nn::Pass& pass, MusicWorkspace& ws) const;
  // x0_hat for the sequences of the last encode_music (same S); x_t and music must stay
  // alive and unchanged until backward_denoise (which adds to music's gradients).
  //
  // copies > 1: the S sequences are `copies` groups of P = S / copies that share x_t and the
  // timestep (classifier-free guidance: the same latent with and without its music), x_t
  // holds one group (P*F rows), timesteps all S (group g's sequence i at g * P + i, equal
  // across groups). The input projection and the first layer's self-attention depend on
  // x_t and t alone, so they run once for the P sequences (for the small preset an eighth
  // of a pass's multiply-adds, and the attention's softmax and RoPE); x0_hat is still
  // (S*F x 151), equal to a pass on x_t repeated up to the float sums' order. Dropout must
  // be off.
  const Matrix<T>& denoise(ParamsView params, const Matrix<T>& x_t, std::span<const int> timesteps,
                           MusicWorkspace& music, const nn::Pass& pass, DenoiseWorkspace& ws,
                           Index copies = 1) const;
  // Backward of the last denoise: grads += its parameter gradient, and music's accumulated
  // gradients (d_tokens, d_hidden, the layers' cross.d_kv) += the gradient with respect to
  // the music condition.
  void backward_denoise(ParamsView params, const Matrix<T>& d_x0, DenoiseWorkspace& ws,
                        MusicWorkspace& music, GradsView grads) const;
  // Backward of encode_music for the accumulated music gradient (grads +=).
  void backward_music(ParamsView params, MusicWorkspace& ws, GradsView grads) const;

 private:
  DenoiserConfig config_;
  nn::ParamLayout layout_;
  nn::Linear<T> input_projection_;
  nn::Linear<T> cond_projection_;
  std::vector<nn::EncoderLayer<T>> cond_encoder_;
  nn::ParamSpan null_cond_embed_;   // (F x W)
  nn::ParamSpan null_cond_hidden_;  // (1 x W)
  nn::LayerNorm<T> pool_norm_;
  nn::Linear<T> pool_linear1_;
  nn::Activation<T> pool_activation_{nn::ActivationKind::silu};
  nn::Linear<T> pool_linear2_;
  nn::Linear<T> time_linear_;
  nn::Activation<T> mish_{nn::ActivationKind::mish};
  nn::Linear<T> time_cond_;
  nn::Linear<T> time_tokens_;
  nn::LayerNorm<T> context_norm_;
  std::vector<nn::DecoderLayer<T>> layers_;
  nn::Linear<T> final_layer_;
};

// EDGE's SinusoidalPosEmb: [sin(t f_i), cos(t f_i)], f_i = exp(-i log(10000) / (W/2 - 1)),
// i < W/2. Writes (S x width), computed in double.
template <class T>
void sinusoidal_embedding(std::span<const int> timesteps, Index width, Matrix<T>& out);

}  // namespace dancerl::diffusion
