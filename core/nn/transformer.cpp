#include "core/nn/transformer.hpp"

namespace dancerl::nn {

// ---- feed-forward ----

template <class T>
FeedForward<T>::FeedForward(ParamLayout& layout, const std::string& name, Index width, Index hidden,
                            ActivationKind activation, double dropout)
    : linear1_(layout, join_name(name, "linear1"), width, hidden),
      activation_(activation),
      dropout_(join_name(name, "dropout"), dropout),
      linear2_(layout, join_name(name, "linear2"), hidden, width) {}

template <class T>
const Matrix<T>& FeedForward<T>::forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                                         const Pass& pass, Workspace& ws) const {
  const Matrix<T>& hidden = linear1_.forward(params, x, ws.linear1);
  const Matrix<T>& activated = activation_.forward(hidden, ws.activation);
  const Matrix<T>& dropped = dropout_.forward(activated, tokens, pass, ws.dropout);
  return linear2_.forward(params, dropped, ws.linear2);
}

template <class T>
const Matrix<T>& FeedForward<T>::backward(ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                                          GradsView<T> grads) const {
  const Matrix<T>& d_dropped = linear2_.backward(params, dy, ws.linear2, grads);
  const Matrix<T>& d_activated = dropout_.backward(d_dropped, ws.dropout);
  const Matrix<T>& d_hidden = activation_.backward(d_activated, ws.activation);
  return linear1_.backward(params, d_hidden, ws.linear1, grads);
}

// ---- encoder layer ----

namespace {

AttentionConfig self_attention_config(const TransformerLayerConfig& config) {
  AttentionConfig attention;
  attention.width = config.width;
  attention.heads = config.heads;
  attention.rope = config.rope;
  attention.dropout = config.dropout;
  return attention;
}

}  // namespace

template <class T>
EncoderLayer<T>::EncoderLayer(ParamLayout& layout, const std::string& name,
                              const TransformerLayerConfig& config)
    : config_(config),
      norm1_(layout, join_name(name, "norm1"), config.width, config.layer_norm_eps),
      self_attn_(layout, join_name(name, "self_attn"), self_attention_config(config)),
      dropout1_(join_name(name, "dropout1"), config.dropout),
      norm2_(layout, join_name(name, "norm2"), config.width, config.layer_norm_eps),
      feedforward_(layout, name, config.width, config.feedforward, config.activation,
                   config.dropout),
      dropout2_(join_name(name, "dropout2"), config.dropout) {}

template <class T>
const Matrix<T>& EncoderLayer<T>::forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                                          const Pass& pass, Workspace& ws) const {
  const Matrix<T>& normed1 = norm1_.forward(params, x, ws.norm1);
  const Matrix<T>& attended = self_attn_.forward(params, normed1, tokens, pass, ws.self_attn);
  ws.h = x + dropout1_.forward(attended, tokens, pass, ws.dropout1);
  const Matrix<T>& normed2 = norm2_.forward(params, ws.h, ws.norm2);
  const Matrix<T>& fed = feedforward_.forward(params, normed2, tokens, pass, ws.feedforward);
  ws.y = ws.h + dropout2_.forward(fed, tokens, pass, ws.dropout2);
  return ws.y;
}

template <class T>
const Matrix<T>& EncoderLayer<T>::backward(ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                                           GradsView<T> grads) const {
  const Matrix<T>& d_fed = dropout2_.backward(dy, ws.dropout2);
  const Matrix<T>& d_normed2 = feedforward_.backward(params, d_fed, ws.feedforward, grads);
  ws.d_h = dy + norm2_.backward(params, d_normed2, ws.norm2, grads);
  const Matrix<T>& d_attended = dropout1_.backward(ws.d_h, ws.dropout1);
  const Matrix<T>& d_normed1 = self_attn_.backward(params, d_attended, ws.self_attn, grads);
  ws.dx = ws.d_h + norm1_.backward(params, d_normed1, ws.norm1, grads);
  return ws.dx;
}

// ---- decoder layer ----

