#include "core/nn/attention.hpp"

#include <cmath>
#include <span>

#include "core/common/checksum.hpp"
#include "core/nn/gemm.hpp"
#include "core/nn/random.hpp"

namespace dancerl::nn {

namespace {

// Where the heads of q, k or v live: columns [col, col + heads*head_dim) of `source`.
template <class T>
struct HeadColumns {
  const Matrix<T>* source;
  Index col;
};

struct Shape {
  Index sequences;
  Index tokens;          // queries per sequence
  Index context_tokens;  // keys per sequence
  Index heads;
  Index head_dim;
};

// Dropout on the attention weights for one forward pass.
struct WeightDropout {
  double p = 0.0;
  uint64_t stream = 0;
  Pass pass;
};

// Draws the keep mask of the weights of (sequence s, head h): element (i, j) is counter
// ((global_sequence * heads + h) * tokens + i) * context_tokens + j.
template <class T, class Block>
void draw_keep_mask(const WeightDropout& dropout, Index s, Index h, Index heads, Block keep) {
  const T keep_scale = static_cast<T>(1.0 / (1.0 - dropout.p));
  const auto threshold = static_cast<uint64_t>(dropout.p * 0x1.0p53);
  const auto n = static_cast<uint64_t>(keep.rows());
  const auto m = static_cast<uint64_t>(keep.cols());
  const auto block = static_cast<uint64_t>((dropout.pass.first_sequence + s) * heads + h);
  for (Index i = 0; i < keep.rows(); ++i) {
    const uint64_t base = (block * n + static_cast<uint64_t>(i)) * m;
    for (Index j = 0; j < keep.cols(); ++j) {
      const uint64_t bits =
          random_bits(dropout.pass.seed, dropout.stream, base + static_cast<uint64_t>(j));
      keep(i, j) = (bits >> 11) >= threshold ? keep_scale : T(0);
    }
  }
}

// probs and attended (see the workspaces) from q, k, v; with dropout active also the
// mask and the dropped weights in `state`.
template <class T>
void attend_forward(HeadColumns<T> q, HeadColumns<T> k, HeadColumns<T> v, const Shape& shape,
                    const WeightDropout& dropout, Matrix<T>& probs, AttentionDropoutState<T>& state,
                    Matrix<T>& attended) {
  const Index n = shape.tokens;
  const Index m = shape.context_tokens;
  const Index d = shape.head_dim;
  const T scale = T(1) / std::sqrt(static_cast<T>(d));
  probs.resize(shape.sequences * shape.heads * n, m);
  attended.resize(shape.sequences * n, shape.heads * d);
  state.active = dropout.pass.training && dropout.p > 0.0;
  if (state.active) {
    state.keep.resize(probs.rows(), m);
    state.dropped.resize(probs.rows(), m);
  }
  for (Index s = 0; s < shape.sequences; ++s) {
    for (Index h = 0; h < shape.heads; ++h) {
      const auto q_h = q.source->block(s * n, q.col + h * d, n, d);
      const auto k_h = k.source->block(s * m, k.col + h * d, m, d);
      const auto v_h = v.source->block(s * m, v.col + h * d, m, d);
      auto p = probs.middleRows((s * shape.heads + h) * n, n);
      gemm<T>(T(1), q_h, Op::none, k_h, Op::transpose, T(0), p);  // q_h k_h^T
      // Row softmax of scale * scores, shifted by the row maximum.
      for (Index i = 0; i < n; ++i) {
        auto row = p.row(i);
        const T top = row.maxCoeff();
        row.array() = ((row.array() - top) * scale).exp();
        row *= T(1) / row.sum();
      }
      if (state.active) {
        auto keep = state.keep.middleRows((s * shape.heads + h) * n, n);
        draw_keep_mask<T>(dropout, s, h, shape.heads, keep);
        auto dropped = state.dropped.middleRows((s * shape.heads + h) * n, n);
        dropped = p.cwiseProduct(keep);
        gemm<T>(T(1), dropped, Op::none, v_h, Op::none, T(0), attended.block(s * n, h * d, n, d));
      } else {
        gemm<T>(T(1), p, Op::none, v_h, Op::none, T(0), attended.block(s * n, h * d, n, d));
      }
    }
  }
}

// Gradients with respect to q, k, v (written, not accumulated, into their columns of dq,
// dk, dv) from the gradient with respect to attended.
template <class T>
void attend_backward(HeadColumns<T> q, HeadColumns<T> k, HeadColumns<T> v, const Shape& shape,
                     const Matrix<T>& probs, const AttentionDropoutState<T>& state,
                     const Matrix<T>& d_attended, Matrix<T>& dq, Index dq_col, Matrix<T>& dk,
                     Index dk_col, Matrix<T>& dv, Index dv_col, Matrix<T>& d_scores) {
  const Index n = shape.tokens;
  const Index m = shape.context_tokens;
  const Index d = shape.head_dim;
  const T scale = T(1) / std::sqrt(static_cast<T>(d));
  d_scores.resize(n, m);
  for (Index s = 0; s < shape.sequences; ++s) {
    for (Index h = 0; h < shape.heads; ++h) {
      const auto q_h = q.source->block(s * n, q.col + h * d, n, d);
      const auto k_h = k.source->block(s * m, k.col + h * d, m, d);
      const auto v_h = v.source->block(s * m, v.col + h * d, m, d);
      const Index first = (s * shape.heads + h) * n;
      const auto p = probs.middleRows(first, n);
      const auto d_out = d_attended.block(s * n, h * d, n, d);
      if (state.active) {
        gemm<T>(T(1), state.dropped.middleRows(first, n), Op::transpose, d_out, Op::none, T(0),
                dv.block(s * m, dv_col + h * d, m, d));
        gemm<T>(T(1), d_out, Op::none, v_h, Op::transpose, T(0), d_scores);
        d_scores.array() *= state.keep.middleRows(first, n).array();
      } else {
        gemm<T>(T(1), p, Op::transpose, d_out, Op::none, T(0),
                dv.block(s * m, dv_col + h * d, m, d));
        gemm<T>(T(1), d_out, Op::none, v_h, Op::transpose, T(0), d_scores);
      }
      // Softmax backward, times the score scale: dS = scale * P o (dP - rowsum(dP o P)).
      for (Index i = 0; i < n; ++i) {
        auto row = d_scores.row(i);
        const T dot = row.dot(p.row(i));
        row.array() = (row.array() - dot) * p.row(i).array() * scale;
      }
      gemm<T>(T(1), d_scores, Op::none, k_h, Op::none, T(0), dq.block(s * n, dq_col + h * d, n, d));
      gemm<T>(T(1), d_scores, Op::transpose, q_h, Op::none, T(0),
              dk.block(s * m, dk_col + h * d, m, d));
    }
  }
}

// Applies (or undoes) RoPE on the heads at `col` of every sequence of m.
template <class T>
void rotate_sequences(Matrix<T>& m, Index col, Index sequences, Index heads,
                      const RopeTable<T>& table, RopeConvention convention, bool inverse) {
  for (Index s = 0; s < sequences; ++s) {
    apply_rope(m, s * table.tokens, col, heads, table, convention, inverse);
  }
}

uint64_t stream_of(const std::string& name) {
  return crc32_of(std::span<const char>(name.data(), name.size()));
}

Index head_dim_of(const AttentionConfig& config) {
  DANCERL_NN_CHECK(config.dropout >= 0.0 && config.dropout < 1.0,
                   "attention dropout outside [0, 1)");
  DANCERL_NN_CHECK(config.heads > 0 && config.width % config.heads == 0,
                   "attention width must be a multiple of heads");
  const Index head_dim = config.width / config.heads;
  DANCERL_NN_CHECK(!config.rope.enabled || head_dim % 2 == 0, "RoPE needs an even head_dim");
  return head_dim;
}

}  // namespace

double attention_core_flops(Index sequences, Index tokens, Index context_tokens, Index width) {
  return 4.0 * static_cast<double>(sequences) * static_cast<double>(tokens) *
         static_cast<double>(context_tokens) * static_cast<double>(width);
}

// ---- self-attention ----

template <class T>
SelfAttention<T>::SelfAttention(ParamLayout& layout, const std::string& name,
                                const AttentionConfig& config)
    : config_(config), dropout_stream_(stream_of(join_name(name, "attention_dropout"))) {
  head_dim_of(config_);
  const Index width = config_.width;
  config_.context_width = width;
  const double xavier = std::sqrt(6.0 / static_cast<double>(width + 3 * width));
  in_weight_ =
      layout.add(join_name(name, "in_proj_weight"), 3 * width, width, InitSpec::uniform(xavier));
  in_bias_ = layout.add(join_name(name, "in_proj_bias"), 1, 3 * width, InitSpec::zeros());
  out_proj_ =
      Linear<T>(layout, join_name(name, "out_proj"), width, width,
                InitSpec::uniform(1.0 / std::sqrt(static_cast<double>(width))), InitSpec::zeros());
}

template <class T>
const Matrix<T>& SelfAttention<T>::forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                                           const Pass& pass, Workspace& ws) const {
  const Index width = config_.width;
  DANCERL_NN_CHECK(x.cols() == width, "SelfAttention input width");
  DANCERL_NN_CHECK(tokens > 0 && x.rows() % tokens == 0, "SelfAttention: rows % tokens != 0");
  const Shape shape{x.rows() / tokens, tokens, tokens, config_.heads, head_dim_of(config_)};
  ws.x = &x;
  ws.tokens = tokens;
  ws.qkv.resize(x.rows(), 3 * width);
  ws.qkv.rowwise() = row_view(params, in_bias_);
  gemm<T>(T(1), x, Op::none, view(params, in_weight_), Op::transpose, T(1), ws.qkv);
  if (config_.rope.enabled) {
    ws.rope.build(tokens, shape.head_dim, config_.rope);
    for (const Index col : {Index(0), width}) {
      rotate_sequences(ws.qkv, col, shape.sequences, shape.heads, ws.rope, config_.rope.convention,
                       false);
    }
  }
  attend_forward<T>({&ws.qkv, 0}, {&ws.qkv, width}, {&ws.qkv, 2 * width}, shape,
                    WeightDropout{config_.dropout, dropout_stream_, pass}, ws.probs, ws.dropout,
                    ws.attended);
  return out_proj_.forward(params, ws.attended, ws.out);
}

