#pragma once
// Pre-norm transformer layers composed from the core/nn modules, as in EDGE (model.py):
//
//   FeedForward:   linear2(dropout(act(linear1(x))))
//   EncoderLayer:  h = x + dropout1(SA(norm1(x)));  y = h + dropout2(FF(norm2(h)))
//   DecoderLayer:  x1 = x  + FiLM1(dropout1(SA(norm1(x))), cond)
//                  x2 = x1 + FiLM2(dropout2(CA(norm2(x1), context)), cond)
//                  y  = x2 + FiLM3(dropout3(FF(norm3(x2))), cond)
// SA is self-attention with RoPE, CA cross-attention (queries from x, keys and values from
// the context, e.g. the music tokens plus two time tokens), FiLM (scale+1)*x+shift from the
// condition (e.g. Mish of the time embedding, applied once by the caller).
// Parameter names under the layer's name: norm1..3, self_attn, cross_attn, linear1,
// linear2, film1..3 (EDGE's cross-attention is called multihead_attn; ours is split into
// q_proj and kv_proj, see attention.hpp).

#include <string>

#include "core/nn/activation.hpp"
#include "core/nn/attention.hpp"
#include "core/nn/dropout.hpp"
#include "core/nn/film.hpp"
#include "core/nn/layer_norm.hpp"
#include "core/nn/linear.hpp"

namespace dancerl::nn {

struct TransformerLayerConfig {
  Index width = 128;
  Index heads = 4;
  Index feedforward = 512;  // hidden width of the feed-forward block
  Index context_width = 0;  // decoder: width of the context tokens (0: = width)
  Index cond_width = 0;     // decoder: width of the FiLM condition (0: = width)
  double dropout = 0.0;     // every dropout of the layer, the attention weights' included
                            // (EDGE: 0.1)
  ActivationKind activation = ActivationKind::gelu;
  RopeConfig rope;                   // self-attention
  bool rope_cross_attention = true;  // RoPE on the cross-attention q and k as well (EDGE)
  double layer_norm_eps = 1e-5;
};

template <class T>
class FeedForward {
 public:
  struct Workspace {
    typename Linear<T>::Workspace linear1;
    typename Activation<T>::Workspace activation;
    typename Dropout<T>::Workspace dropout;
    typename Linear<T>::Workspace linear2;
  };

  FeedForward() = default;
  // Registers "<name>.linear1" and "<name>.linear2" (prefix "" gives EDGE's layer-level
  // names when name is the layer's).
  FeedForward(ParamLayout& layout, const std::string& name, Index width, Index hidden,
              ActivationKind activation, double dropout);

  const Matrix<T>& forward(ParamsView<T> params, const Matrix<T>& x, Index tokens, const Pass& pass,
                           Workspace& ws) const;
  const Matrix<T>& forward(ParamsView<T>, Matrix<T>&&, Index, const Pass&,
                           Workspace&) const = delete;
  const Matrix<T>& backward(ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                            GradsView<T> grads) const;

 private:
  Linear<T> linear1_;
  Activation<T> activation_;
  Dropout<T> dropout_;
  Linear<T> linear2_;
};

template <class T>
class EncoderLayer {
 public:
  struct Workspace {
    typename LayerNorm<T>::Workspace norm1;
    typename SelfAttention<T>::Workspace self_attn;
    typename Dropout<T>::Workspace dropout1;
    Matrix<T> h;  // (rows x width)
    typename LayerNorm<T>::Workspace norm2;
    typename FeedForward<T>::Workspace feedforward;
    typename Dropout<T>::Workspace dropout2;
    Matrix<T> y;  // (rows x width)
    Matrix<T> d_h;
    Matrix<T> dx;
  };

  EncoderLayer() = default;
  EncoderLayer(ParamLayout& layout, const std::string& name, const TransformerLayerConfig& config);

  const Matrix<T>& forward(ParamsView<T> params, const Matrix<T>& x, Index tokens, const Pass& pass,
                           Workspace& ws) const;
  const Matrix<T>& backward(ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                            GradsView<T> grads) const;

