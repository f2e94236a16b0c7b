#pragma once
// Multi-head attention, as PyTorch's nn.MultiheadAttention (batch_first, no masks, dropout
// on the attention weights in training), with rotary position embedding (rope.hpp) on each
// head of the projected queries and keys:
//   q = x Wq^T + bq,  k = c Wk^T + bk,  v = c Wv^T + bv         (c = x for self-attention)
//   q, k <- RoPE(q), RoPE(k)                                     per head, if enabled
//   out_h = dropout(softmax(q_h k_h^T / sqrt(head_dim))) v_h,  y = [out_1 .. out_H] Wo^T + bo
// Every sequence attends only to itself: x is (sequences*tokens x width) and the context
// (sequences*context_tokens x context_width); the per-head products run per sequence.
//
// Parameter names and shapes are PyTorch's: self-attention has "<name>.in_proj_weight"
// (3 width x width) and "<name>.in_proj_bias" (1 x 3 width), rows [q; k; v];
// cross-attention has "<name>.q_proj.{weight,bias}" (width x width) and
// "<name>.kv_proj.{weight,bias}" (2 width x context_width), rows [k; v] (with context_width
// == width, in_proj_weight = [q_proj.weight; kv_proj.weight]); both have
// "<name>.out_proj.{weight,bias}". Initialization as PyTorch: Xavier-uniform projections,
// zero projection biases, out_proj weight U(+-1/sqrt(width)), zero out_proj bias.

#include <string>

#include "core/nn/dropout.hpp"
#include "core/nn/linear.hpp"
#include "core/nn/rope.hpp"

namespace dancerl::nn {

struct AttentionConfig {
  Index width = 128;        // model width: queries and the output
  Index heads = 4;          // width % heads == 0; head_dim = width / heads (even with RoPE)
  Index context_width = 0;  // cross-attention: width of the context tokens (0: = width)
  RopeConfig rope;          // on q and k; for cross-attention the context tokens are at
                            // positions first_position .. first_position+context_tokens-1
  double dropout = 0.0;     // on the attention weights, in training (Pass::training); the
                            // mask of weight (sequence, head, i, j) is keyed by the global
                            // sequence index, like Dropout's
};

// The attention weights' dropout state inside a workspace.
template <class T>
struct AttentionDropoutState {
  bool active = false;
  Matrix<T> keep;     // (like probs) 0 or 1 / (1 - p)
  Matrix<T> dropped;  // (like probs) probs o keep: what multiplies v
};

template <class T>
class SelfAttention {
 public:
  struct Workspace {
    const Matrix<T>* x = nullptr;  // (rows x width) forward's input
    Index tokens = 0;
    Matrix<T> qkv;    // (rows x 3 width) [q | k | v], q and k rotated
    Matrix<T> probs;  // (sequences*heads*tokens x tokens): head h of sequence s at rows
                      // (s*heads + h)*tokens; row i holds the weights of query i
    AttentionDropoutState<T> dropout;
    Matrix<T> attended;                 // (rows x width) heads concatenated, before out_proj
    typename Linear<T>::Workspace out;  // out.y is the output (rows x width)
    RopeTable<T> rope;
    Matrix<T> d_qkv;     // (rows x 3 width)
    Matrix<T> d_scores;  // (tokens x tokens) scratch
    Matrix<T> dx;        // (rows x width)
  };

  SelfAttention() = default;
  SelfAttention(ParamLayout& layout, const std::string& name, const AttentionConfig& config);

  // x (sequences*tokens x width) must outlive backward. Without a Pass: inference.
  const Matrix<T>& forward(ParamsView<T> params, const Matrix<T>& x, Index tokens, const Pass& pass,
                           Workspace& ws) const;
  const Matrix<T>& forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                           Workspace& ws) const {
    return forward(params, x, tokens, Pass{}, ws);
  }
  const Matrix<T>& forward(ParamsView<T>, Matrix<T>&&, Index, const Pass&,
                           Workspace&) const = delete;
  const Matrix<T>& forward(ParamsView<T>, Matrix<T>&&, Index, Workspace&) const = delete;
  const Matrix<T>& backward(ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                            GradsView<T> grads) const;

  const AttentionConfig& config() const { return config_; }

 private:
  AttentionConfig config_;
  uint64_t dropout_stream_ = 0;
  ParamSpan in_weight_;
  ParamSpan in_bias_;
  Linear<T> out_proj_;
};

// The leading tokens of every sequence's cross-attention context when they stay the same
// over many forward passes (the music tokens over a chain's denoising steps): their keys and
// values are projected once (CrossAttention::precompute), each forward pass projects only
// the remaining tokens and puts them after these, and each backward pass adds the fixed
// tokens' key/value gradient to d_kv, which backward_fixed pushes through kv_proj once
// (kv_proj is linear and its input fixed, so the sum of the passes' gradients equals one
// backward of the summed d_kv).
template <class T>
struct FixedContext {
  Index tokens = 0;  // fixed tokens per sequence
  Index sequences = 0;
  typename Linear<T>::Workspace kv_proj;  // y: (sequences*tokens x 2 width) [k | v], k rotated
  RopeTable<T> rope;                      // positions first_position .. + tokens - 1
  Matrix<T> d_kv;                         // (sequences*tokens x 2 width) accumulated, rotated frame
  // After backward_fixed: the gradient with respect to the fixed context.
  const Matrix<T>& d_context() const { return kv_proj.dx; }
};