template <class T>
const Matrix<T>& SelfAttention<T>::backward(ParamsView<T> params, const Matrix<T>& dy,
                                            Workspace& ws, GradsView<T> grads) const {
  DANCERL_NN_CHECK(ws.x != nullptr && dy.rows() == ws.x->rows(),
                   "SelfAttention backward shape (forward not run?)");
  const Index width = config_.width;
  const Shape shape{dy.rows() / ws.tokens, ws.tokens, ws.tokens, config_.heads,
                    head_dim_of(config_)};
  const Matrix<T>& d_attended = out_proj_.backward(params, dy, ws.out, grads);
  ws.d_qkv.resize(dy.rows(), 3 * width);
  attend_backward<T>({&ws.qkv, 0}, {&ws.qkv, width}, {&ws.qkv, 2 * width}, shape, ws.probs,
                     ws.dropout, d_attended, ws.d_qkv, 0, ws.d_qkv, width, ws.d_qkv, 2 * width,
                     ws.d_scores);
  if (config_.rope.enabled) {
    for (const Index col : {Index(0), width}) {
      rotate_sequences(ws.d_qkv, col, shape.sequences, shape.heads, ws.rope,
                       config_.rope.convention, true);
    }
  }
  gemm<T>(T(1), ws.d_qkv, Op::transpose, *ws.x, Op::none, T(1), view(grads, in_weight_));
  add_column_sums<T>(ws.d_qkv, row_view(grads, in_bias_));
  ws.dx.resize(dy.rows(), width);
  gemm<T>(T(1), ws.d_qkv, Op::none, view(params, in_weight_), Op::none, T(0), ws.dx);
  return ws.dx;
}