 private:
  TransformerLayerConfig config_;
  LayerNorm<T> norm1_;
  SelfAttention<T> self_attn_;
  Dropout<T> dropout1_;
  LayerNorm<T> norm2_;
  FeedForward<T> feedforward_;
  Dropout<T> dropout2_;
};

template <class T>
class DecoderLayer {
 public:
  struct Workspace {
    typename LayerNorm<T>::Workspace norm1;
    typename SelfAttention<T>::Workspace self_attn;
    typename Dropout<T>::Workspace dropout1;
    typename FiLM<T>::Workspace film1;
    Matrix<T> x1;  // (rows x width)
    typename LayerNorm<T>::Workspace norm2;
    typename CrossAttention<T>::Workspace cross_attn;
    typename Dropout<T>::Workspace dropout2;
    typename FiLM<T>::Workspace film2;
    Matrix<T> x2;  // (rows x width)
    typename LayerNorm<T>::Workspace norm3;
    typename FeedForward<T>::Workspace feedforward;
    typename Dropout<T>::Workspace dropout3;
    typename FiLM<T>::Workspace film3;
    Matrix<T> y;  // (rows x width)
    Matrix<T> d_x2;
    Matrix<T> d_x1;
    Matrix<T> dx;      // (rows x width)
    Matrix<T> d_cond;  // (sequences x cond_width) after backward
    // A shared forward's (copies > 1): the self-attention's output repeated copies times
    // (FiLM1's input), and the copies' gradients of it summed.
    Index copies = 1;
    Matrix<T> attended_repeated;
    Matrix<T> d_attended_sum;
    // (sequences*context_tokens x context_width) after backward
    const Matrix<T>& d_context() const { return cross_attn.d_context(); }
  };

  DecoderLayer() = default;
  DecoderLayer(ParamLayout& layout, const std::string& name, const TransformerLayerConfig& config);

  // x (sequences*tokens x width), context (sequences*context_tokens x context_width),
  // cond (sequences x cond_width); context and cond must outlive backward (x is not kept).
  const Matrix<T>& forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                           const Matrix<T>& context, Index context_tokens, const Matrix<T>& cond,
                           const Pass& pass, Workspace& ws) const;
  const Matrix<T>& forward(ParamsView<T>, const Matrix<T>&, Index, Matrix<T>&&, Index,
                           const Matrix<T>&, const Pass&, Workspace&) const = delete;
  const Matrix<T>& forward(ParamsView<T>, const Matrix<T>&, Index, const Matrix<T>&, Index,
                           Matrix<T>&&, const Pass&, Workspace&) const = delete;
  // The same with the context's leading tokens fixed (precompute_context; the music tokens
  // of a chain): context holds only the other tokens (CrossAttention's fixed forward).
  const Matrix<T>& forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                           FixedContext<T>& fixed, const Matrix<T>& context, Index context_tokens,
                           const Matrix<T>& cond, const Pass& pass, Workspace& ws) const;
  // The same for `copies` groups of sequences that share their input: x holds one group
  // (P sequences), context and cond all copies * P (group g's sequence i is row block
  // g * P + i). Everything before FiLM1 (norm1, the self-attention) depends on x alone, so it
  // runs once for the P sequences; the output is copies * P sequences, the same as forward
  // on x repeated copies times. Dropout must be off (pass.training false or rate 0), since
  // a shared self-attention has one mask. backward returns dL/dx for the P sequences, the
  // copies' gradients summed.
  const Matrix<T>& forward_shared(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                                  Index copies, FixedContext<T>& fixed, const Matrix<T>& context,
                                  Index context_tokens, const Matrix<T>& cond, const Pass& pass,
                                  Workspace& ws) const;
  // Returns dL/dx; ws.d_context() and ws.d_cond hold the other two input gradients.
  const Matrix<T>& backward(ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                            GradsView<T> grads) const;

  // The cross-attention's keys and values of fixed leading context tokens, and the backward
  // of their accumulated gradient (CrossAttention::precompute / backward_fixed).
  void precompute_context(ParamsView<T> params, const Matrix<T>& context, Index tokens,
                          FixedContext<T>& fixed) const {
    cross_attn_.precompute(params, context, tokens, fixed);
  }
  void backward_context(ParamsView<T> params, FixedContext<T>& fixed, GradsView<T> grads) const {
    cross_attn_.backward_fixed(params, fixed, grads);
  }

 private:
  // forward with fixed == nullptr: the whole context in `context`; copies as in
  // forward_shared (1: not shared).
  const Matrix<T>& forward_with(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                                Index copies, FixedContext<T>* fixed, const Matrix<T>& context,
                                Index context_tokens, const Matrix<T>& cond, const Pass& pass,
                                Workspace& ws) const;

  TransformerLayerConfig config_;
  LayerNorm<T> norm1_;
  SelfAttention<T> self_attn_;
  Dropout<T> dropout1_;
  FiLM<T> film1_;
  LayerNorm<T> norm2_;
  CrossAttention<T> cross_attn_;
  Dropout<T> dropout2_;
  FiLM<T> film2_;
  LayerNorm<T> norm3_;
  FeedForward<T> feedforward_;
  Dropout<T> dropout3_;
  FiLM<T> film3_;
};

}  // namespace dancerl::nn