template <class T>
class CrossAttention {
 public:
  struct Workspace {
    Index tokens = 0;
    Index context_tokens = 0;
    FixedContext<T>* fixed = nullptr;       // forward's fixed leading context tokens, if any
    Matrix<T> kv;                           // with fixed tokens: (sequences*all tokens x 2 width)
    RopeTable<T> rope_rest;                 // with fixed tokens: positions of the others
    Matrix<T> d_kv_rest;                    // with fixed tokens: (context rows x 2 width)
    typename Linear<T>::Workspace q_proj;   // y: (rows x width) q, rotated
    typename Linear<T>::Workspace kv_proj;  // y: (context rows x 2 width) [k | v], k rotated
    Matrix<T> probs;                        // (sequences*heads*tokens x context_tokens)
    AttentionDropoutState<T> dropout;
    Matrix<T> attended;                 // (rows x width)
    typename Linear<T>::Workspace out;  // out.y is the output (rows x width)
    RopeTable<T> rope_q;
    RopeTable<T> rope_k;
    Matrix<T> d_q;       // (rows x width)
    Matrix<T> d_kv;      // (context rows x 2 width)
    Matrix<T> d_scores;  // (tokens x context_tokens) scratch
    // After backward: the gradient with respect to the context.
    const Matrix<T>& d_context() const { return kv_proj.dx; }
  };

  CrossAttention() = default;
  CrossAttention(ParamLayout& layout, const std::string& name, const AttentionConfig& config);

  // x (sequences*tokens x width) and context (sequences*context_tokens x context_width)
  // must outlive backward. Without a Pass: inference.
  const Matrix<T>& forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                           const Matrix<T>& context, Index context_tokens, const Pass& pass,
                           Workspace& ws) const;
  const Matrix<T>& forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                           const Matrix<T>& context, Index context_tokens, Workspace& ws) const {
    return forward(params, x, tokens, context, context_tokens, Pass{}, ws);
  }
  const Matrix<T>& forward(ParamsView<T>, Matrix<T>&&, Index, const Matrix<T>&, Index, const Pass&,
                           Workspace&) const = delete;
  const Matrix<T>& forward(ParamsView<T>, const Matrix<T>&, Index, Matrix<T>&&, Index, const Pass&,
                           Workspace&) const = delete;
  const Matrix<T>& forward(ParamsView<T>, Matrix<T>&&, Index, const Matrix<T>&, Index,
                           Workspace&) const = delete;
  const Matrix<T>& forward(ParamsView<T>, const Matrix<T>&, Index, Matrix<T>&&, Index,
                           Workspace&) const = delete;
  // The same attention to [fixed tokens; context] per sequence: fixed (from precompute,
  // same sequences) is read in forward and its d_kv accumulated in backward, so it must
  // outlive backward; context (sequences*context_tokens x context_width) holds only the
  // other tokens, and ws.d_context() only their gradient.
  const Matrix<T>& forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                           FixedContext<T>& fixed, const Matrix<T>& context, Index context_tokens,
                           const Pass& pass, Workspace& ws) const;
  // Returns the gradient with respect to x; ws.d_context() holds the context's.
  const Matrix<T>& backward(ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                            GradsView<T> grads) const;

  // Keys and values of the fixed leading tokens (sequences*tokens x context_width), which
  // must stay alive and unchanged until backward_fixed; zeroes fixed.d_kv.
  void precompute(ParamsView<T> params, const Matrix<T>& context, Index tokens,
                  FixedContext<T>& fixed) const;
  // grads += kv_proj's gradient for the accumulated fixed.d_kv; fixed.d_context() is the
  // fixed context's gradient.
  void backward_fixed(ParamsView<T> params, FixedContext<T>& fixed, GradsView<T> grads) const;

  const AttentionConfig& config() const { return config_; }

 private:
  const Matrix<T>& attend(ParamsView<T> params, const Matrix<T>& kv, const Pass& pass,
                          Workspace& ws) const;

  AttentionConfig config_;
  uint64_t dropout_stream_ = 0;
  Linear<T> q_proj_;
  Linear<T> kv_proj_;
  Linear<T> out_proj_;
};

// Multiply-adds of one forward pass of the attention core (scores and weighted sum, per
// sequence), for FLOP counts: 2 * 2 * tokens * context_tokens * width.
double attention_core_flops(Index sequences, Index tokens, Index context_tokens, Index width);

}  // namespace dancerl::nn