// ---- cross-attention ----

template <class T>
CrossAttention<T>::CrossAttention(ParamLayout& layout, const std::string& name,
                                  const AttentionConfig& config)
    : config_(config), dropout_stream_(stream_of(join_name(name, "attention_dropout"))) {
  head_dim_of(config_);
  const Index width = config_.width;
  if (config_.context_width == 0) config_.context_width = width;
  const Index context_width = config_.context_width;
  q_proj_ = Linear<T>(layout, join_name(name, "q_proj"), width, width,
                      InitSpec::uniform(std::sqrt(6.0 / static_cast<double>(2 * width))),
                      InitSpec::zeros());
  kv_proj_ =
      Linear<T>(layout, join_name(name, "kv_proj"), context_width, 2 * width,
                InitSpec::uniform(std::sqrt(6.0 / static_cast<double>(width + context_width))),
                InitSpec::zeros());
  out_proj_ =
      Linear<T>(layout, join_name(name, "out_proj"), width, width,
                InitSpec::uniform(1.0 / std::sqrt(static_cast<double>(width))), InitSpec::zeros());
}

template <class T>
const Matrix<T>& CrossAttention<T>::forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                                            const Matrix<T>& context, Index context_tokens,
                                            const Pass& pass, Workspace& ws) const {
  DANCERL_NN_CHECK(x.cols() == config_.width && context.cols() == config_.context_width,
                   "CrossAttention input widths");
  DANCERL_NN_CHECK(tokens > 0 && context_tokens > 0 && x.rows() % tokens == 0 &&
                       x.rows() / tokens * context_tokens == context.rows(),
                   "CrossAttention: x and context hold different numbers of sequences");
  ws.tokens = tokens;
  ws.context_tokens = context_tokens;
  ws.fixed = nullptr;
  q_proj_.forward(params, x, ws.q_proj);
  kv_proj_.forward(params, context, ws.kv_proj);
  if (config_.rope.enabled) {
    ws.rope_k.build(context_tokens, head_dim_of(config_), config_.rope);
    rotate_sequences(ws.kv_proj.y, 0, x.rows() / tokens, config_.heads, ws.rope_k,
                     config_.rope.convention, false);
  }
  return attend(params, ws.kv_proj.y, pass, ws);
}