namespace {

AttentionConfig cross_attention_config(const TransformerLayerConfig& config) {
  AttentionConfig attention = self_attention_config(config);
  attention.context_width = config.context_width == 0 ? config.width : config.context_width;
  attention.rope.enabled = config.rope.enabled && config.rope_cross_attention;
  return attention;
}

Index cond_width_of(const TransformerLayerConfig& config) {
  return config.cond_width == 0 ? config.width : config.cond_width;
}

}  // namespace

template <class T>
DecoderLayer<T>::DecoderLayer(ParamLayout& layout, const std::string& name,
                              const TransformerLayerConfig& config)
    : config_(config),
      norm1_(layout, join_name(name, "norm1"), config.width, config.layer_norm_eps),
      self_attn_(layout, join_name(name, "self_attn"), self_attention_config(config)),
      dropout1_(join_name(name, "dropout1"), config.dropout),
      film1_(layout, join_name(name, "film1"), config.width, cond_width_of(config)),
      norm2_(layout, join_name(name, "norm2"), config.width, config.layer_norm_eps),
      cross_attn_(layout, join_name(name, "cross_attn"), cross_attention_config(config)),
      dropout2_(join_name(name, "dropout2"), config.dropout),
      film2_(layout, join_name(name, "film2"), config.width, cond_width_of(config)),
      norm3_(layout, join_name(name, "norm3"), config.width, config.layer_norm_eps),
      feedforward_(layout, name, config.width, config.feedforward, config.activation,
                   config.dropout),
      dropout3_(join_name(name, "dropout3"), config.dropout),
      film3_(layout, join_name(name, "film3"), config.width, cond_width_of(config)) {}

template <class T>
const Matrix<T>& DecoderLayer<T>::forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                                          const Matrix<T>& context, Index context_tokens,
                                          const Matrix<T>& cond, const Pass& pass,
                                          Workspace& ws) const {
  return forward_with(params, x, tokens, 1, nullptr, context, context_tokens, cond, pass, ws);
}

template <class T>
const Matrix<T>& DecoderLayer<T>::forward(ParamsView<T> params, const Matrix<T>& x, Index tokens,
                                          FixedContext<T>& fixed, const Matrix<T>& context,
                                          Index context_tokens, const Matrix<T>& cond,
                                          const Pass& pass, Workspace& ws) const {
  return forward_with(params, x, tokens, 1, &fixed, context, context_tokens, cond, pass, ws);
}

template <class T>
const Matrix<T>& DecoderLayer<T>::forward_shared(ParamsView<T> params, const Matrix<T>& x,
                                                 Index tokens, Index copies,
                                                 FixedContext<T>& fixed, const Matrix<T>& context,
                                                 Index context_tokens, const Matrix<T>& cond,
                                                 const Pass& pass, Workspace& ws) const {
  return forward_with(params, x, tokens, copies, &fixed, context, context_tokens, cond, pass, ws);
}