template <class T>
const Matrix<T>& CrossAttention<T>::forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                                            FixedContext<T>& fixed, const Matrix<T>& context,
                                            Index context_tokens, const Pass& pass,
                                            Workspace& ws) const {
  const Index width = config_.width;
  DANCERL_NN_CHECK(x.cols() == width && context.cols() == config_.context_width,
                   "CrossAttention input widths");
  DANCERL_NN_CHECK(tokens > 0 && context_tokens >= 0 && x.rows() % tokens == 0 &&
                       x.rows() / tokens == fixed.sequences &&
                       fixed.sequences * context_tokens == context.rows(),
                   "CrossAttention: x, the fixed context and the context hold different "
                   "numbers of sequences");
  const Index sequences = fixed.sequences;
  ws.tokens = tokens;
  ws.context_tokens = context_tokens;
  ws.fixed = &fixed;
  q_proj_.forward(params, x, ws.q_proj);
  kv_proj_.forward(params, context, ws.kv_proj);
  if (config_.rope.enabled) {
    RopeConfig rest = config_.rope;  // the other tokens come after the fixed ones
    rest.first_position += fixed.tokens;
    ws.rope_rest.build(context_tokens, head_dim_of(config_), rest);
    rotate_sequences(ws.kv_proj.y, 0, sequences, config_.heads, ws.rope_rest,
                     config_.rope.convention, false);
  }
  // Per sequence [fixed tokens; the others]: (sequences*(fixed + context_tokens) x 2 width).
  const Index all = fixed.tokens + context_tokens;
  ws.kv.resize(sequences * all, 2 * width);
  for (Index s = 0; s < sequences; ++s) {
    ws.kv.middleRows(s * all, fixed.tokens) =
        fixed.kv_proj.y.middleRows(s * fixed.tokens, fixed.tokens);
    ws.kv.middleRows(s * all + fixed.tokens, context_tokens) =
        ws.kv_proj.y.middleRows(s * context_tokens, context_tokens);
  }
  return attend(params, ws.kv, pass, ws);
}

template <class T>
const Matrix<T>& CrossAttention<T>::attend(ParamsView<T> params, const Matrix<T>& kv,
                                           const Pass& pass, Workspace& ws) const {
  const Index width = config_.width;
  const Index sequences = ws.q_proj.y.rows() / ws.tokens;
  const Shape shape{sequences, ws.tokens, kv.rows() / sequences, config_.heads,
                    head_dim_of(config_)};
  if (config_.rope.enabled) {
    ws.rope_q.build(ws.tokens, shape.head_dim, config_.rope);
    rotate_sequences(ws.q_proj.y, 0, sequences, shape.heads, ws.rope_q, config_.rope.convention,
                     false);
  }
  attend_forward<T>({&ws.q_proj.y, 0}, {&kv, 0}, {&kv, width}, shape,
                    WeightDropout{config_.dropout, dropout_stream_, pass}, ws.probs, ws.dropout,
                    ws.attended);
  return out_proj_.forward(params, ws.attended, ws.out);
}

template <class T>
const Matrix<T>& CrossAttention<T>::backward(ParamsView<T> params, const Matrix<T>& dy,
                                             Workspace& ws, GradsView<T> grads) const {
  DANCERL_NN_CHECK(ws.tokens > 0 && dy.rows() == ws.q_proj.y.rows(),
                   "CrossAttention backward shape (forward not run?)");
  const Index width = config_.width;
  const Index sequences = dy.rows() / ws.tokens;
  const Index fixed_tokens = ws.fixed == nullptr ? 0 : ws.fixed->tokens;
  const Index all = fixed_tokens + ws.context_tokens;
  const Matrix<T>& kv = ws.fixed == nullptr ? ws.kv_proj.y : ws.kv;
  const Shape shape{sequences, ws.tokens, all, config_.heads, head_dim_of(config_)};
  const Matrix<T>& d_attended = out_proj_.backward(params, dy, ws.out, grads);
  ws.d_q.resize(dy.rows(), width);
  ws.d_kv.resize(kv.rows(), 2 * width);
  attend_backward<T>({&ws.q_proj.y, 0}, {&kv, 0}, {&kv, width}, shape, ws.probs, ws.dropout,
                     d_attended, ws.d_q, 0, ws.d_kv, 0, ws.d_kv, width, ws.d_scores);
  Matrix<T>* d_rest = &ws.d_kv;  // the gradient of the projected context tokens
  const RopeTable<T>* rope_rest = &ws.rope_k;
  if (ws.fixed != nullptr) {
    // The fixed tokens' rows accumulate (their kv_proj backward runs once, backward_fixed).
    FixedContext<T>& fixed = *ws.fixed;
    ws.d_kv_rest.resize(sequences * ws.context_tokens, 2 * width);
    for (Index s = 0; s < sequences; ++s) {
      fixed.d_kv.middleRows(s * fixed_tokens, fixed_tokens) +=
          ws.d_kv.middleRows(s * all, fixed_tokens);
      ws.d_kv_rest.middleRows(s * ws.context_tokens, ws.context_tokens) =
          ws.d_kv.middleRows(s * all + fixed_tokens, ws.context_tokens);
    }
    d_rest = &ws.d_kv_rest;
    rope_rest = &ws.rope_rest;
  }
  if (config_.rope.enabled) {
    rotate_sequences(ws.d_q, 0, shape.sequences, shape.heads, ws.rope_q, config_.rope.convention,
                     true);
    rotate_sequences(*d_rest, 0, shape.sequences, shape.heads, *rope_rest, config_.rope.convention,
                     true);
  }
  kv_proj_.backward(params, *d_rest, ws.kv_proj, grads);
  return q_proj_.backward(params, ws.d_q, ws.q_proj, grads);
}

template <class T>
void CrossAttention<T>::precompute(ParamsView<T> params, const Matrix<T>& context, Index tokens,
                                   FixedContext<T>& fixed) const {
  DANCERL_NN_CHECK(
      context.cols() == config_.context_width && tokens > 0 && context.rows() % tokens == 0,
      "CrossAttention fixed context: not (sequences*tokens x context width)");
  fixed.tokens = tokens;
  fixed.sequences = context.rows() / tokens;
  kv_proj_.forward(params, context, fixed.kv_proj);
  if (config_.rope.enabled) {
    fixed.rope.build(tokens, head_dim_of(config_), config_.rope);
    rotate_sequences(fixed.kv_proj.y, 0, fixed.sequences, config_.heads, fixed.rope,
                     config_.rope.convention, false);
  }
  fixed.d_kv.setZero(fixed.kv_proj.y.rows(), 2 * config_.width);
}

template <class T>
void CrossAttention<T>::backward_fixed(ParamsView<T> params, FixedContext<T>& fixed,
                                       GradsView<T> grads) const {
  if (config_.rope.enabled) {
    rotate_sequences(fixed.d_kv, 0, fixed.sequences, config_.heads, fixed.rope,
                     config_.rope.convention, true);
  }
  kv_proj_.backward(params, fixed.d_kv, fixed.kv_proj, grads);
}

template class SelfAttention<float>;
template class SelfAttention<double>;
template class CrossAttention<float>;
template class CrossAttention<double>;

}  // namespace dancerl::nn