template <class T>
const Matrix<T>& DecoderLayer<T>::forward_with(ParamsView<T> params, const Matrix<T>& x,
                                               Index tokens, Index copies, FixedContext<T>* fixed,
                                               const Matrix<T>& context, Index context_tokens,
                                               const Matrix<T>& cond, const Pass& pass,
                                               Workspace& ws) const {
  DANCERL_NN_CHECK(copies >= 1, "copies must be >= 1");
  DANCERL_NN_CHECK(copies == 1 || !pass.training || config_.dropout == 0.0,
                   "a shared self-attention needs dropout off");
  ws.copies = copies;
  const Matrix<T>& normed1 = norm1_.forward(params, x, ws.norm1);
  const Matrix<T>& attended = self_attn_.forward(params, normed1, tokens, pass, ws.self_attn);
  const Matrix<T>& dropped1 = dropout1_.forward(attended, tokens, pass, ws.dropout1);
  if (copies == 1) {
    ws.x1 = x + film1_.forward(params, dropped1, tokens, cond, ws.film1);
  } else {
    ws.attended_repeated = dropped1.replicate(copies, 1);
    ws.x1 = film1_.forward(params, ws.attended_repeated, tokens, cond, ws.film1);
    for (Index g = 0; g < copies; ++g) ws.x1.middleRows(g * x.rows(), x.rows()) += x;
  }

  const Matrix<T>& normed2 = norm2_.forward(params, ws.x1, ws.norm2);
  const Matrix<T>& crossed = fixed == nullptr
                                 ? cross_attn_.forward(params, normed2, tokens, context,
                                                       context_tokens, pass, ws.cross_attn)
                                 : cross_attn_.forward(params, normed2, tokens, *fixed, context,
                                                       context_tokens, pass, ws.cross_attn);
  const Matrix<T>& dropped2 = dropout2_.forward(crossed, tokens, pass, ws.dropout2);
  ws.x2 = ws.x1 + film2_.forward(params, dropped2, tokens, cond, ws.film2);

  const Matrix<T>& normed3 = norm3_.forward(params, ws.x2, ws.norm3);
  const Matrix<T>& fed = feedforward_.forward(params, normed3, tokens, pass, ws.feedforward);
  const Matrix<T>& dropped3 = dropout3_.forward(fed, tokens, pass, ws.dropout3);
  ws.y = ws.x2 + film3_.forward(params, dropped3, tokens, cond, ws.film3);
  return ws.y;
}

template <class T>
const Matrix<T>& DecoderLayer<T>::backward(ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                                           GradsView<T> grads) const {
  // y = x2 + FiLM3(dropout3(FF(norm3(x2))))
  const Matrix<T>& d_dropped3 = film3_.backward(params, dy, ws.film3, grads);
  ws.d_cond = ws.film3.d_cond();
  const Matrix<T>& d_fed = dropout3_.backward(d_dropped3, ws.dropout3);
  const Matrix<T>& d_normed3 = feedforward_.backward(params, d_fed, ws.feedforward, grads);
  ws.d_x2 = dy + norm3_.backward(params, d_normed3, ws.norm3, grads);

  // x2 = x1 + FiLM2(dropout2(CA(norm2(x1), context)))
  const Matrix<T>& d_dropped2 = film2_.backward(params, ws.d_x2, ws.film2, grads);
  ws.d_cond += ws.film2.d_cond();
  const Matrix<T>& d_crossed = dropout2_.backward(d_dropped2, ws.dropout2);
  const Matrix<T>& d_normed2 = cross_attn_.backward(params, d_crossed, ws.cross_attn, grads);
  ws.d_x1 = ws.d_x2 + norm2_.backward(params, d_normed2, ws.norm2, grads);

  // x1 = x + FiLM1(dropout1(SA(norm1(x))))
  const Matrix<T>& d_dropped1 = film1_.backward(params, ws.d_x1, ws.film1, grads);
  ws.d_cond += ws.film1.d_cond();
  // Shared (copies > 1): the copies' gradients of the one self-attention output and of x
  // add up.
  const Index rows = d_dropped1.rows() / ws.copies;
  const Matrix<T>* d_shared = &d_dropped1;
  ws.dx = ws.d_x1.topRows(rows);
  if (ws.copies > 1) {
    ws.d_attended_sum = d_dropped1.topRows(rows);
    for (Index g = 1; g < ws.copies; ++g) {
      ws.d_attended_sum += d_dropped1.middleRows(g * rows, rows);
      ws.dx += ws.d_x1.middleRows(g * rows, rows);
    }
    d_shared = &ws.d_attended_sum;
  }
  const Matrix<T>& d_attended = dropout1_.backward(*d_shared, ws.dropout1);
  const Matrix<T>& d_normed1 = self_attn_.backward(params, d_attended, ws.self_attn, grads);
  ws.dx += norm1_.backward(params, d_normed1, ws.norm1, grads);
  return ws.dx;
}

template class FeedForward<float>;
template class FeedForward<double>;
template class EncoderLayer<float>;
template class EncoderLayer<double>;
template class DecoderLayer<float>;
template class DecoderLayer<double>;

}  // namespace dancerl::nn
